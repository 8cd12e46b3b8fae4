"""The log of a workflow job: a script's stdout and stderr go to the job's log file.

Every workflow script (``workflow/scripts/*.py``) starts with ``log =
joblog.start(snakemake.log[0])`` and passes ``log`` to granflow's run and study functions
as their ``log=`` callback; what it prints goes to the same file. This module knows nothing
of Snakemake but its program name: the script passes the log path. A job that writes a run
directory starts with ``joblog.start(snakemake.log[0], die_with_job=True)``: it then ends
when its Snakemake ends (:func:`die_with` on :func:`job_pid`), so a SIGKILLed workflow
leaves no job writing a run directory that a rerun writes too.
"""

from __future__ import annotations

import errno
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from granflow.core import files


def start(log_path: str | Path, *, die_with_job: bool = False) -> Callable[[str], None]:
    """Send this process's stdout and stderr to ``log_path`` (line-buffered, appended).

    Parameters
    ----------
    log_path : str or Path
        The job's log file; its directory is created. Snakemake removes a job's log before
        the job starts, so appending keeps exactly what this job (and a retry) wrote.
    die_with_job : bool
        Also end this process when the Snakemake it runs for ends
        (``die_with(job_pid())``, started before the log is opened): for the jobs that
        write a run directory.

    Returns
    -------
    Callable[[str], None]
        Writes one line to the log and flushes it.
    """
    if die_with_job:
        die_with(job_pid())
    path = Path(log_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fh = open(path, "a", buffering=1)  # open for the life of the process
    sys.stdout = sys.stderr = fh

    def line(text: str) -> None:
        print(text, file=fh, flush=True)

    sys.excepthook = _one_line_errors
    return line


#: errno of an OSError that says what happened in its own words (the disk, not the code)
_PLAIN_OS_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.ENOENT}


def plain_message(err: BaseException) -> str | None:
    """One line for an error that needs no traceback, else None.

    An error granflow raises on purpose (one of its own exception classes: its message
    names the file or key), Ctrl-C (or SIGINT), and a full, read-only or missing disk
    location say what happened; any other exception is a bug and keeps its traceback.
    """
    if isinstance(err, KeyboardInterrupt):
        return "interrupted (Ctrl-C): a rerun resumes where this job stopped"
    if isinstance(err, OSError) and err.errno in _PLAIN_OS_ERRORS:
        where = f"{err.filename}: " if err.filename else ""
        text = f"{where}{err.strerror or err}"
        if err.errno == errno.ENOSPC:
            where_dir = Path(os.fsdecode(err.filename)).absolute().parent \
                if isinstance(err.filename, (str, bytes)) else Path.cwd()
            disk = files.full_disk(files.nearest_existing(where_dir), known=True)
            text += f" ({disk or 'the disk is full: free space and rerun'})"
        return text
    if type(err).__module__.startswith("granflow."):
        return " ".join(str(err).split()) or type(err).__name__
    return None


def _one_line_errors(kind, err, tb) -> None:  # type: ignore[no-untyped-def]
    text = plain_message(err)
    if text is None:
        sys.__excepthook__(kind, err, tb)
        return
    for stream in {id(s): s for s in (sys.stderr, sys.__stderr__)}.values():
        print(f"{type(err).__name__}: {text}", file=stream, flush=True)


def _alive(pid: int, start: str | None) -> bool:
    """Whether ``pid`` is the process that started at ``start`` and has not ended (a
    zombie, killed but not yet reaped, has ended)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
    except OSError:
        return False
    if len(fields) < 20 or fields[0] in ("Z", "X"):
        return False
    return start is None or fields[19] == start


def _start_time(pid: int) -> str | None:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _runs(cmdline: bytes, name: str) -> bool:
    """Whether a command line runs the program ``name``: ``name ...``, ``python .../name
    ...`` or ``python -m name ...`` (not merely mentions it, as the shell running
    ``.snakemake/scripts/tmp.simulate.py`` does)."""
    args = [a.decode(errors="replace") for a in cmdline.split(b"\0") if a]
    heads = [os.path.basename(a) for a in args[:2]]
    return name in heads or any(a == "-m" and b == name for a, b in zip(args, args[1:]))


def job_pid(name: str = "snakemake") -> int:
    """The pid of the job this process runs for: the nearest ancestor running the program
    ``name`` (Snakemake runs a script through a shell), else the parent."""
    pid = os.getppid()
    while pid > 1:
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as fh:
                if _runs(fh.read(), name):
                    return pid
            with open(f"/proc/{pid}/stat") as fh:
                pid = int(fh.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
    return os.getppid()


def die_with(pid: int, every: float = 0.5) -> threading.Thread:
    """Kill this process (and so its LIGGGHTS, which dies with its parent) once ``pid`` ends.

    A SIGKILL of the Snakemake process alone would otherwise leave the job writing its run
    directory while a rerun starts a second writer. A daemon thread polls ``/proc``.
    """
    start = _start_time(pid)

    def watch() -> None:
        while _alive(pid, start):
            time.sleep(every)
        os.kill(os.getpid(), signal.SIGKILL)

    thread = threading.Thread(target=watch, name=f"die-with-{pid}", daemon=True)
    thread.start()
    return thread
