"""The log of a workflow job: a script's stdout and stderr go to the job's log file.

Every workflow script (``workflow/scripts/*.py``) starts with ``log =
joblog.start(snakemake.log[0])`` and passes ``log`` to granflow's run and study functions
as their ``log=`` callback; what it prints goes to the same file. This module knows nothing
of Snakemake: the script passes the log path. (A job that writes a run directory also
calls :func:`granflow.run.simulate.die_with` on :func:`granflow.run.simulate.job_pid`, so
that it ends when its Snakemake ends.)
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path


def start(log_path: str | Path) -> Callable[[str], None]:
    """Send this process's stdout and stderr to ``log_path`` (line-buffered, appended).

    Parameters
    ----------
    log_path : str or Path
        The job's log file; its directory is created. Snakemake removes a job's log before
        the job starts, so appending keeps exactly what this job (and a retry) wrote.

    Returns
    -------
    Callable[[str], None]
        Writes one line to the log and flushes it.
    """
    path = Path(log_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a", buffering=1)  # open for the life of the process
    sys.stdout = sys.stderr = fh

    def line(text: str) -> None:
        print(text, file=fh, flush=True)

    return line
