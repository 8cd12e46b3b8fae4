"""Eq. 1 (least squares and censored) of a set of finished h_stop chains, as fit_laws makes it.

For chains run without the rest of their study (one row of one seed, say): every chain's
``hstop.json`` under STUDY/results/hstop/ is collected with granflow.run.hstop.collect_hstop
and fitted with granflow.analysis.sweep_fits.flow_rule_fits, the workflow's own calls.

    PYTHONPATH=src .venv/bin/python benchmarks/hstop_row_fit.py \\
        results/ladder/quick-base20x20/seed~3 --d 0.006
"""

import argparse
import json
from pathlib import Path

from granflow.analysis.sweep_fits import flow_rule_fits
from granflow.run.hstop import collect_hstop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study", type=Path, help="a study directory (holds results/hstop/)")
    ap.add_argument("--d", type=float, required=True,
                    help="particle diameter d (m): h_stop in metres only; the fits use h_stop/d")
    args = ap.parse_args()
    paths = sorted(args.study.glob("results/hstop/theta~*/gamma~*/dl~*/p~*/seed~*/hstop.json"))
    if not paths:
        raise SystemExit(f"no finished chain (hstop.json) under {args.study}/results/hstop/")
    ds = collect_hstop([json.loads(p.read_text()) for p in paths], d=args.d)
    for i in range(ds.sizes["case"]):
        c = ds.isel(case=i)
        print(f"theta {float(c.theta):5g}  Gamma {float(c.gamma):5g}  {c.kind.values!s:12s}"
              f"  h_stop/d {float(c.h_stop_over_d):6.2f} ± {float(c.half_width_over_d):.2f}")
    for cond, fit in flow_rule_fits(ds):
        values = ", ".join(f"{k} {v:.4g} ± {fit.stds[k]:.2g}" for k, v in fit.params.items())
        print(f"{fit.name} [{cond}]: " + (values if fit.converged else f"failed: {fit.message}"))


if __name__ == "__main__":
    main()
