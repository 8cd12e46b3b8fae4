"""What the default run cost, part by part, beside the cost banner's prediction.

Reads a finished results tree of the shipped reproduction (``snakemake`` from an empty
``results/``): each job's wall time from its Snakemake benchmark file, times its MPI ranks,
summed per rule; the bead-seconds of the scenes (particle-steps x dt of each
scene's ``run/manifest.json``) and of the h_stop chains (``hstop.nc``). With
``--time`` (the output of ``/usr/bin/time -v`` around the run), ``--disk`` and ``--rss``
(samples "epoch MB" and "epoch used-MB results-MB", see below) it adds the wall time, the peak
memory of the run's process tree and the peak disk. The levers of the run's wall time are
measured by ``default_run_levers.py`` beside it (``--time``'s file is also Snakemake's
standard error, whose job start and finish times give how busy the cores were).

The banner's expected column interpolates between the cost model's two bounds by a fraction
per rule (granflow.model.cost.BETWEEN_BOUNDS). ``--calibrate-seed K`` measures that fraction
on the jobs of seed K alone and predicts the whole run from it: the other seeds are draws
the fraction has not seen.

    PYTHONPATH=src .venv/bin/python benchmarks/default_run.py results \
        --time run/err.log --rss run/rss.txt --disk run/mon.txt --calibrate-seed 1 \
        --json reference/speed/default-run.json
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import re
from pathlib import Path

import xarray as xr
from default_run_levers import measure as measure_levers

from granflow.model import config as gconfig
from granflow.model import cost, sweep

ROOT = Path(__file__).resolve().parents[1]


def benchmark_seconds(path: Path) -> float:
    with open(path, newline="") as fh:
        return float(next(csv.DictReader(fh, delimiter="\t"))["s"])


def measured_core_seconds(results: Path, cfg: dict, runs: tuple[dict, dict]
                          ) -> dict[str, dict[str, float]]:
    """rule -> job name -> wall x ranks (s), from the benchmark files of the run's jobs."""
    scenes, chains = runs
    out: dict[str, dict[str, float]] = {"simulate": {}, "reduce_profiles": {},
                                         "hstop_step": {}, "other": {}}
    bench = results / "benchmarks"
    for name, run in scenes.items():
        ranks = sweep.ranks(cfg, run.point.n)
        for rule, r in (("simulate", ranks), ("reduce_profiles", 1)):
            f = bench / rule / f"{name}.tsv"
            if f.is_file():
                out[rule][name] = benchmark_seconds(f) * r
    ranks = sweep.hstop_ranks(cfg)
    for name in chains:
        total = sum(benchmark_seconds(f) for f in (bench / "hstop_step" / name).glob("*.tsv"))
        out["hstop_step"][name] = total * ranks
    for f in bench.rglob("*.tsv"):
        rule = f.relative_to(bench).parts[0]
        if rule not in ("simulate", "reduce_profiles", "hstop_step"):
            out["other"][str(f.relative_to(bench))] = benchmark_seconds(f)
    return out


def scene_bead_seconds(results: Path, scenes: dict) -> float:
    total = 0.0
    for name in scenes:
        manifest = json.loads((results / "scenes" / name / "run" / "manifest.json").read_text())
        total += float(manifest["particle_steps"]) * float(manifest["dt"])
    return total


def fractions(cfg: dict, runs: tuple[dict, dict], core_s: dict, seed: int) -> dict[str, float]:
    """Where seed ``seed``'s jobs lay between the model's bounds, per rule (core-seconds)."""
    one = ({k: r for k, r in runs[0].items() if r.seed == seed},
           {k: r for k, r in runs[1].items() if r.seed == seed})
    lo, up = (cost.estimate(cfg, b, runs=one) for b in ("lower", "upper"))
    out = {}
    for rule in ("simulate", "reduce_profiles", "hstop_step"):
        meas = sum(v for k, v in core_s[rule].items()
                   if k in (one[1] if rule == "hstop_step" else one[0]))
        a, b = lo.rules[rule].core_seconds, up.rules[rule].core_seconds
        out[rule] = (meas - a) / (b - a) if b > a else math.nan
    return out


