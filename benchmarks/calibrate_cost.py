"""The cost model's machine constants fitted to the LIGGGHTS jobs of a finished run.

``granflow.model.cost.run_wall`` prices a LIGGGHTS job as particle-steps over a throughput,
plus a fixed cost per LIGGGHTS start and one per job::

    wall = particle_steps x step_factor(dt) / (THROUGHPUT_1RANK x speedup(ranks))
           + starts x LIGGGHTS_START_S + JOB_OVERHEAD_S
    step_factor(dt) = (1 - DT_SHARE) + DT_SHARE x min(dt / DT_REF_S, 1)

This reads every ``simulate`` and ``hstop_step`` job of a results tree (its wall seconds from
its Snakemake benchmark file; its particle-steps, ranks and LIGGGHTS starts from the run's
``manifest.json`` or the chain step's probe record, counted the way the model counts them:
the settle, when the run settled a fresh pile, and one start per segment) and fits the three
constants by non-negative least squares on the wall seconds, with ``SPEEDUP_2RANKS`` held at
its value. The default run's jobs all have one time step; ``--dt-runs DIR`` adds the runs of
a convergence study (``DIR/<job>/run/manifest.json``: their LIGGGHTS wall, without a job's
overhead), whose steps span 1e-6 to 2e-4 s, so that the fit can tell ``DT_SHARE``.
``RUN_RATIO_BAND`` is the 10th and 90th percentile of measured over fitted wall of those jobs.

``--phase RESULTS`` adds the ``phase_chain`` jobs of a ``snakemake phase`` run and prints
where they lay between the model's bounds (``cost.phase_chain_cost``) beside
``BETWEEN_BOUNDS["phase_chain"]``.

It also fits ``REDUCE_JOB_S`` and ``REDUCE_ROWS_PER_S`` to the run's ``reduce_profiles``
jobs (their rows counted from each run's manifest), and prints the mean wall seconds of the
jobs that run no LIGGGHTS beside ``FIXED_JOB_S``, and their range over this run and the
small studies given with ``--small NAME=RESULTS`` (the smoke run, an own sweep) beside
``FIXED_JOB_RANGE_S``::

    PYTHONPATH=src .venv/bin/python benchmarks/calibrate_cost.py results [--seed 1] \\
        [--dt-runs results/convergence/jobs] [--small smoke=SMOKE_RESULTS] \\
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
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from default_run import benchmark_seconds
from scipy.optimize import nnls

from granflow.model import config as gconfig
from granflow.model import cost, phase
from granflow.model.scene import Scene

SEED = re.compile(r"/seed~(\d+)")
#: the shipped config, whose phase chains --phase reads
CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"


def _run_cost(run: Path) -> dict:
    """Particle-steps, time step, ranks and LIGGGHTS starts of a run directory
    (``manifest.json``): the settle when the run settled a fresh pile, and one start per
    segment."""
    m = json.loads((run / "manifest.json").read_text())
    return {"ps": float(m["particle_steps"]), "dt": float(m["dt"]), "ranks": int(m["mpi_ranks"]),
            "starts": int((run / "settle.log").is_file()) + len(m["segments"])}


def dt_runs(jobs_dir: Path) -> list[dict]:
    """The LIGGGHTS runs of a convergence study: their wall seconds as the run measured them
    (no job overhead: ``job`` is 0), particle-steps, time step, ranks and starts, and the
    wall seconds of their whole job (``job_wall``: its benchmark file)."""
    out = []
    bench = jobs_dir.parent.parent / "benchmarks" / "convergence_job"
    for manifest in sorted(jobs_dir.glob("*/run/manifest.json")):
        m = json.loads(manifest.read_text())
        name = manifest.parent.parent.name
        out.append({"rule": "convergence", "name": name, "seed": None,
                    "wall": float(m["wall_seconds"]), "job": 0.0,
                    "job_wall": benchmark_seconds(bench / f"{name}.tsv"),
                    **_run_cost(manifest.parent)})
    return out


def reduce_jobs(results: Path) -> list[dict]:
    """(name, rows, wall) of every reduce_profiles job of a results tree, its rows counted
    as the model counts them (granflow.model.cost.reduce_rows) for the run's scene."""
    out = []
    for manifest in sorted((results / "scenes").rglob("run/manifest.json")):
        name = manifest.parent.parent.relative_to(results / "scenes").as_posix()
        bench = results / "benchmarks" / "reduce_profiles" / f"{name}.tsv"
        if bench.is_file():
            m = json.loads(manifest.read_text())
            rows = cost.reduce_rows(Scene.from_dict(m["scene"]), len(m["average_segments"]))
            out.append({"name": name, "wall": benchmark_seconds(bench), "rows": rows})
    return out


