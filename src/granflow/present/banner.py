"""The cost banner: the price of the jobs Snakemake plans for the targets asked, printed
once the plan is made, by a run and by a dry run alike.

Snakemake knows the targets' jobs only after it has built its DAG, after the Snakefile is
read. It then logs its job-count table (a run before its first job, a dry run too), and
:func:`install`'s handler answers that message: it reads the DAG's jobs
(:func:`granflow.present.plan_price.planned_jobs`), prices each
(:func:`~granflow.present.plan_price.price_plan`) and prints :func:`banner_text` to stderr,
once. The counts of its table are Snakemake's own, rule by rule; an h_stop chain's one
planned step carries the rest of its chain.
"""

from __future__ import annotations

import contextlib
import logging
import sys
from collections.abc import Callable
from typing import Any, TextIO

from granflow.present import plan_price
from granflow.present.plan_price import BOUNDS, Priced, Study

#: the logger Snakemake writes its messages to, and its event of the job-count table
SNAKEMAKE_LOGGER = "snakemake.logging"
RUN_INFO = "run_info"


def duration(seconds: float) -> str:
    """Seconds as a person reads them: seconds under a minute, minutes with one decimal
    under ten minutes and whole minutes under an hour, hours with one decimal beyond."""
    if seconds < 60:
        return f"{seconds:.0f} s"
    if seconds < 600:
        return f"{seconds / 60:.1f} min"
    if seconds < 3600:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _core(seconds: float, hours: bool) -> str:
    return f"{seconds / (3600 if hours else 60):.2f}"


def banner_text(priced: list[Priced], study: Study, cores: int) -> str:
    """The banner: jobs and core time per rule under each bound, the wall time on
    ``cores`` cores, and how many of the study's scene runs and h_stop chains are left."""
    rules: dict[str, list[Priced]] = {}
    for p in priced:
        rules.setdefault(p.job.rule, []).append(p)
    tot = plan_price.totals(priced, cores)
    hours = tot.core_s["upper"] >= 3600
    unit = "core-h" if hours else "core-min"
    cfg = study.config
    lines = [(f"granflow estimate of the jobs Snakemake plans: {len(priced)} jobs, fidelity "
              f"{cfg.get('fidelity')}, {cores} cores"),
             f"| rule | jobs | {' | '.join(f'{b} ({unit})' for b in BOUNDS)} |",
             "|---|---|" + "---|" * len(BOUNDS)]
    for rule, jobs in sorted(rules.items(), key=lambda kv: -sum(p.core_s["expected"]
                                                                 for p in kv[1])):
        cells = " | ".join(_core(sum(p.core_s[b] for p in jobs), hours) for b in BOUNDS)
        lines.append(f"| {rule} | {len(jobs)} | {cells} |")
    lines.append(f"| total | {len(priced)} | "
                 + " | ".join(_core(tot.core_s[b], hours) for b in BOUNDS) + " |")
    lines.append(f"| wall on {cores} cores | | "
                 + " | ".join(duration(tot.wall_s[b]) for b in BOUNDS) + " |")
    scenes = sum(p.job.rule == "simulate" for p in priced)
    chains = len({p.unit for p in priced if p.job.rule == "hstop_step"})
    notes = [("lower: every scene steady after two steady windows, every h_stop chain's "
              "lowest probe flowing at once; upper: every scene to timing.max_time, every "
              "chain through all its probes; expected: between them where the quick "
              "preset's runs lay (granflow.model.cost.BETWEEN_BOUNDS); a job that runs no "
              "LIGGGHTS between the fastest and slowest measured job of its rule, expected "
              "at the default run's mean (granflow.model.cost.FIXED_JOB_RANGE_S); a run of "
              "fixed length within the measured spread of a run's price "
              "(granflow.model.cost.RUN_RATIO_BAND)")]
    if chains:
        notes.append("an h_stop chain shows Snakemake one step at a time (a checkpoint): "
                     "its planned step is priced with the rest of its chain")
    if any(p.job.rule == "ladder_study" for p in priced):
        notes.append("a ladder study is a nested Snakemake run of its rung's own config "
                     f"on {plan_price.LADDER_THREADS} threads")
    unpriced = [p for p in priced if p.unpriced]
    if unpriced:
        notes.append(f"{len(unpriced)} jobs not priced by the model, counted as jobs without "
                     f"LIGGGHTS: {unpriced[0].job.rule} ({unpriced[0].unpriced})"
                     + (" and others" if len(unpriced) > 1 else ""))
    lines += notes
    lines.append(f"left to run: {scenes} of {len(study.runs)} scene runs, {chains} of "
                 f"{len(study.hstop_runs)} h_stop chains (finished ones in {study.results} "
                 "are not counted)")
    return "\n".join(lines)


def plan_banner(dag: Any, study: Study, cores: int) -> str:
    """The banner of a Snakemake DAG's planned jobs; never raises."""
    try:
        priced = plan_price.price_plan(plan_price.planned_jobs(dag), study)
        return banner_text(priced, study, cores)
    except Exception as err:  # noqa: BLE001 - the estimate must never stop a run
        return f"granflow estimate: not available ({type(err).__name__}: {err})"


class _PlanHandler(logging.Handler):
    """Prints the banner when Snakemake logs its first job-count table."""

    def __init__(self, workflow: Any, study: Study, cores: Callable[[], int],
                 out: TextIO) -> None:
        super().__init__(level=logging.INFO)
        self.workflow, self.study, self.cores, self.out = workflow, study, cores, out
        self.printed = False

    def emit(self, record: logging.LogRecord) -> None:
        if self.printed or getattr(record, "event", None) != RUN_INFO:
            return
        self.printed = True
        with contextlib.suppress(Exception):  # a message must never stop the run
            print(plan_banner(self.workflow.dag, self.study, self.cores()), file=self.out,
                  flush=True)


def install(workflow: Any, study: Study, cores: Callable[[], int],
            out: TextIO = sys.stderr, logger: logging.Logger | None = None) -> logging.Handler:
    """Print the banner of the Snakemake ``workflow``'s plan once, when its job-count table
    is logged (after the DAG is built: a run and a dry run alike); returns the handler."""
    handler = _PlanHandler(workflow, study, cores, out)
    (logger or logging.getLogger(SNAKEMAKE_LOGGER)).addHandler(handler)
    return handler
