"""Predicted cost (granflow.model.cost) against the Snakemake benchmark files of a finished run.

Reads ``results/benchmarks/<rule>/<job>.tsv`` (the workflow's one layout; columns ``s``: wall seconds,
``cpu_time``: CPU seconds of the job's process tree), keeps the files of the jobs the config
asks for (``--all``: every file), and prints per rule and in total the measured wall seconds
and core-seconds (wall x the job's ranks), the predicted core seconds under both flow-time
bounds, and the ratios measured / predicted. Snakemake samples ``cpu_time`` from the live
process tree, so the LIGGGHTS processes of the finished segments are mostly missing from it:
it is shown, not compared. ``--per-job`` also reads each scene's ``manifest.json`` to split
the error into particle-steps (the flow-time model) and throughput (the machine).

    .venv/bin/python benchmarks/compare_cost.py [config/config.yaml] [--config-override k=v]
        [--benchmarks results/benchmarks] [--per-job] [--all]
"""

from __future__ import annotations

import argparse
import csv
import math
from collections import defaultdict
from pathlib import Path

from granflow.cli import parse_overrides
from granflow.model import config as gconfig
from granflow.model import cost, sweep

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
        rule = rel.split("/", 1)[0]
        if not keep_all and rule in wanted and rel not in wanted[rule]:
            continue  # a file of another config's job
        if rule.startswith("convergence"):
            continue  # the convergence study is not part of the sweep's estimate
        s, cpu = read_tsv(path)
        m = out[rule]
        m["jobs"] += 1
        m["s"] += s
        m["cpu"] += cpu
        m["core"] = m.get("core", 0.0) + s * ranks_of(config, rule, rel)
    return out


def ranks_of(config, rule: str, rel: str) -> int:
    """MPI ranks of the job whose benchmark file is ``rel``."""
    if rule == "simulate":
        points = {f"simulate/{p.name}.tsv": p for p in sweep.points(config)}
        return sweep.ranks(config, points[rel].n) if rel in points else 1
    if rule == "hstop_step" and sweep.hstop_cases(config):
        return sweep.hstop_ranks(config)
    return 1


