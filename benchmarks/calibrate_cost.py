"""The cost model's machine constants fitted to the LIGGGHTS jobs of a finished run.

``granflow.model.cost.run_wall`` prices a LIGGGHTS job as particle-steps over a throughput,
plus a fixed cost per LIGGGHTS start and one per job::

    wall = particle_steps / (THROUGHPUT_1RANK x speedup(ranks))
           + starts x LIGGGHTS_START_S + JOB_OVERHEAD_S

This reads every ``simulate`` and ``hstop_step`` job of a results tree (its wall seconds from
its Snakemake benchmark file; its particle-steps, ranks and LIGGGHTS starts from the run's
``manifest.json`` or the chain step's probe record, counted the way the model counts them:
the settle, when the run settled a fresh pile, and one start per segment) and fits the three
constants by non-negative least squares on the wall seconds, with ``SPEEDUP_2RANKS`` held at
its value. It prints the fit beside the constants in the code, each rule's measured wall
seconds beside what either set predicts for the same jobs, and the mean wall seconds of the
jobs that run no LIGGGHTS beside ``FIXED_JOB_S``::

    PYTHONPATH=src .venv/bin/python benchmarks/calibrate_cost.py results [--seed 1] \\
        [--save reference/speed/cost-jobs.json]
    PYTHONPATH=src .venv/bin/python benchmarks/calibrate_cost.py reference/speed/cost-jobs.json \\
        --seed 1

``--seed K`` fits on the jobs of seed K only and shows the prediction for all the jobs, so
the other seeds are jobs the fit has not seen. ``--save`` keeps the jobs read (a few tens of
kB), so that the fit can be made again once the results are gone.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
from default_run import benchmark_seconds
from scipy.optimize import nnls

from granflow.model import cost

SEED = re.compile(r"/seed~(\d+)")


def _run_cost(run: Path) -> dict:
    """Particle-steps, ranks and LIGGGHTS starts of a run directory (``manifest.json``):
    the settle when the run settled a fresh pile, and one start per segment."""
    m = json.loads((run / "manifest.json").read_text())
    return {"ps": float(m["particle_steps"]), "ranks": int(m["mpi_ranks"]),
            "starts": int((run / "settle.log").is_file()) + len(m["segments"])}


def simulate_jobs(results: Path) -> list[dict]:
    """(rule, name, seed, wall, particle-steps, ranks, starts) of every scene run."""
    out = []
    for manifest in sorted((results / "scenes").rglob("run/manifest.json")):
        name = manifest.parent.parent.relative_to(results / "scenes").as_posix()
        bench = results / "benchmarks" / "simulate" / f"{name}.tsv"
        if not bench.is_file():
            continue
        out.append({"rule": "simulate", "name": name, "wall": benchmark_seconds(bench),
                    "seed": int(SEED.search("/" + name)[1]), **_run_cost(manifest.parent)})
    return out


def hstop_jobs(results: Path) -> list[dict]:
    """The same of every h_stop chain step: the probe it added to its chain's record."""
    out = []
    bench_root = results / "benchmarks" / "hstop_step"
    for step in sorted((results / "hstop").rglob("step~*.json")):
        k = int(step.stem.split("~")[1])
        chain = step.parent.relative_to(results / "hstop").as_posix()
        bench = bench_root / chain / f"step~{k}.tsv"
        record = json.loads(step.read_text())
        if not bench.is_file() or len(record["probes"]) <= k:
            continue
        probe = record["probes"][k]
        run = Path(probe["run"])
        run = run if run.is_absolute() else results.parent / run
        if not (run / "manifest.json").is_file():
            continue
        out.append({"rule": "hstop_step", "name": f"{chain}/step~{k}",
                    "seed": int(SEED.search("/" + chain)[1]), "wall": benchmark_seconds(bench),
                    **_run_cost(run)})
    return out


def design(jobs: list[dict]) -> np.ndarray:
    """Columns of the fit: particle-steps over the ranks' speedup, starts, one per job."""
    return np.array([[j["ps"] / cost.speedup(j["ranks"]), j["starts"], 1.0] for j in jobs])


def predict(jobs: list[dict], inv_throughput: float, start_s: float, job_s: float
            ) -> np.ndarray:
    return design(jobs) @ np.array([inv_throughput, start_s, job_s])


