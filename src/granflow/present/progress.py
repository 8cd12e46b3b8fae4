"""A run-level ETA in the terminal: one line, the priced work done, the jobs finished and the
time left.

The clock's units are the jobs Snakemake plans when the run starts, priced as the cost
banner prices them (:func:`granflow.present.plan_price.price_plan`, expected core-seconds);
an h_stop chain, whose steps Snakemake adds one at a time, is one unit. At each tick
:func:`observe` reads the run's files, only those written since the clock started: a job is
finished when its benchmark file is written (a rule without one: every output), and what it
took is that file's seconds on its ranks; it runs from when its log appears (Snakemake
removes a job's log before the job starts). A chain is finished when its last step's status
ends it (or its summary is written); what it took is the sum of its steps' benchmark
files.

* **The count never falls**: a unit once finished stays finished, and the units are the
  plan's at the start, whatever Snakemake's DAG adds later.
* **The time left** is the price of what is left, times the measured rate of what is done:
  ``r = (measured + K) / (priced + K)`` over the finished units and the running ones already
  past their price, with ``K`` = :data:`PRIOR_SHARE` of the whole plan's price, so a few
  short jobs move ``r`` little. A running unit's time so far comes off its part (down to
  :data:`LEFT_FLOOR` of it). The wall time is what is left over the cores, never less than
  the largest part left on its ranks.
* **Cadence**: one line when the run starts, then one every :data:`EVERY_S` seconds of wall
  time, from a thread of the Snakemake process.
"""

from __future__ import annotations

import contextlib
import json
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from granflow.present import plan_price
from granflow.present.plan_price import PlannedJob, Priced, Study

#: seconds between two progress lines
EVERY_S = 60.0
#: the weight of the price against the measurements in the rate: this share of the plan's
#: whole price counts as done at the price
PRIOR_SHARE = 0.1
#: the rate is kept within these (a measurement gone wrong cannot make hours of seconds)
RATE_LIMITS = (0.2, 5.0)
#: a unit not finished has at least this share of its (rate-corrected) price left
LEFT_FLOOR = 0.1
#: a file counts as this run's when written at most this long before the clock started
FRESH_SLACK_S = 2.0
#: how the line counts the units of each rule (others: "other jobs")
LABELS = {"simulate": "scene runs", "hstop_step": "h_stop chains",
          "phase_chain": "phase chains", "ladder_study": "ladder studies",
          "ablation_scene": "ablation runs", "ablation_hstop": "ablation runs",
          "convergence_job": "convergence jobs"}
OTHER = "other jobs"


@dataclass(frozen=True)
class Unit:
    """One unit of the clock: a planned job (a chain: its planned step and those after)."""

    key: str
    label: str
    price: float  # expected core-seconds
    ranks: int
    job: PlannedJob


@dataclass(frozen=True)
class Seen:
    """What the files say of a unit: finished, and the core-seconds it has taken so far."""

    done: bool = False
    spent: float = 0.0


def units(priced: list[Priced]) -> list[Unit]:
    """The clock's units of a priced plan; targets (no outputs) are none."""
    out: dict[str, Unit] = {}
    for p in priced:
        if p.unit and p.unit not in out:
            out[p.unit] = Unit(p.unit, LABELS.get(p.job.rule, OTHER), p.core_s["expected"],
                               p.ranks, p.job)
    return list(out.values())