def fit_reduce(jobs: list[dict]) -> tuple[float, float]:
    """(REDUCE_JOB_S, REDUCE_ROWS_PER_S) by non-negative least squares on the jobs' walls."""
    coef, _ = nnls(np.array([[1.0, j["rows"]] for j in jobs]),
                   np.array([j["wall"] for j in jobs]))
    return float(coef[0]), 1.0 / coef[1] if coef[1] > 0 else float("inf")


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


@dataclass(frozen=True)
class Fit:
    """The machine constants of granflow.model.cost, as fitted (or as in the code)."""

    throughput: float
    dt_share: float
    start_s: float
    job_s: float

    @classmethod
    def of_code(cls) -> Fit:
        return cls(cost.THROUGHPUT_1RANK, cost.DT_SHARE, cost.LIGGGHTS_START_S,
                   cost.JOB_OVERHEAD_S)


def design(jobs: list[dict]) -> np.ndarray:
    """Columns of the fit: particle-steps over the ranks' speedup, the same times the step's
    ratio to DT_REF_S (at most 1), starts, one per Snakemake job (0 for a study's runs)."""
    rows = []
    for j in jobs:
        ps = j["ps"] / cost.speedup(j["ranks"])
        rows.append([ps, ps * cost.step_ratio(j.get("dt", cost.DT_REF_S)), j["starts"],
                     j.get("job", 1.0)])
    return np.array(rows)


def predict(jobs: list[dict], f: Fit) -> np.ndarray:
    """Wall seconds of ``jobs`` under the constants ``f`` (granflow.model.cost.run_wall)."""
    per_ps = 1.0 / f.throughput
    return design(jobs) @ np.array([per_ps * (1.0 - f.dt_share), per_ps * f.dt_share,
                                    f.start_s, f.job_s])


def fitted_jobs(jobs: list[dict], seed: int | None = None) -> list[dict]:
    """The jobs a fit is made on: the default run's of ``seed`` (all, without one) and every
    study run (no seed)."""
    return [j for j in jobs if seed is None or j["seed"] in (None, seed)]


def fit(jobs: list[dict], seed: int | None = None) -> Fit:
    """The constants fitted to ``jobs`` (the default run's of ``seed`` only, when given, and
    every study run) by non-negative least squares on their wall seconds. With jobs at one
    time step only, the two particle-step columns are one: the step's share is then 0."""
    on = fitted_jobs(jobs, seed)
    if not on:
        raise ValueError(f"no job of seed {seed} to fit")
    a = design(on)
    if np.ptp(a[:, 1] / np.maximum(a[:, 0], 1.0)) < 1e-3:
        a[:, 1] = 0.0
    (fixed_ps, dt_ps, start_s, job_s), _ = nnls(a, np.array([j["wall"] for j in on]))
    total = fixed_ps + dt_ps
    return Fit(1.0 / total if total > 0 else float("inf"),
               float(dt_ps / total) if total > 0 else 0.0, float(start_s), float(job_s))


def ratio_band(jobs: list[dict], f: Fit, seed: int | None = None) -> tuple[float, float]:
    """The 10th and 90th percentile of measured over predicted wall of the fitted jobs."""
    on = fitted_jobs(jobs, seed)
    ratio = np.array([j["wall"] for j in on]) / predict(on, f)
    return float(np.percentile(ratio, 10)), float(np.percentile(ratio, 90))


def phase_jobs(results: Path) -> list[dict]:
    """Each phase chain of a ``snakemake phase`` run: its name and job wall seconds."""
    bench = results / "benchmarks" / "phase_chain"
    return [{"name": str(f.relative_to(bench).with_suffix("")), "wall": benchmark_seconds(f)}
            for f in sorted(bench.rglob("*.tsv"))]


def phase_fraction(jobs: list[dict], config: dict) -> tuple[float, int]:
    """Where the phase chains' core-seconds lay between the model's bounds (the fraction f
    of ``BETWEEN_BOUNDS``), and how many chains lay inside their own bounds."""
    chains = {c.name: c for c in phase.chains(config)}
    lower = upper = measured = 0.0
    inside = 0
    for job in jobs:
        (_, lo, ranks), (_, up, _) = (cost.phase_chain_cost(config, chains[job["name"]], b)
                                      for b in ("lower", "upper"))
        inside += lo <= job["wall"] <= up
        lower += lo * ranks
        upper += up * ranks
        measured += job["wall"] * ranks
    return (measured - lower) / (upper - lower), inside


def fixed_range(data: dict) -> dict[str, tuple[float, float]]:
    """The fastest and slowest job of each rule without LIGGGHTS over the default run and
    the small studies kept beside it."""
    walls: dict[str, list[float]] = {r: list(w) for r, w in data["fixed"].items()}
    for study in data.get("fixed_small", {}).values():
        for rule, w in study.items():
            walls.setdefault(rule, []).extend(w)
    return {rule: (min(w), max(w)) for rule, w in walls.items()}


