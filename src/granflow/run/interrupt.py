"""How a workflow run was stopped: Ctrl-C (SIGINT) or SIGTERM, recorded as it arrives.

Snakemake ends a run it was asked to stop as it ends a failed one: its error hook runs and it
says "At least one job did not complete successfully", though no job failed. The workflow's
``onstart`` calls :func:`watch`, which records each SIGINT and SIGTERM and hands it on to the
handler that was there (Snakemake's: SIGTERM lets the running jobs finish, Ctrl-C stops
them). Its ``onerror`` calls :func:`end_if_interrupted`: after a signal, one line says the
run was interrupted and how to resume it, and the run ends with the signal's exit code
(128 + its number) before Snakemake's own line.
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable, Sequence

__all__ = ["WATCHED", "end_if_interrupted", "interrupted_text", "stopped_by", "watch"]

#: the signals that ask a run to stop
WATCHED = (signal.SIGINT, signal.SIGTERM)
_received: list[int] = []


def watch(signals: tuple[int, ...] = WATCHED) -> None:
    """Record each of ``signals`` as it arrives, then hand it on to the handler installed
    before (a default action is taken as the default would; an ignored signal stays
    ignored). Called in the main thread; elsewhere it does nothing."""
    for signum in signals:
        previous = signal.getsignal(signum)
        if getattr(previous, "granflow_watch", False):
            continue  # watched already

        def handler(num: int, frame, previous=previous) -> None:  # type: ignore[no-untyped-def]
            _received.append(num)
            if callable(previous):
                previous(num, frame)
            elif previous == signal.SIG_DFL:
                signal.signal(num, signal.SIG_DFL)
                os.kill(os.getpid(), num)

        handler.granflow_watch = True  # type: ignore[attr-defined]
        if previous == signal.SIG_IGN:
            continue
        try:
            signal.signal(signum, handler)
        except ValueError:  # not the main thread
            return


def stopped_by() -> int | None:
    """The first watched signal that arrived, or None."""
    return _received[0] if _received else None


def interrupted_text(signum: int, log: str | Sequence[str] | None = None) -> str:
    """The line of a run stopped by ``signum``: what stopped it and how it resumes, and
    the run's log file(s) (Snakemake hands its hooks a list)."""
    name = signal.Signals(signum).name + (" (Ctrl-C)" if signum == signal.SIGINT else "")
    ran = ("no new job was started (the jobs running then finished, or stopped with it)"
           if signum == signal.SIGTERM else "the jobs running then were stopped")
    logs = [log] if isinstance(log, str) else list(log or [])
    where = f"; the run's log: {', '.join(map(str, logs))}" if logs else ""
    return (f"granflow: interrupted by {name}, not failed: {ran}. Run the same command again "
            f"to resume (a scene run goes on from its last finished segment){where}")


def end_if_interrupted(log: str | Sequence[str] | None = None,
                       say: Callable[[str], None] = lambda line: print(line, file=sys.stderr)
                       ) -> None:
    """After a watched signal: say so (:func:`interrupted_text`) and end the process with
    the signal's exit code; otherwise return."""
    signum = stopped_by()
    if signum is None:
        return
    say(interrupted_text(signum, log))
    raise SystemExit(128 + signum)
