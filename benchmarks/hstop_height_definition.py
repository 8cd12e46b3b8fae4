"""Eq. 1 at Gamma = 0 under two definitions of a deposit's height h.

granflow measures h as the free surface above the bed top (docs/explanation/observables.md). The paper
lowers "the height h, i.e. the system size N" and ties N to H by Fig. 2's caption (N = 62500
<-> H/d = 25 on 20d x 100d: 1.25 beads per d^3), so its h is N's nominal height, which also
counts the beads that fill the gaps of the bed. This script reads the finished h_stop chains
of a results tree, takes each bracket (smallest flowing and largest arrested probe around
h_stop) in both heights, and fits Eq. 1 (granflow.analysis.fits.fit_flow_rule) to each.

    .venv/bin/python benchmarks/hstop_height_definition.py [--results results] [--gamma 0]
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

import numpy as np

from granflow.analysis import fits
from granflow.model.scene import BEADS_PER_D3


def bracket(summary: dict, base_d2: float) -> dict[str, tuple[float, float]] | None:
    """(h_stop, half width) in the measured and in the nominal height, or None."""
    probes = [p for p in summary["probes"] if p["decided"]]
    flowing = [p for p in probes if p["flowing"]]
    arrested = [p for p in probes if not p["flowing"]]
    if not flowing or not arrested:
        return None
    f = min(flowing, key=lambda p: p["n"])
    a = max(arrested, key=lambda p: p["n"])
    if a["n"] >= f["n"]:
        return None
    nominal = [p["n"] / (BEADS_PER_D3 * base_d2) for p in (a, f)]
    measured = [a["h_over_d"], f["h_over_d"]]
    return {name: ((lo + hi) / 2, (hi - lo) / 2)
            for name, (lo, hi) in (("measured", measured), ("nominal", nominal))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default="results")
    ap.add_argument("--gamma", default="0")
    ap.add_argument("--base-d2", type=float, default=100.0, help="base area in d^2 (quick: 100)")
    args = ap.parse_args()
    points = {"measured": [], "nominal": []}
    pattern = f"{args.results}/hstop/theta~*/gamma~{args.gamma}/dl~0.333/hstop.json"
    for path in sorted(glob.glob(pattern)):
        summary = json.loads(Path(path).read_text())
        b = bracket(summary, args.base_d2)
        if b is None:
            print(f"{path}: {summary['kind']} (no two-sided bracket)")
            continue
        for name, (h, w) in b.items():
            points[name].append((summary["theta"], h, w))
        print(f"theta = {summary['theta']:g}: h_stop measured {b['measured'][0]:.2f} "
              f"± {b['measured'][1]:.2f} d, nominal {b['nominal'][0]:.2f} ± "
              f"{b['nominal'][1]:.2f} d")
    for name, pts in points.items():
        th, h, w = (np.array(v, float) for v in zip(*pts)) if pts else ([], [], [])
        fit = fits.fit_flow_rule(th, h, w) if len(pts) else None
        if fit is None or not fit.converged:
            print(f"Eq. 1 on the {name} height: failed ({fit.message if fit else 'no point'})")
            continue
        print(f"Eq. 1 on the {name} height ({len(pts)} angles): "
              + ", ".join(f"{k} = {fit.value(k):.3g} ± {fit.std(k):.2g}"
                          for k in ("theta1_deg", "theta2_deg", "L")))


if __name__ == "__main__":
    main()