def _hms(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


@dataclass
class Clock:
    """The units' state (finished, core-seconds taken) and the line it gives."""

    units: list[Unit]
    cores: int = 2
    start: float = field(default_factory=time.monotonic)
    done: set[str] = field(default_factory=set)
    spent: dict[str, float] = field(default_factory=dict)
    #: the largest share done shown so far (the line's percentage never falls)
    shown: float = 0.0

    def update(self, seen: Mapping[str, Seen]) -> None:
        """Take one reading of the files: a finished unit stays finished, time taken only
        grows."""
        for u in self.units:
            s = seen.get(u.key)
            if s is None:
                continue
            if s.done:
                self.done.add(u.key)
            self.spent[u.key] = max(self.spent.get(u.key, 0.0), s.spent)

    @property
    def total(self) -> float:
        return sum(u.price for u in self.units)

    def rate(self) -> float:
        """Measured core-seconds over priced ones (module docstring), within RATE_LIMITS."""
        k = PRIOR_SHARE * self.total
        measured = priced = 0.0
        for u in self.units:
            s = self.spent.get(u.key, 0.0)
            if (u.key in self.done and s > 0) or s > u.price:
                measured += s
                priced += u.price
        if priced + k <= 0:
            return 1.0
        return min(max((measured + k) / (priced + k), RATE_LIMITS[0]), RATE_LIMITS[1])

    def left(self) -> float:
        """Wall seconds left: each unfinished unit's rate-corrected price less its time so
        far, over the cores, never less than the largest part on its ranks."""
        r = self.rate()
        core = longest = 0.0
        for u in self.units:
            if u.key in self.done:
                continue
            part = max(r * u.price - self.spent.get(u.key, 0.0), LEFT_FLOOR * r * u.price)
            core += part
            longest = max(longest, part / max(1, u.ranks))
        return max(core / max(1, self.cores), longest)

    def share_done(self) -> float:
        """The priced work done: finished units whole, running ones by their time so far."""
        total = self.total
        if total <= 0:
            return 1.0
        r = self.rate()
        done = sum(u.price if u.key in self.done else
                   min(self.spent.get(u.key, 0.0) / r, (1 - LEFT_FLOOR) * u.price)
                   for u in self.units)
        self.shown = max(self.shown, done / total)
        return self.shown

    def line(self, now: float | None = None) -> str:
        """One progress line (``now``: the clock's time, default ``time.monotonic()``)."""
        elapsed = (time.monotonic() if now is None else now) - self.start
        counts: dict[str, list[int]] = {}
        for u in self.units:
            c = counts.setdefault(u.label, [0, 0])
            c[0] += u.key in self.done
            c[1] += 1
        labels = [lb for lb in LABELS.values() if lb in counts] + (
            [OTHER] if OTHER in counts else [])
        finished = ", ".join(f"{counts[lb][0]} of {counts[lb][1]} {lb}"
                             for lb in dict.fromkeys(labels))
        pct = 100.0 * self.share_done()
        return (f"granflow progress: {pct:.0f} % of the priced work done ({finished} "
                f"finished), {_hms(elapsed)} elapsed, about {_hms(self.left())} left at "
                f"{self.rate():.2g}x the price")


# ---- reading the files -----------------------------------------------------------------------
def _fresh(path: str | Path, since: float) -> bool:
    try:
        return Path(path).stat().st_mtime >= since - FRESH_SLACK_S
    except OSError:
        return False


def benchmark_seconds(path: str | Path) -> float | None:
    """The wall seconds (column ``s``) of a Snakemake benchmark file; None when unreadable."""
    try:
        head, row = Path(path).read_text().splitlines()[:2]
        return float(row.split("\t")[head.split("\t").index("s")])
    except (OSError, ValueError):
        return None


def _status(step: Path) -> str | None:
    """A chain step's status word ("probing" while it goes on), None when unreadable."""
    try:
        return str(json.loads(step.read_text())["status"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _step(path: Path) -> int:
    return int(path.stem.rsplit("~", 1)[1])


def _job_seen(u: Unit, since: float, running: dict[str, float], now: float) -> Seen:
    job = u.job
    if job.benchmark and _fresh(job.benchmark, since):
        seconds = benchmark_seconds(job.benchmark)
        return Seen(True, (seconds or 0.0) * u.ranks)
    if not job.benchmark and job.outputs and all(_fresh(f, since) for f in job.outputs):
        return Seen(True, (now - running.get(u.key, now)) * u.ranks)
    if any(_fresh(f, since) for f in job.logs):
        return Seen(False, (now - running.setdefault(u.key, now)) * u.ranks)
    return Seen()


def _chain_seen(u: Unit, since: float, running: dict[str, float], now: float) -> Seen:
    """A chain from its step files: ``step~K.json`` (outputs), their benchmarks and logs."""
    job = u.job
    steps = sorted((p for p in Path(job.outputs[0]).parent.glob("step~*.json")
                    if _fresh(p, since)), key=_step)
    spent = 0.0
    benched = set()
    if job.benchmark:
        for b in Path(job.benchmark).parent.glob("step~*.tsv"):
            if _fresh(b, since):
                spent += (benchmark_seconds(b) or 0.0) * u.ranks
                benched.add(_step(b))
    done = _fresh(Path(job.outputs[0]).parent / "hstop.json", since) or (
        bool(steps) and _status(steps[-1]) not in ("probing", None))
    if not done and job.logs:
        for log in Path(job.logs[0]).parent.glob("step~*.log"):
            if _fresh(log, since) and _step(log) not in benched:
                spent += (now - running.setdefault(f"{u.key}/{log.name}", now)) * u.ranks
    return Seen(done, spent)


def observe(units_: list[Unit], since: float, running: dict[str, float],
            now: float) -> dict[str, Seen]:
    """Each unit's state from the files written since ``since`` (``time.time()`` of the
    clock's start); ``running`` keeps when a unit (or a chain's step) was first seen
    running, ``now`` is the time of this reading."""
    out = {}
    for u in units_:
        seen = _chain_seen if u.job.rule == "hstop_step" else _job_seen
        out[u.key] = seen(u, since, running, now)
    return out


def start_clock(workflow: Any, study: Study, cores: Callable[[], int],
                every: float = EVERY_S, out: TextIO = sys.stderr) -> threading.Thread | None:
    """Print a progress line at the start, then every ``every`` seconds while the Snakemake
    ``workflow`` runs: a daemon thread reading the files of the jobs ``workflow.dag``
    plans; it never raises into the run."""
    try:
        priced = plan_price.price_plan(plan_price.planned_jobs(workflow.dag), study)
        clock = Clock(units(priced), cores=cores())
    except Exception:  # noqa: BLE001 - no clock rather than a stopped run
        return None
    since, running = time.time(), {}

    def loop() -> None:
        while True:
            with contextlib.suppress(Exception):  # a file changed under us: next time
                clock.update(observe(clock.units, since, running, time.time()))
                print(clock.line(), file=out, flush=True)
            time.sleep(every)

    thread = threading.Thread(target=loop, name="granflow-progress", daemon=True)
    thread.start()
    return thread