def _line(rule: str, n: int, m: float, u: float, lo: float, tot: dict) -> None:
    ratio = (lambda a, b: f"{a / b:.2f}" if b > 0 else "nan")
    print(f"| {rule} | {n} | {m:.0f} | {u:.0f} | {lo:.0f} | {ratio(m, u)} | {ratio(m, lo)} |")
    tot["m"] += m
    tot["u"] += u
    tot["l"] += lo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--config-override", action="append", metavar="KEY=VALUE")
    ap.add_argument("--benchmarks", default=str(ROOT / "results" / "benchmarks"))
    ap.add_argument("--throughput", type=float, default=cost.THROUGHPUT_1RANK)
    ap.add_argument("--all", action="store_true", help="every benchmark file, not only the "
                    "config's jobs")
    ap.add_argument("--per-job", action="store_true", help="also each simulate job")
    args = ap.parse_args()
    cfg = gconfig.load(args.config, overrides=parse_overrides(args.config_override))
    est = {b: cost.estimate(cfg, b, args.throughput) for b in cost.BOUNDS}
    meas = measured(Path(args.benchmarks), cfg, args.all)
    rules = list(dict.fromkeys(list(est["upper"].rules) + sorted(meas)))
    print(f"fidelity {cfg.get('fidelity')}, throughput {args.throughput:.3g} particle-steps/s "
          f"per rank; measured from {args.benchmarks}")
    print("| rule | jobs meas/pred | wall s meas | core s meas | (cpu_time) | core s pred "
          "upper | lower | meas/upper | meas/lower |")
    print("|---|---|---|---|---|---|---|---|---|")
    tot = {"s": 0.0, "core": 0.0, "cpu": 0.0, "upper": 0.0, "lower": 0.0}
    for rule in rules:
        m = meas.get(rule, {"jobs": 0, "s": math.nan, "cpu": math.nan, "core": math.nan})
        up = est["upper"].rules.get(rule)
        lo = est["lower"].rules.get(rule)
        pu = up.core_seconds if up else math.nan
        pl = lo.core_seconds if lo else math.nan
        jobs_p = up.jobs if up else "-"
        core = m.get("core", math.nan)
        print(f"| {rule} | {m['jobs']}/{jobs_p} | {m['s']:.0f} | {core:.0f} | {m['cpu']:.0f} | "
              f"{pu:.0f} | {pl:.0f} | {core / pu:.2f} | {core / pl:.2f} |")
        if m["jobs"] and math.isfinite(pu):  # only rules measured and modelled
            for key, val in (("s", m["s"]), ("core", core), ("cpu", m["cpu"]), ("upper", pu),
                             ("lower", pl)):
                tot[key] += val
    print(f"| total (measured rules) | | {tot['s']:.0f} | {tot['core']:.0f} | {tot['cpu']:.0f} | "
          f"{tot['upper']:.0f} | {tot['lower']:.0f} | {tot['core'] / tot['upper']:.2f} | "
          f"{tot['core'] / tot['lower']:.2f} |")
    print("predictions are for every job of the config; after a partial run compare per job "
          "(--per-job). The model is within +-30 % when meas/upper (flowing scenes run to "
          "the limit) or meas/lower (early-steady or arrested) is within 0.7-1.3.")
    # like for like: the jobs that ran (scenes), the h_stop chains that finished (a summary
    # exists: all their probes against the modelled chain, whatever its number of probes)
    bench = Path(args.benchmarks)
    print("\nfinished jobs only (like for like):")
    print("| rule | jobs | core s meas | pred upper | lower | meas/upper | meas/lower |")
    print("|---|---|---|---|---|---|---|")
    tot = {"m": 0.0, "u": 0.0, "l": 0.0}
    for rule in ("simulate", "reduce_profiles"):
        m = u = lo = 0.0
        n = 0
        for p in sweep.points(cfg):
            path = bench / rule / f"{p.name}.tsv"
            if path.exists():
                n += 1
                m += read_tsv(path)[0] * (sweep.ranks(cfg, p.n) if rule == "simulate" else 1)
                u += est["upper"].rules[rule].per_job[p.name]
                lo += est["lower"].rules[rule].per_job[p.name]
        _line(rule, n, m, u, lo, tot)
    m = u = lo = 0.0
    n = 0
    if sweep.hstop_cases(cfg):
        r = ranks_of(cfg, "hstop_step", "")
        for c in sweep.hstop_cases(cfg):
            if not (bench / "hstop_summary" / f"{c.name}.tsv").exists():
                continue
            n += 1
            m += sum(read_tsv(f)[0] * r for f in (bench / "hstop_step" / c.name).glob("*.tsv"))
            for b, acc in (("upper", "u"), ("lower", "l")):
                chain = sum(v for k, v in est[b].rules["hstop_step"].per_job.items()
                            if k.startswith(c.name + "/"))
                if acc == "u":
                    u += chain
                else:
                    lo += chain
    _line("hstop_step (finished chains)", n, m, u, lo, tot)
    print(f"| total | | {tot['m']:.0f} | {tot['u']:.0f} | {tot['l']:.0f} | "
          f"{tot['m'] / max(tot['u'], 1e-9):.2f} | {tot['m'] / max(tot['l'], 1e-9):.2f} |")
    if args.per_job:
        bench = Path(args.benchmarks)
        print("\n| scene | ranks | wall s meas | pred upper | lower | particle-steps meas | "
              "pred upper | lower | achieved throughput per rank |")
        print("|---|---|---|---|---|---|---|---|---|")
        total_ps = total_wall = 0.0
        for p in sweep.points(cfg):
            path = bench / "simulate" / f"{p.name}.tsv"
            if not path.exists():
                continue
            s, _ = read_tsv(path)
            r = sweep.ranks(cfg, p.n)
            walls, steps = [], []
            for b in cost.BOUNDS:
                sc = sweep.scene(cfg, p, mpi_ranks=r)
                settle, flow, n_seg = cost.simulate_steps(sc, cfg, b)
                steps.append(sc.n_particles * (settle + flow))
                walls.append(cost.run_wall(steps[-1], r, 1 + n_seg, args.throughput))
            manifest = ROOT / "results" / "scenes" / p.name / "run" / "manifest.json"
            ps = rate = math.nan
            if manifest.exists():
                import json

                data = json.loads(manifest.read_text())
                ps = float(data["particle_steps"])
                rate = ps / max(float(data["wall_seconds"]), 1e-9) / cost.speedup(r)
                total_ps += ps / cost.speedup(r)
                total_wall += float(data["wall_seconds"])
            print(f"| {p.name} | {r} | {s:.0f} | {walls[0]:.0f} | {walls[1]:.0f} | {ps:.3g} | "
                  f"{steps[0]:.3g} | {steps[1]:.3g} | {rate:.3g} |")
        if total_wall > 0:
            print(f"achieved over these runs (overheads included): {total_ps / total_wall:.3g} "
                  f"particle-steps/s per rank; the model assumes {args.throughput:.3g} "
                  "(rerun with --throughput to see the effect)")

if __name__ == "__main__":
    main()
