"""Run the LIGGGHTS binary on an input file and fail loudly on any sign of a broken run.

A failure says what ended the run: an ``ERROR`` line of LIGGGHTS, a signal that killed it
(SIGINT and SIGTERM LIGGGHTS catches: it writes a forced restart and exits 0, so its words
are looked for), its exit code, and -- first -- a full disk
(:func:`granflow.core.files.full_disk`) where the run's directory has next to no free space
left, as LIGGGHTS itself never says so.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Mapping, Sequence

from granflow.core.files import full_disk

#: words in LIGGGHTS output that mean the run cannot be trusted
_FAILURE_PATTERNS = (
    re.compile(r"^ERROR", re.MULTILINE),
    re.compile(r"Lost atoms", re.IGNORECASE),
    re.compile(r"\bnan\b|\binf\b", re.IGNORECASE),
)


class LiggghtsError(RuntimeError):
    """LIGGGHTS failed; the message says how and points at the log file."""


def _signal_name(num: int) -> str:
    try:
        return signal.Signals(num).name
    except ValueError:
        return f"signal {num}"


def _exit_words(code: int) -> str:
    """How LIGGGHTS ended, in words: killed by a signal (a negative code; an MPI launcher
    exits with 128 + the signal of a killed rank), or its exit code."""
    if code < 0:
        return f"LIGGGHTS was killed by {_signal_name(-code)} (it did not fail by itself)"
    if 128 < code < 128 + 65:
        return (f"LIGGGHTS exited with code {code} (128 + {_signal_name(code - 128)}: a rank "
                "was killed)")
    return f"LIGGGHTS exited with code {code}"


def executable() -> str:
    """Path of the LIGGGHTS binary (``$GRANFLOW_LIGGGHTS`` or ``liggghts`` on PATH)."""
    exe = os.environ.get("GRANFLOW_LIGGGHTS") or shutil.which("liggghts")
    if not exe:
        raise LiggghtsError("the LIGGGHTS binary was not found: run ./setup.sh "
                            "(apt-get install liggghts) or set GRANFLOW_LIGGGHTS")
    return exe


def version() -> str:
    """Version string printed by the LIGGGHTS binary, e.g. 'LIGGGHTS-PUBLIC 3.8.0'."""
    out = subprocess.run([executable(), "-h"], capture_output=True, text=True,
                         cwd=os.environ.get("TMPDIR", "/tmp"), check=False).stdout
    m = re.search(r"Version (LIGGGHTS[^,)]*)", out)
    return m.group(1).strip() if m else "unknown"


#: Open MPI settings for a LIGGGHTS of one rank started without a launcher (an MPI
#: singleton, which never talks to another rank): no supporting daemon, and the in-process
#: transports only. Its start then takes about 0.2 s instead of 0.7 s, most of which was
#: spent waiting, not computing (benchmarks/liggghts_start.py); a probe starts LIGGGHTS twice
#: a segment (the segment, the restart's read-back). The user's own OMPI_MCA_* values win.
SINGLETON_MPI = {"OMPI_MCA_ess_singleton_isolated": "1", "OMPI_MCA_pml": "ob1",
                 "OMPI_MCA_btl": "self,vader"}


def environment(ranks: int = 1, environ: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment LIGGGHTS runs in: ``environ`` (this process's) plus
    :data:`SINGLETON_MPI` where the run has one rank and the user set none of them."""
    env = dict(os.environ if environ is None else environ)
    if ranks == 1:
        for key, value in SINGLETON_MPI.items():
            env.setdefault(key, value)
    return env


def command(input_file: str | Path, log_file: str | Path, ranks: int = 1,
            variables: dict[str, str] | None = None) -> list[str]:
    """The command line running ``input_file`` on ``ranks`` MPI ranks."""
    cmd: list[str] = []
    if ranks > 1:
        launcher = os.environ.get("GRANFLOW_MPIRUN", "mpirun")
        cmd += launcher.split() + ["-n", str(ranks)]  # -n: mpirun, mpiexec and srun
        if os.geteuid() == 0 and "mpirun" in launcher:
            cmd.append("--allow-run-as-root")
    # LIGGGHTS' screen output is block-buffered on a pipe (thermo_modify flush flushes only
    # the log file): stdbuf makes each line arrive when it is printed
    stdbuf = shutil.which("stdbuf")
    cmd += ([stdbuf, "-oL"] if stdbuf else []) + [
        executable(), "-in", str(input_file), "-log", str(log_file), "-nocite", "-echo", "none"]
    for key, value in (variables or {}).items():
        cmd += ["-var", key, str(value)]
    return cmd