def read(results: Path, dt_dir: Path | None = None,
         small: dict[str, Path] | None = None) -> dict:
    """The LIGGGHTS jobs, the reduce jobs and the jobs without LIGGGHTS of a results tree,
    a convergence study's runs and the small studies' jobs without LIGGGHTS (what --save
    keeps)."""
    jobs = simulate_jobs(results) + hstop_jobs(results)
    if not jobs:
        raise SystemExit(f"{results}: no simulate or hstop_step job with its benchmark")
    return {"jobs": jobs, "dt_runs": dt_runs(dt_dir) if dt_dir else [],
            "reduce": reduce_jobs(results), "fixed": fixed_jobs(results),
            "fixed_small": {name: fixed_jobs(tree) for name, tree in (small or {}).items()}}


def report(data: dict, seed: int | None) -> None:
    jobs = data["jobs"] + data.get("dt_runs", [])
    f, code = fit(jobs, seed), Fit.of_code()
    n_on = len(fitted_jobs(jobs, seed))
    band = ratio_band(jobs, f, seed)
    print(f"fit on {n_on} of {len(jobs)} jobs" + (f" (seed {seed} and the study runs)"
                                                  if seed is not None else ""))
    print("| constant | in the code | fitted |\n|---|---|---|")
    for label, now, new in (
            ("THROUGHPUT_1RANK", f"{code.throughput:.3g}", f"{f.throughput:.3g}"),
            ("DT_SHARE", f"{code.dt_share:.2f}", f"{f.dt_share:.2f}"),
            ("LIGGGHTS_START_S", f"{code.start_s:.2f}", f"{f.start_s:.2f}"),
            ("JOB_OVERHEAD_S", f"{code.job_s:.2f}", f"{f.job_s:.2f}"),
            ("RUN_RATIO_BAND", f"{cost.RUN_RATIO_BAND[0]:.2f}-{cost.RUN_RATIO_BAND[1]:.2f}",
             f"{band[0]:.2f}-{band[1]:.2f}")):
        print(f"| {label} | {now} | {new} |")
    print("\n| rule | jobs | measured wall (s) | code's constants (s) | fitted (s) | "
          "fitted: median abs. error of a job |\n|---|---|---|---|---|---|")
    for rule in ("simulate", "hstop_step", "convergence"):
        sub = [job for job in jobs if job["rule"] == rule]
        if not sub:
            continue
        wall = np.array([job["wall"] for job in sub])
        now, new = predict(sub, code), predict(sub, f)
        print(f"| {rule} | {len(sub)} | {wall.sum():,.0f} | {now.sum():,.0f} | "
              f"{new.sum():,.0f} | {np.median(np.abs(new / wall - 1)):.0%} |")
    if data.get("reduce"):
        job_s, rate = fit_reduce(data["reduce"])
        print(f"\nreduce_profiles, {len(data['reduce'])} jobs: REDUCE_JOB_S "
              f"{cost.REDUCE_JOB_S:.2f} in the code, {job_s:.2f} fitted; REDUCE_ROWS_PER_S "
              f"{cost.REDUCE_ROWS_PER_S:.3g} in the code, {rate:.3g} fitted")
    if data.get("phase"):
        f_phase, inside = phase_fraction(data["phase"], gconfig.load(CONFIG))
        print(f"\nphase_chain, {len(data['phase'])} chains ({inside} inside their bounds): "
              f"BETWEEN_BOUNDS {cost.BETWEEN_BOUNDS['phase_chain']:.2f} in the code, "
              f"{f_phase:.2f} measured")
    ranges = fixed_range(data)
    print("\n| rule without LIGGGHTS | jobs | FIXED_JOB_S in the code (s) | measured mean (s) | "
          "FIXED_JOB_RANGE_S (s) | measured range (s) |\n|---|---|---|---|---|---|")
    for rule, walls in data["fixed"].items():
        lo, up = cost.fixed_range(rule)
        print(f"| {rule} | {len(walls)} | {cost.FIXED_JOB_S[rule]:.2f} | "
              f"{sum(walls) / len(walls):.2f} | {lo:.2f}-{up:.2f} | "
              f"{ranges[rule][0]:.2f}-{ranges[rule][1]:.2f} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("source", type=Path, help="a results tree, or a JSON file --save wrote")
    ap.add_argument("--seed", type=int, default=None, help="fit on this seed's jobs only")
    ap.add_argument("--save", type=Path, help="keep the jobs read (JSON) to fit again later")
    ap.add_argument("--dt-runs", type=Path, help="a convergence study's jobs folder")
    ap.add_argument("--small", action="append", default=[], metavar="NAME=RESULTS",
                    help="a small study's results folder (its jobs without LIGGGHTS)")
    ap.add_argument("--phase", type=Path, help="a `snakemake phase` run's results folder")
    args = ap.parse_args()
    small = dict(item.split("=", 1) for item in args.small)
    data = json.loads(args.source.read_text()) if args.source.is_file() else read(
        args.source, args.dt_runs, {k: Path(v) for k, v in small.items()})
    if args.phase:
        data["phase"] = phase_jobs(args.phase)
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
