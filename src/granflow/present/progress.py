"""A run-level ETA in the terminal: jobs done of those planned, and the time left.

Each planned job weighs its predicted core-seconds (:func:`granflow.model.cost.estimate`,
upper bound; a job the model does not price weighs ``JOB_OVERHEAD_S``). The time left is the
elapsed time scaled by the weight still to run over the weight done, so the cost model sets
only the proportions and the machine's own pace sets the scale; before the first job ends it
is the model's wall time on the run's cores.
"""

from __future__ import annotations

import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, TextIO

from granflow.model import cost


def job_key(rule: str, wildcards: Mapping[str, str]) -> str:
    """The name the cost model gives a job: its scene run, or its chain's step."""
    if rule in ("simulate", "reduce_profiles"):
        return str(wildcards.get("scene", ""))
    if rule == "hstop_step":
        return f"{wildcards.get('case', '')}/step~{wildcards.get('k', '')}"
    if rule == "hstop_summary":
        return str(wildcards.get("case", ""))
    return ""


def weights(estimate: cost.Estimate) -> dict[tuple[str, str], float]:
    """(rule, job name) -> predicted core-seconds of that job."""
    return {(rule_name, name): core_s for rule_name, rule in estimate.rules.items()
            for name, core_s in rule.per_job.items()}


@dataclass
class Clock:
    """Elapsed time, and the time left from the weights of the jobs done and to run."""

    weights: Mapping[tuple[str, str], float]
    cores: int = 2
    start: float = field(default_factory=time.monotonic)

    def weight(self, rule: str, wildcards: Mapping[str, str]) -> float:
        return self.weights.get((rule, job_key(rule, wildcards)), cost.JOB_OVERHEAD_S)

    def line(self, done: Iterable[tuple[str, Mapping[str, str]]],
             todo: Iterable[tuple[str, Mapping[str, str]]], now: float | None = None) -> str:
        """One progress line from the jobs done and those still to run."""
        done, todo = list(done), list(todo)
        w_done = sum(self.weight(r, w) for r, w in done)
        w_todo = sum(self.weight(r, w) for r, w in todo)
        elapsed = (time.monotonic() if now is None else now) - self.start
        if not todo:
            left = 0.0
        elif w_done > 0 and elapsed > 0:
            left = elapsed * w_todo / w_done
        else:
            left = w_todo / max(1, self.cores)
        return (f"granflow progress: {len(done)} of {len(done) + len(todo)} jobs done, "
                f"{_hms(elapsed)} elapsed, about {_hms(left)} left")


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def start_clock(workflow: Any, config: Mapping[str, Any], results: str,
                runs: tuple[Mapping[str, Any], Mapping[str, Any]], every: float = 30.0,
                out: TextIO = sys.stderr) -> threading.Thread | None:
    """Print a progress line at the start, then when jobs have finished (at most one line
    every ``every`` seconds, and one at least every 10 ``every``) while the Snakemake
    ``workflow`` runs: a daemon thread reading its DAG; it never raises into the run."""
    try:
        clock = Clock(weights(cost.estimate(config, "upper", results=results, runs=runs)),
                      cores=int(workflow.cores or 2))
    except Exception:
        return None

    def jobs(pick: Callable[[Any], bool]) -> list[tuple[str, Mapping[str, str]]]:
        dag = workflow.dag
        return [(j.rule.name, dict(j.wildcards)) for j in list(dag.needrun_jobs(False))
                if pick(j) and not j.rule.norun]

    def loop() -> None:
        printed, last = -1, 0.0
        while True:
            try:
                dag = workflow.dag
                done = jobs(dag.finished)
                now = time.monotonic()
                due = len(done) != printed and (printed < 0 or now - last >= every)
                if due or now - last >= 10 * every:
                    print(clock.line(done, jobs(lambda j: not dag.finished(j))), file=out,
                          flush=True)
                    printed, last = len(done), now
            except Exception:  # the DAG changed under us: try again next time
                pass
            time.sleep(min(5.0, every))

    thread = threading.Thread(target=loop, name="granflow-progress", daemon=True)
    thread.start()
    return thread
