"""The run's clock replayed on a finished results tree: how far its time left would have been off.

``granflow.present.progress.Clock`` prices the jobs a run plans and, once a minute, turns
what the files say into a time left. This replays it on a results tree that a run from an
empty ``results/`` left, with the prices of this commit: each LIGGGHTS job (scene runs, their
reductions, h_stop chains, phase chains) is a unit priced as the banner prices it
(``plan_price.price_plan`` on the jobs the run planned at its start), and each unit's
intervals are read from its benchmark files (a job ends when its file is written, its
``s`` seconds before that it began). Every 60 s from the first start to the last end, the
clock is given what was finished and the core-seconds spent by then, and its time left is
set against the time that really was left. The jobs without LIGGGHTS (collections, fits,
figures) are left out: they are seconds each.

    PYTHONPATH=src .venv/bin/python benchmarks/clock_replay.py RESULTS [--config FILE]

prints the worst ratio either way once 10 % of the priced work was done (the measure of
``target_walls.py``), over every reading and over those with a minute or more left (a
clock a few seconds off in the last seconds is a large ratio of nothing), and where.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from default_run import benchmark_seconds

from granflow.model import config as gconfig
from granflow.model import phase, sweep
from granflow.present import plan_price, progress
from granflow.present.plan_price import PlannedJob

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Interval:
    start: float
    end: float


def _interval(bench: Path) -> Interval:
    end = bench.stat().st_mtime
    return Interval(end - benchmark_seconds(bench), end)


def study(results: Path, cfg: dict) -> plan_price.Study:
    """What the price reads of the tree's study: the config, its scene runs and h_stop chains
    by name, named against the shipped config (as the workflow names them)."""
    ref = gconfig.load(ROOT / "config" / "config.yaml")
    return plan_price.Study(cfg, {r.name: r for r in sweep.scene_runs(cfg, ref)},
                            {r.name: r for r in sweep.hstop_runs(cfg, ref)}, str(results))


def planned(results: Path, study_: plan_price.Study
            ) -> tuple[list[PlannedJob], dict[str, list[Interval]]]:
    """The LIGGGHTS jobs of the tree as the run planned them at its start, and each one's
    intervals by the job's benchmark file (a chain: its steps')."""
    bench = results / "benchmarks"
    jobs, spans = [], {}
    for name in study_.runs:
        for rule in ("simulate", "reduce_profiles"):
            f = bench / rule / f"{name}.tsv"
            if f.is_file():
                jobs.append(PlannedJob(rule, {"scene": name}, (), (), str(f)))
                spans[str(f)] = [_interval(f)]
    for name in study_.hstop_runs:
        steps = sorted((bench / "hstop_step" / name).glob("step~*.tsv"))
        if steps:
            f = bench / "hstop_step" / name / "step~0.tsv"
            jobs.append(PlannedJob("hstop_step", {"case": name, "k": "0"}, (), (), str(f)))
            spans[str(f)] = [_interval(s) for s in steps]
    for chain in phase.chains(study_.config):
        f = bench / "phase_chain" / f"{chain.name}.tsv"
        if f.is_file():
            jobs.append(PlannedJob("phase_chain", chain.wildcards, (), (), str(f)))
            spans[str(f)] = [_interval(f)]
    return jobs, spans


def replay(results: Path, cfg: dict, every: float = 60.0, cores: int = 2) -> list[dict]:
    """One reading a minute: the share done, the clock's time left and the real one (s)."""
    study_ = study(results, cfg)
    jobs, spans = planned(results, study_)
    units = progress.units(plan_price.price_plan(jobs, study_))
    clock = progress.Clock(units, cores=cores, start=0.0)
    t0 = min(i.start for s in spans.values() for i in s)
    t_end = max(i.end for s in spans.values() for i in s)
    rows, t = [], t0
    while t < t_end:
        seen = {}
        for u in units:
            ivs = spans[u.job.benchmark]
            spent = sum(min(max(t - i.start, 0.0), i.end - i.start) for i in ivs) * u.ranks
            seen[u.key] = progress.Seen(all(i.end <= t for i in ivs), spent)
        clock.update(seen)
        rows.append({"t": t - t0, "share": clock.share_done(), "left": clock.left(),
                     "real": t_end - t, "rate": clock.rate()})
        t += every
    return rows


def worst(rows: list[dict], last_s: float = 0.0) -> tuple[float, dict | None]:
    """The worst ratio either way once 10 % of the priced work was done, and its row; with
    ``last_s``, leaving out the readings with less than that really left."""
    out, at = 1.0, None
    for r in rows:
        if r["share"] < 0.1 or r["left"] <= 0 or r["real"] <= max(0.0, last_s):
            continue
        ratio = max(r["left"] / r["real"], r["real"] / r["left"])
        if ratio > out:
            out, at = ratio, r
    return out, at


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--config", type=Path, default=ROOT / "config" / "config.yaml")
    args = ap.parse_args()
    rows = replay(args.results, gconfig.load(args.config))
    print(f"{len(rows)} readings, {rows[-1]['t'] / 60:.1f} min from the first start to the "
          "last end")
    for what, last_s in (("every reading", 0.0), ("with a minute or more left", 60.0)):
        ratio, at = worst(rows, last_s)
        print(f"worst after 10 % of the work, {what}: {ratio:.2f}x")
        if at is not None:
            print(f"  at {at['t'] / 60:.1f} min, {100 * at['share']:.0f} % done: "
                  f"{at['left'] / 60:.1f} min left said, {at['real'] / 60:.1f} min real, "
                  f"rate {at['rate']:.2f}")


if __name__ == "__main__":
    main()