def check_output(text: str, log_file: str | Path) -> None:
    """Raise :class:`LiggghtsError` if ``text`` (LIGGGHTS output) shows a failure."""
    for pattern in _FAILURE_PATTERNS:
        m = pattern.search(text)
        if m:
            line_start = text.rfind("\n", 0, m.start()) + 1
            line_end = text.find("\n", m.end())
            line = text[line_start: line_end if line_end >= 0 else None].strip()
            if re.search(r"lost atoms", line, re.IGNORECASE):
                raise LiggghtsError(f"LIGGGHTS lost atoms ({line!r}): beads left the box, "
                                    "usually an unstable time step or a blow-up; "
                                    f"see {log_file}")
            raise LiggghtsError(f"LIGGGHTS run failed ({line!r}); see {log_file}")


#: what LIGGGHTS prints when SIGINT or SIGTERM reaches it: it then writes a forced restart
#: (``restart_forced_liggghts_<pid>.data`` in its directory) and exits 0
STOPPED_BY_SIGNAL = "SIGINT/SIGTERM caught"


def _remove_forced_restarts(cwd: Path, since: float) -> list[str]:
    """Delete the forced restarts a stopped LIGGGHTS wrote in ``cwd`` since ``since`` (no
    reader takes them, and they take a restart's room on the disk); return their names."""
    gone = []
    for path in cwd.glob("restart_forced_liggghts_*.data"):
        try:
            if path.stat().st_mtime >= since - 1:
                path.unlink()
                gone.append(path.name)
        except OSError:
            continue
    return sorted(gone)


def _load_libc():
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None, use_errno=True)
    except OSError:
        return None


_LIBC = _load_libc()  # loaded once here: nothing is imported in the forked child


def _die_with_parent() -> None:
    """In the child before exec: ask Linux to SIGKILL it when its parent dies.

    A ``simulate`` job killed with SIGKILL cannot stop LIGGGHTS itself; without this the
    orphaned binary keeps running and writing the segment's ``.part`` files.
    """
    if _LIBC is not None:
        _LIBC.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG = 1


def run(input_file: str | Path, cwd: str | Path, log_file: str | Path | None = None,
        ranks: int = 1, variables: dict[str, str] | None = None,
        on_line: Callable[[str], None] | None = None,
        extra_args: Sequence[str] = ()) -> str:
    """Run LIGGGHTS in ``cwd``; return its screen output, raise on any failure.

    ``on_line`` is called with every line LIGGGHTS prints (progress reporting).
    """
    cwd = Path(cwd).resolve()
    log_file = (Path(log_file) if log_file else cwd / "log.liggghts").resolve()
    cmd = command(input_file, log_file, ranks, variables) + list(extra_args)
    lines: list[str] = []
    started = time.time()
    with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, errors="replace", bufsize=1, env=environment(ranks),
                          preexec_fn=_die_with_parent if _LIBC is not None else None
                          ) as proc:
        assert proc.stdout is not None
        try:
            for line in proc.stdout:
                lines.append(line)
                if on_line is not None:
                    on_line(line)
        except BaseException as exc:  # a watchdog verdict, or a signal: stop LIGGGHTS too
            proc.kill()
            proc.wait()
            _remove_forced_restarts(cwd, started)
            if isinstance(exc, LiggghtsError):
                raise LiggghtsError(f"{exc}; see {log_file}") from None
            raise
        code = proc.wait()
    text = "".join(lines)
    try:
        if STOPPED_BY_SIGNAL in text:  # LIGGGHTS exits 0 then, as if its input had ended
            forced = _remove_forced_restarts(cwd, started)
            raise LiggghtsError("LIGGGHTS was stopped by SIGINT or SIGTERM before the end of "
                                f"its input (it then exits 0; its forced restart "
                                f"{', '.join(forced) or 'was not written'}"
                                f"{' deleted' if forced else ''}); see {log_file}")
        check_output(text, log_file)
        if code != 0:
            tail = "".join(lines[-5:]).strip()
            raise LiggghtsError(f"{_exit_words(code)}; see {log_file}; last output: {tail!r}")
    except LiggghtsError as err:
        disk = full_disk(cwd)  # LIGGGHTS names no full disk: a failed write is its ERROR
        if disk is None:
            raise
        raise LiggghtsError(f"{disk}; {err}") from None
    return text