def fit(jobs: list[dict], seed: int | None = None) -> tuple[float, float, float]:
    """(THROUGHPUT_1RANK, LIGGGHTS_START_S, JOB_OVERHEAD_S) fitted to ``jobs`` (those of
    ``seed`` only, when given) by non-negative least squares on their wall seconds."""
    on = [j for j in jobs if seed is None or j["seed"] == seed]
    if not on:
        raise ValueError(f"no job of seed {seed} to fit")
    coef, _ = nnls(design(on), np.array([j["wall"] for j in on]))
    return (1.0 / coef[0] if coef[0] > 0 else float("inf"), float(coef[1]), float(coef[2]))


def read(results: Path) -> dict:
    """The LIGGGHTS jobs and the jobs without LIGGGHTS of a results tree (what --save keeps)."""
    jobs = simulate_jobs(results) + hstop_jobs(results)
    if not jobs:
        raise SystemExit(f"{results}: no simulate or hstop_step job with its benchmark")
    return {"jobs": jobs, "fixed": fixed_jobs(results)}


def report(data: dict, seed: int | None) -> None:
    jobs = data["jobs"]
    t, s, j = fit(jobs, seed)
    n_on = sum(seed is None or job["seed"] == seed for job in jobs)
    print(f"fit on {n_on} of {len(jobs)} jobs" + (f" (seed {seed})" if seed is not None else ""))
    print("| constant | in the code | fitted |\n|---|---|---|")
    for label, now, new in (("THROUGHPUT_1RANK", f"{cost.THROUGHPUT_1RANK:.3g}", f"{t:.3g}"),
                            ("LIGGGHTS_START_S", f"{cost.LIGGGHTS_START_S:.2f}", f"{s:.2f}"),
                            ("JOB_OVERHEAD_S", f"{cost.JOB_OVERHEAD_S:.2f}", f"{j:.2f}")):
        print(f"| {label} | {now} | {new} |")
    print("\n| rule | jobs | measured wall (s) | code's constants (s) | fitted (s) | "
          "fitted: median abs. error of a job |\n|---|---|---|---|---|---|")
    code = (1.0 / cost.THROUGHPUT_1RANK, cost.LIGGGHTS_START_S, cost.JOB_OVERHEAD_S)
    for rule in ("simulate", "hstop_step"):
        sub = [job for job in jobs if job["rule"] == rule]
        if not sub:
            continue
        wall = np.array([job["wall"] for job in sub])
        now, new = predict(sub, *code), predict(sub, 1.0 / t, s, j)
        print(f"| {rule} | {len(sub)} | {wall.sum():,.0f} | {now.sum():,.0f} | "
              f"{new.sum():,.0f} | {np.median(np.abs(new / wall - 1)):.0%} |")
    print("\n| rule without LIGGGHTS | jobs | FIXED_JOB_S in the code (s) | measured mean (s) | "
          "range (s) |\n|---|---|---|---|---|")
    for rule, walls in data["fixed"].items():
        print(f"| {rule} | {len(walls)} | {cost.FIXED_JOB_S[rule]:.1f} | "
              f"{sum(walls) / len(walls):.1f} | {min(walls):.1f}-{max(walls):.1f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", type=Path, help="a results tree, or a JSON file --save wrote")
    ap.add_argument("--seed", type=int, default=None, help="fit on this seed's jobs only")
    ap.add_argument("--save", type=Path, help="keep the jobs read (JSON) to fit again later")
    args = ap.parse_args()
    data = json.loads(args.source.read_text()) if args.source.is_file() else read(args.source)
    if args.save:
        args.save.write_text(json.dumps(data, indent=0, sort_keys=True) + "\n")
    report(data, args.seed)


def fixed_jobs(results: Path) -> dict[str, list[float]]:
    """Wall seconds of every job of each rule that runs no LIGGGHTS (its benchmark files)."""
    out: dict[str, list[float]] = {}
    for rule in sorted(cost.FIXED_JOB_S):
        walls = [benchmark_seconds(f) for f in (results / "benchmarks" / rule).rglob("*.tsv")]
        if walls:
            out[rule] = walls
    return out


if __name__ == "__main__":
    main()
