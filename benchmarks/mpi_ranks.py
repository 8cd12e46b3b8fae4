"""One scene on 1 and on 2 MPI ranks: wall time and agreement of the profiles.

A granular flow is chaotic: 2 ranks sum forces in another order, so the runs part ways
bead by bead and only agree statistically. The scale of "statistically" is measured too:
the same scene with other seeds (other beds and packs) on 1 rank.

    .venv/bin/python benchmarks/mpi_ranks.py [--n 1500] [--flow 1.5] [--seeds 3] [--out DIR]

Prints wall times and bulk phi / mean vx of every run, as a table (and JSON with --json).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from granflow.model.material import Material
from granflow.model.scene import Bed, Box, Scene, Timing, Vibration
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, simulate


def bulk(ds) -> dict[str, float]:
    """Bulk phi (mean over the bins above half the peak) and the phi-weighted mean vx."""
    phi = np.nan_to_num(ds["phi"].values)
    vx = np.nan_to_num(ds["vx"].values)
    core = phi > 0.5 * phi.max()
    return {"phi": float(phi[core].mean()), "vx": float((phi * vx).sum() / phi.sum()),
            "surface_vx": float(np.nanmean(ds["surface_vx"].values[-5:]))
            if "surface_vx" in ds else float("nan")}


def run(n: int, flow: float, ranks: int, seed: int, out: Path) -> dict:
    timing = Timing(dt=1e-4, settle_time=0.3, tilt_time=0.2, segment_time=0.245,
                    max_time=flow + 0.5, average_time=0.49)
    scene = Scene(material=Material(), box=Box(10, 10), bed=Bed(), theta_deg=24.0,
                  n_particles=n, vibration=Vibration(gamma=0.0), timing=timing, seed=seed,
                  mpi_ranks=ranks)
    run_dir = out / f"n{n}_r{ranks}_s{seed}"
    t0 = time.perf_counter()
    simulate(scene, run_dir, controller=FixedController(flow), log=lambda line: None)
    wall = time.perf_counter() - t0
    ds = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc", bin_width_over_d=1.0)
    simulated = timing.settle_time + timing.tilt_time + flow + timing.average_time
    return {"ranks": ranks, "seed": seed, "n": n, "wall_s": round(wall, 1),
            "simulated_s": round(simulated, 3), **{k: round(v, 4) for k, v in bulk(ds).items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1500)
    ap.add_argument("--flow", type=float, default=1.5, help="s of flow before averaging")
    ap.add_argument("--seeds", type=int, default=3, help="seeds on 1 rank for the scatter")
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="granflow-ranks-"))
    rows = [run(args.n, args.flow, 1, 1, out), run(args.n, args.flow, 2, 1, out)]
    rows += [run(args.n, args.flow, 1, s, out) for s in range(2, args.seeds + 1)]
    print(f"{'ranks':>5} {'seed':>4} {'wall s':>7} {'sim s':>6} {'phi':>7} {'vx m/s':>7}")
    for r in rows:
        print(f"{r['ranks']:>5} {r['seed']:>4} {r['wall_s']:>7} {r['simulated_s']:>6} "
              f"{r['phi']:>7.4f} {r['vx']:>7.4f}")
    one, two = rows[0], rows[1]
    seeds = [r for r in rows if r["ranks"] == 1]
    print(f"2 ranks vs 1: wall x{one['wall_s'] / two['wall_s']:.2f} faster; "
          f"d phi = {two['phi'] - one['phi']:+.4f}, d vx = {two['vx'] - one['vx']:+.4f} m/s; "
          f"seed scatter (1 rank, {len(seeds)} seeds): std phi = "
          f"{np.std([r['phi'] for r in seeds], ddof=1) if len(seeds) > 1 else float('nan'):.4f}"
          f", std vx = "
          f"{np.std([r['vx'] for r in seeds], ddof=1) if len(seeds) > 1 else float('nan'):.4f}")
    if args.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
