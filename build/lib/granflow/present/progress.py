"""A run-level ETA in the terminal: one line, the expected work done and the time left.

Each scene run and each h_stop chain weighs its expected core-seconds
(:func:`granflow.model.cost.expected`, between the model's bounds where the quick preset's
runs lay). What is done is read from the results tree, not from Snakemake's DAG (whose
checkpoints add a chain's steps one at a time): a scene is done when its ``profiles.nc``
exists (its simulation, when its ``run/manifest.json`` does), a chain when its
``hstop.json`` does or its last step ended it (a status other than "probing"), and a chain
still running counts its finished steps against :data:`EXPECTED_STEPS`. The time left is the elapsed time scaled by the weight still to run
over the weight done since the clock started, so the cost model sets only the proportions
and the machine's own pace sets the scale; before anything ends it is the expected wall time.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, TextIO

from granflow.model import cost

#: steps of a step-down h_stop chain at the quick preset (entry, descent and the last cut):
#: a chain still running counts k finished steps as k / (k + EXPECTED_STEPS) of its weight
#: beyond the first, never as finished
EXPECTED_STEPS = 8
#: a scene whose simulation is done but not yet reduced (the reduction is a few per cent)
SIMULATED = 0.95


def weights(estimate: cost.Estimate) -> dict[tuple[str, str], float]:
    """("scene" | "chain", run name) -> expected core-seconds (an expected estimate)."""
    out = {("scene", name): core_s
           for name, core_s in estimate.rules.get("simulate", cost.RuleCost("")).per_job.items()}
    for name, core_s in estimate.rules.get("reduce_profiles", cost.RuleCost("")).per_job.items():
        out[("scene", name)] = out.get(("scene", name), 0.0) + core_s
    for name, core_s in estimate.rules.get("hstop_step", cost.RuleCost("")).per_job.items():
        out[("chain", cost.chain_of(name))] = out.get(("chain", cost.chain_of(name)), 0.0) + core_s
    return out


def done_fraction(results: str | Path, kind: str, name: str) -> float:
    """How much of one scene run or h_stop chain is done, from its files under ``results``."""
    root = Path(results)
    if kind == "scene":
        run = root / "scenes" / name
        if (run / "profiles.nc").exists():
            return 1.0
        return SIMULATED if (run / "run" / "manifest.json").exists() else 0.0
    chain = root / "hstop" / name
    if (chain / "hstop.json").exists():
        return 1.0
    k = len(list(chain.glob("step~*.json"))) if chain.is_dir() else 0
    if k and _status(chain / f"step~{k - 1}.json") not in ("probing", None):
        return 1.0  # its last step ended the chain: only the summary is left
    return k / (k + EXPECTED_STEPS)


def _status(step: Path) -> str | None:
    """A chain step's status word ("probing" while it goes on), None when unreadable."""
    try:
        return str(json.loads(step.read_text())["status"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _hms(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


@dataclass
class Clock:
    """Elapsed time, and the time left from the weights done and still to run."""

    weights: Mapping[tuple[str, str], float]
    cores: int = 2
    start: float = field(default_factory=time.monotonic)
    #: the weight already done when the clock started (finished runs of an earlier run)
    done_at_start: float | None = None

    def line(self, fractions: Mapping[tuple[str, str], float], now: float | None = None) -> str:
        """One progress line from each run's done fraction (missing: nothing done)."""
        total = sum(self.weights.values())
        done = sum(w * fractions.get(k, 0.0) for k, w in self.weights.items())
        if self.done_at_start is None:
            self.done_at_start = done
        elapsed = (time.monotonic() if now is None else now) - self.start
        gained = done - self.done_at_start
        if total - done <= 0:
            left = 0.0
        elif gained > 0 and elapsed > 0:
            left = elapsed * (total - done) / gained
        else:
            left = (total - done) / max(1, self.cores)
        counts = []
        for kind, label in (("scene", "scene runs"), ("chain", "h_stop chains")):
            keys = [k for k in self.weights if k[0] == kind]
            if keys:
                counts.append(f"{sum(fractions.get(k, 0.0) >= 1.0 for k in keys)} of "
                              f"{len(keys)} {label}")
        pct = 100.0 * done / total if total > 0 else 100.0
        return (f"granflow progress: {pct:.0f} % of the expected work done ("
                f"{', '.join(counts)}), {_hms(elapsed)} elapsed, about {_hms(left)} left")


def start_clock(workflow: Any, config: Mapping[str, Any], results: str,
                runs: tuple[Mapping[str, Any], Mapping[str, Any]], every: float = 60.0,
                out: TextIO = sys.stderr) -> threading.Thread | None:
    """Print a progress line at the start, then every ``every`` seconds while the Snakemake
    ``workflow`` runs: a daemon thread reading the results tree; it never raises into the
    run."""
    try:
        lower = cost.estimate(config, "lower", results=None, runs=runs)
        upper = cost.estimate(config, "upper", results=None, runs=runs)
        clock = Clock(weights(cost.expected(lower, upper)), cores=int(workflow.cores or 2))
    except Exception:
        return None

    def loop() -> None:
        while True:
            try:
                fractions = {k: done_fraction(results, *k) for k in clock.weights}
                print(clock.line(fractions), file=out, flush=True)
            except Exception:  # a file changed under us: try again next time
                pass
            time.sleep(every)

    thread = threading.Thread(target=loop, name="granflow-progress", daemon=True)
    thread.start()
    return thread
