"""A run stopped by Ctrl-C or SIGTERM says it was interrupted, not that a job failed (issue 37).

Snakemake ends such a run as it ends a failed one ("At least one job did not complete
successfully"). granflow.run.interrupt records the signal on its way to Snakemake's own
handler, and the workflow's onerror says what happened and ends with 128 + the signal.
The handler is checked in this process; the workflow on a real tiny run
(tests/data/tiny_config.yaml), interrupted while its first simulations run.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from granflow.run import interrupt

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def handlers(monkeypatch):
    """The handlers of the watched signals restored after the test; no signal recorded."""
    saved = {s: signal.getsignal(s) for s in interrupt.WATCHED}
    monkeypatch.setattr(interrupt, "_received", [])
    yield
    for s, h in saved.items():
        signal.signal(s, h)


def test_a_signal_is_recorded_and_handed_on(handlers):
    got: list[int] = []
    signal.signal(signal.SIGTERM, lambda num, frame: got.append(num))
    interrupt.watch()
    interrupt.watch()  # twice: one record per signal
    assert interrupt.stopped_by() is None
    interrupt.end_if_interrupted("x.log", say=got.append)  # no signal: nothing said
    os.kill(os.getpid(), signal.SIGTERM)
    assert got == [signal.SIGTERM] and interrupt.stopped_by() == signal.SIGTERM
    said: list[str] = []
    with pytest.raises(SystemExit) as ended:
        interrupt.end_if_interrupted("logs/x.log", say=said.append)
    assert ended.value.code == 128 + signal.SIGTERM
    assert said == [interrupt.interrupted_text(signal.SIGTERM, "logs/x.log")]
    assert said[0].startswith("granflow: interrupted by SIGTERM, not failed: no new job was "
                              "started") and said[0].endswith("the run's log: logs/x.log")
    assert interrupt.interrupted_text(signal.SIGTERM, ["a.log", "b.log"]).endswith(
        "the run's log: a.log, b.log")  # as Snakemake hands it over


def test_ctrl_c_still_raises_keyboard_interrupt(handlers):
    signal.signal(signal.SIGINT, signal.default_int_handler)
    interrupt.watch()
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1)  # the handler runs here at the latest
    assert interrupt.stopped_by() == signal.SIGINT
    assert "interrupted by SIGINT (Ctrl-C), not failed: the jobs running then were stopped" \
        in interrupt.interrupted_text(signal.SIGINT)


def test_a_default_action_is_still_taken():
    """SIGTERM with no handler before: the process still ends by it."""
    code = ("import os, signal\nfrom granflow.run import interrupt\n"
            "signal.signal(signal.SIGTERM, signal.SIG_DFL)\ninterrupt.watch()\n"
            "os.kill(os.getpid(), signal.SIGTERM)\nimport time; time.sleep(5)\n")
    out = subprocess.run([sys.executable, "-c", code], timeout=30, check=False)
    assert out.returncode == -signal.SIGTERM


# ---- the workflow, interrupted while its simulations run --------------------------------------
def _started(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """A tiny study's snakemake, once its first simulation has started writing its run.

    Its SIGINT is not ignored, as a terminal's process's is not: a test started in the
    background inherits it ignored, and an exec keeps an ignored signal ignored (a handler
    set here is not inherited)."""
    (tmp_path / "config").mkdir()
    shutil.copy(ROOT / "tests" / "data" / "tiny_config.yaml", tmp_path / "config" / "config.yaml")
    err = tmp_path / "snakemake.err"
    with open(err, "w") as fh:  # the child holds its own copy
        before = signal.signal(signal.SIGINT, signal.default_int_handler)  # as a terminal's
        proc = subprocess.Popen([sys.executable, "-m", "snakemake", "-s",
                                 str(ROOT / "Snakefile"), "-d", str(tmp_path), "--cores", "2"],
                                stdout=subprocess.DEVNULL, stderr=fh, start_new_session=True)
        signal.signal(signal.SIGINT, before)
    deadline = time.monotonic() + 300
    while not list((tmp_path / "results" / "scenes").glob("**/run/settle.in")):
        assert proc.poll() is None, err.read_text()[-3000:]
        assert time.monotonic() < deadline, "no simulation started"
        time.sleep(0.2)
    return proc, err


@pytest.mark.liggghts
@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGTERM", "Ctrl-C"])
def test_an_interrupted_run_says_so(tmp_path, how):
    proc, err = _started(tmp_path)
    try:
        if how == "SIGTERM":  # to Snakemake alone: its running jobs finish
            proc.send_signal(signal.SIGTERM)
        else:  # a terminal's Ctrl-C: the whole process group
            os.killpg(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    text = err.read_text()
    signum = signal.SIGTERM if how == "SIGTERM" else signal.SIGINT
    name = "SIGTERM" if how == "SIGTERM" else "SIGINT (Ctrl-C)"
    assert code == 128 + signum, text[-3000:]
    assert f"granflow: interrupted by {name}, not failed: " in text, text[-3000:]
    end = text[text.rfind("granflow summary: "):]  # a job cut in its imports prints its own
    assert "did not complete successfully" not in text and "Traceback" not in end
    assert "the run's log: " in end and "['" not in end
    dry = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                          "-d", str(tmp_path), "-n", "--cores", "2"], capture_output=True,
                         text=True, timeout=300, check=False)
    assert dry.returncode == 0 and "collect_sweep" in dry.stdout + dry.stderr  # left to do
