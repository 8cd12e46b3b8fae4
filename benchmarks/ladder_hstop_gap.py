"""One h_stop chain at one (theta, Gamma) with one knob changed: the h_stop gap of docs/explanation/ladder.md.

The chain is the production one (granflow.run.chain_run.run_chain on the probes of
granflow.model.sweep), under the project's config/config.yaml with the preset ``--fidelity``,
the bed seed ``--seed`` and any ``--set KEY=VALUE`` (as ``granflow estimate
--config-override``), so two runs differ in the knobs given only. It writes the chain's steps
and probes under OUT and prints the summary (h_stop/d, the bracket half-width, the chain's wall time and the CPU
time of its LIGGGHTS runs).

    nice -n 10 .venv/bin/python benchmarks/ladder_hstop_gap.py OUT --theta 24 --gamma 0 \\
        --seed 1 --set bed.coverage_reading=volume
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path

from granflow import cli as granflow_cli
from granflow.core.atomic import atomic_write_text
from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.run.chain_run import run_chain
from granflow.run.hstop import hstop_summary
from granflow.run.hstop_chain import chain_of


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", help="directory of the chain (created)")
    ap.add_argument("--theta", type=float, default=24.0)
    ap.add_argument("--gamma", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--fidelity", default="quick")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    over = granflow_cli.parse_overrides(args.set, {"fidelity": args.fidelity, "seed": args.seed})
    cfg = gconfig.load(Path(gconfig.PROJECT_ROOT) / "config" / "config.yaml", overrides=over)
    row = next(r for r in cfg["hstop"]["grid"] if r["id"] == "flowrule")
    case = sweep.HStopCase(theta=args.theta, gamma=args.gamma,
                           lambda_over_d=float(row["lambda_over_d"]), row="flowrule")
    n_min, n_max = sweep.hstop_range(cfg)
    out = Path(args.out)
    start = time.time()
    last = run_chain(chain_of("bisection", out, scene_params=sweep.hstop_scene_params(cfg, case),
                              n_min=n_min, n_max=n_max, settings=cfg["hstop"],
                              mpi_ranks=sweep.hstop_ranks(cfg)))
    summary = hstop_summary(last, theta=case.theta, gamma=case.gamma,
                            lambda_over_d=case.lambda_over_d,
                            tolerance_over_d=cfg["hstop"]["tolerance_over_d"])
    summary["knobs"] = {"fidelity": args.fidelity, "seed": args.seed, "set": args.set}
    summary["wall_s"] = time.time() - start
    children = resource.getrusage(resource.RUSAGE_CHILDREN)  # the LIGGGHTS runs
    summary["cpu_s"] = children.ru_utime + children.ru_stime
    atomic_write_text(out / "hstop.json", json.dumps(summary, indent=1))
    print(json.dumps({k: summary.get(k) for k in ("h_stop_over_d", "half_width_over_d",
                                                   "status", "wall_s", "cpu_s")}))


if __name__ == "__main__":
    main()