def time_v(path: Path) -> dict[str, float]:
    text = path.read_text(errors="replace")
    m = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([\d:.]+)", text)
    parts = [float(p) for p in m[1].split(":")] if m else []
    wall = sum(p * 60 ** k for k, p in enumerate(reversed(parts))) if parts else math.nan
    rc = re.search(r"Exit status: (\d+)", text)
    return {"wall_s": wall, "exit_status": int(rc[1]) if rc else -1}


def peak(path: Path | None, column: int) -> float:
    if path is None or not path.is_file():
        return math.nan
    values = [float(line.split()[column]) for line in path.read_text().splitlines()
              if len(line.split()) > column]
    return max(values) if values else math.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--time", type=Path, help="/usr/bin/time -v output of the run")
    ap.add_argument("--rss", type=Path, help="samples 'epoch MB' of the run's process tree")
    ap.add_argument("--disk", type=Path, help="samples 'epoch used-MB results+logs-MB'")
    ap.add_argument("--calibrate-seed", type=int, default=1)
    ap.add_argument("--json", type=Path, help="write the numbers here as well")
    ap.add_argument("--machine", default="2 idle cores",
                    help="what else ran beside the run (said in the page)")
    args = ap.parse_args()

    cfg = gconfig.load(ROOT / "config" / "config.yaml")
    runs = ({r.name: r for r in sweep.scene_runs(cfg, cfg)},
            {r.name: r for r in sweep.hstop_runs(cfg, cfg)})
    core_s = measured_core_seconds(args.results, cfg, runs)
    with xr.open_dataset(args.results / "hstop" / "hstop.nc") as hs:
        chain_bead_s = float(hs["bead_seconds"].sum())
        chain_cpu_s = float(hs["cpu_seconds"].sum())
    lo, up = (cost.estimate(cfg, b, runs=runs) for b in ("lower", "upper"))
    shipped = cost.expected(lo, up)
    f = fractions(cfg, runs, core_s, args.calibrate_seed)
    saved = dict(cost.BETWEEN_BOUNDS)
    calibrated = cost.expected(lo, up, {**saved, **{k: v for k, v in f.items()
                                                   if math.isfinite(v)}})
    run = time_v(args.time) if args.time else {"wall_s": math.nan, "exit_status": -1}
    stamp = re.search(r"commit `(\w+)`", (args.results / "report" / "headline.md").read_text())
    numbers = {
        "commit": stamp[1] if stamp else "unknown", "machine": args.machine,
        "seeds": sweep.seeds(cfg), "scene_runs": len(runs[0]), "chains": len(runs[1]),
        "wall_s": run["wall_s"], "exit_status": run["exit_status"],
        "core_s": {rule: sum(v.values()) for rule, v in core_s.items()},
        "bead_seconds": {"scenes": scene_bead_seconds(args.results, runs[0]),
                         "chains": chain_bead_s},
        "chain_liggghts_cpu_s": chain_cpu_s,
        "peak_rss_mb": peak(args.rss, 1), "peak_disk_mb": peak(args.disk, 2),
        "disk_left_mb": sum(f.stat().st_size for d in (args.results, args.results.parent / "logs")
                            for f in d.rglob("*") if f.is_file()) / 2 ** 20,
        "predicted_wall_s": {"lower": lo.wall_seconds(2), "upper": up.wall_seconds(2),
                             "expected": shipped.wall_seconds(2),
                             f"expected, calibrated on seed {args.calibrate_seed}":
                                 calibrated.wall_seconds(2)},
        "between_bounds": {"shipped": saved, f"seed {args.calibrate_seed}": f},
        # --time's file is Snakemake's standard error too: its job start and finish times
        "levers": measure_levers(args.results, args.time, cfg),
    }
    print(json.dumps(numbers, indent=1))
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(numbers, indent=1) + "\n")


if __name__ == "__main__":
    main()
