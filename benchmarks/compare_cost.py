"""Predicted cost (granflow.cost) against the Snakemake benchmark files of a finished run.

Reads ``benchmarks/<rule>/**.tsv`` and ``benchmarks/<rule>.tsv`` (columns ``s``: wall seconds,
``cpu_time``: CPU seconds of the job's process tree), keeps the files of the jobs the config
asks for (``--all``: every file), and prints per rule and in total the measured wall and CPU
seconds, the predicted wall and core seconds under both flow-time bounds, and the ratios
measured / predicted.

    .venv/bin/python benchmarks/compare_cost.py [config/config.yaml] [--config-override k=v]
        [--benchmarks benchmarks] [--per-job] [--all]
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import defaultdict
from pathlib import Path

from granflow import config as gconfig
from granflow import cost, sweep
from granflow.cli import _parse_override

ROOT = Path(__file__).resolve().parents[1]


def read_tsv(path: Path) -> tuple[float, float]:
    """(wall s, cpu_time s) of a benchmark file (the sum over its repeats' last row)."""
    with open(path) as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    if not rows:
        return math.nan, math.nan
    last = rows[-1]

    def num(key: str) -> float:
        try:
            return float(last.get(key, "nan"))
        except ValueError:
            return math.nan

    return num("s"), num("cpu_time")


def expected_files(config) -> dict[str, set[str]] | None:
    """Benchmark paths (relative to benchmarks/) of the config's modelled jobs, per rule."""
    out: dict[str, set[str]] = defaultdict(set)
    for p in sweep.points(config):
        out["simulate"].add(f"simulate/{p.name}.tsv")
        out["reduce_profiles"].add(f"reduce_profiles/{p.name}.tsv")
    for c in sweep.hstop_cases(config):
        out["hstop_summary"].add(f"hstop_summary/{c.name}.tsv")
        for k in range(config["hstop"]["max_probes"]):
            out["hstop_step"].add(f"hstop_step/{c.name}/step~{k}.tsv")
    return out


def measured(bench: Path, config, keep_all: bool) -> dict[str, dict[str, float]]:
    wanted = expected_files(config)
    out: dict[str, dict[str, float]] = defaultdict(lambda: {"jobs": 0, "s": 0.0, "cpu": 0.0})
    for path in sorted(bench.rglob("*.tsv")):
        rel = path.relative_to(bench).as_posix()
        rule = rel.split("/", 1)[0].removesuffix(".tsv")
        if not keep_all and rule in wanted and rel not in wanted[rule]:
            continue  # a file of another config's job
        if rule.startswith("convergence"):
            continue  # the convergence study is not part of the sweep's estimate
        s, cpu = read_tsv(path)
        m = out[rule]
        m["jobs"] += 1
        m["s"] += s
        m["cpu"] += cpu
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--config-override", action="append", metavar="KEY=VALUE")
    ap.add_argument("--benchmarks", default=str(ROOT / "benchmarks"))
    ap.add_argument("--throughput", type=float, default=cost.THROUGHPUT_1RANK)
    ap.add_argument("--all", action="store_true", help="every benchmark file, not only the "
                    "config's jobs")
    ap.add_argument("--per-job", action="store_true", help="also each simulate job")
    args = ap.parse_args()
    overrides: dict = {}
    for text in args.config_override or []:
        overrides = gconfig.deep_merge(overrides, _parse_override(text))
    cfg = gconfig.load(args.config, overrides=overrides)
    est = {b: cost.estimate(cfg, b, args.throughput) for b in cost.BOUNDS}
    meas = measured(Path(args.benchmarks), cfg, args.all)
    rules = list(dict.fromkeys(list(est["upper"].rules) + sorted(meas)))
    print(f"fidelity {cfg.get('fidelity')}, throughput {args.throughput:.3g} particle-steps/s "
          f"per rank; measured from {args.benchmarks}")
    print("| rule | jobs meas/pred | wall s meas | cpu s meas | core s pred upper | "
          "core s pred lower | cpu/upper | cpu/lower | wall/pred-wall upper |")
    print("|---|---|---|---|---|---|---|---|---|")
    tot = {"s": 0.0, "cpu": 0.0, "upper": 0.0, "lower": 0.0, "wall_upper": 0.0}
    for rule in rules:
        m = meas.get(rule, {"jobs": 0, "s": math.nan, "cpu": math.nan})
        up = est["upper"].rules.get(rule)
        lo = est["lower"].rules.get(rule)
        pu = up.core_seconds if up else math.nan
        pl = lo.core_seconds if lo else math.nan
        pw = up.wall_seconds if up else math.nan
        jobs_p = up.jobs if up else "-"
        print(f"| {rule} | {m['jobs']}/{jobs_p} | {m['s']:.0f} | {m['cpu']:.0f} | {pu:.0f} | "
              f"{pl:.0f} | {m['cpu'] / pu:.2f} | {m['cpu'] / pl:.2f} | {m['s'] / pw:.2f} |")
        for key, val in (("s", m["s"]), ("cpu", m["cpu"]), ("upper", pu), ("lower", pl),
                         ("wall_upper", pw)):
            if math.isfinite(val):
                tot[key] += val
    print(f"| total | | {tot['s']:.0f} | {tot['cpu']:.0f} | {tot['upper']:.0f} | "
          f"{tot['lower']:.0f} | {tot['cpu'] / tot['upper']:.2f} | "
          f"{tot['cpu'] / tot['lower']:.2f} | {tot['s'] / tot['wall_upper']:.2f} |")
    print("cpu/upper below 1: runs ended before the upper bound (steady or arrested early); "
          "a model within +-30 % has the measurement between the bounds or within 0.7-1.3 "
          "of one.")
    if args.per_job:
        bench = Path(args.benchmarks)
        print("\n| scene | ranks | wall s meas | cpu s meas | wall s pred upper | lower |")
        print("|---|---|---|---|---|---|")
        for p in sweep.points(cfg):
            path = bench / "simulate" / f"{p.name}.tsv"
            if not path.exists():
                continue
            s, cpu = read_tsv(path)
            r = sweep.ranks(cfg, p)
            walls = []
            for b in cost.BOUNDS:
                sc = sweep.scene(cfg, p, mpi_ranks=r)
                settle, flow, n_seg = cost.simulate_steps(sc, cfg, b)
                walls.append(cost.run_wall(sc.n_particles * (settle + flow), r, 1 + n_seg,
                                           args.throughput))
            print(f"| {p.name} | {r} | {s:.0f} | {cpu:.0f} | {walls[0]:.0f} | {walls[1]:.0f} |")


if __name__ == "__main__":
    main()
