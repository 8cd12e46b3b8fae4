"""Run integrity: a full disk, a changed setting or an orphaned job never corrupts a run.

The rules, each stated once and tested on several members of its class:

* **finished means verified** (granflow.engine.verify): a segment whose dump lacks a snapshot, has a
  cut one, or whose restart LIGGGHTS cannot read back is not finished; it is run again.
* **decisions follow the current settings**: a run resumed under other controller settings
  decides its segments again and ends as a fresh run under those settings would.
* **one writer per run directory**, and a job dies with the Snakemake that started it.

The LIGGGHTS cases use a scene of 200 beads whose segments take a fraction of a second and
compare the rerun with an uninterrupted run byte for byte.
"""

from __future__ import annotations

import errno
import filecmp
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import tiny_scene

from granflow.core import files
from granflow.engine import liggghts_run, verify
from granflow.engine.dump import format_snapshot
from granflow.model.scene import Timing
from granflow.run.simulate import FixedController, RunLockedError, run_lock, simulate
from granflow.run.steady import SteadyController, SteadyCriteria

BOX = [[0, 0.048], [0, 0.048], [-0.006, 0.072]]


# ---- the verification rule on synthetic dumps ----------------------------------------------
def _dump(steps=(0, 10, 20), n=4, local=False) -> bytes:
    rng = np.random.default_rng(1)
    cols = ("x1", "y1", "id1") if local else ("type", "x", "y", "z")
    return "".join(format_snapshot(t, {c: rng.random(n) for c in cols}, BOX, local=local)
                   for t in steps).encode()


@pytest.fixture(params=[None, 7, 64], ids=["one chunk", "7-byte chunks", "64-byte chunks"])
def chunks(request, monkeypatch):
    """Scan text dumps in one chunk, or in tiny ones (lines longer than a chunk included)."""
    if request.param is not None:
        monkeypatch.setattr(verify, "_CHUNK", request.param)


def test_a_whole_dump_passes(tmp_path, chunks):
    for local in (False, True):
        path = tmp_path / "seg.dump"
        path.write_bytes(_dump(local=local))
        got = verify.check_text_dump(path, steps=20, every=10)
        assert got.timesteps == (0, 10, 20) and got.last_rows == 4


def _cut_cases():
    whole = _dump()
    lines = whole.split(b"\n")
    first_data = b"\n".join(lines[:10]) + b"\n"  # header and one data line of snapshot 1
    return {
        "empty": b"",
        "cut mid-number": whole[:-3],
        "cut mid-header": whole[:len(whole) - len(_dump(steps=(20,))) + 30],
        "cut at a line end inside a block": first_data,
        "a snapshot missing": _dump(steps=(0, 10)),
        "a snapshot skipped": _dump(steps=(0, 20, 30)),
        "a data line short of a column": whole.replace(lines[9] + b"\n",
                                                       b" ".join(lines[9].split()[:-1]) + b"\n"),
        "a line of garbage": whole.replace(lines[9], b"ITEM: TIMESTEP"),
    }


@pytest.mark.parametrize("case", sorted(_cut_cases()))
def test_an_incomplete_dump_is_refused_naming_the_file(tmp_path, case, chunks):
    path = tmp_path / "seg0002.dump"
    path.write_bytes(_cut_cases()[case])
    with pytest.raises(verify.IncompleteOutputError, match="seg0002.dump: "):
        verify.check_text_dump(path, steps=20, every=10)


def _bin_snapshot(step: int, n: int, size_one: int = 3, chunks: int = 2) -> bytes:
    head = struct.pack("<qqi6i6d", step, n, 0, 0, 0, 0, 0, 2, 3, 0, 1, 0, 1, 0, 1)
    per = [n * size_one // chunks] * chunks
    per[-1] += n * size_one - sum(per)
    body = b"".join(struct.pack("<i", m) + np.zeros(m).tobytes() for m in per)
    return head + struct.pack("<ii", size_one, chunks) + body


def test_binary_dump_whole_and_cut(tmp_path):
    path = tmp_path / "seg0001.bin"
    whole = b"".join(_bin_snapshot(t, 5) for t in (0, 10, 20))
    path.write_bytes(whole)
    assert verify.check_dump(path, 20, 10).timesteps == (0, 10, 20)
    for data in (whole[:-8], whole[:len(whole) - 20], whole[:-len(_bin_snapshot(20, 5))], b""):
        path.write_bytes(data)
        with pytest.raises(verify.IncompleteOutputError, match="seg0001.bin"):
            verify.check_dump(path, 20, 10)


@pytest.mark.parametrize("data, message", [
    (b"", "empty restart file"),
    (b"\x01\x00\x00\x00" + b"x" * 60, "does not start like a LIGGGHTS restart"),
    (b"\x00\x00", "does not start like a LIGGGHTS restart"),
])
def test_a_restart_that_is_not_one_is_refused(tmp_path, data, message):
    path = tmp_path / "seg0001.restart"
    path.write_bytes(data)
    with pytest.raises(verify.IncompleteOutputError, match=message):
        verify.check_restart_header(path)


# ---- one writer per run directory ----------------------------------------------------------
def test_second_writer_refused_naming_the_holder(tmp_path):
    with run_lock(tmp_path / "run"):
        with pytest.raises(RunLockedError, match=rf"being written by another process "
                                                 rf"\(pid {os.getpid()}"):
            with run_lock(tmp_path / "run"):
                pass
    with run_lock(tmp_path / "run"):  # released with its holder's exit from the block
        pass


def test_lock_dies_with_its_holder(tmp_path):
    code = ("import sys, time; from granflow.run.simulate import run_lock\n"
            "with run_lock(sys.argv[1]):\n print('held', flush=True); time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path / "run")],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "held"
        with pytest.raises(RunLockedError, match=rf"pid {proc.pid}"):
            with run_lock(tmp_path / "run"):
                pass
    finally:
        proc.kill()
        proc.wait()
    with run_lock(tmp_path / "run"):  # no stale lock after a SIGKILL
        pass


# ---- LIGGGHTS runs -------------------------------------------------------------------------
def _scene():
    return tiny_scene(n_particles=200, timing=Timing(
        dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.098,
        average_time=0.049))


def _controller():
    return FixedController(transient_time=0.098)


def _same_run(a: Path, b: Path) -> None:
    """Two finished runs hold the same segments, byte for byte."""
    ma, mb = (json.loads((d / "manifest.json").read_text()) for d in (a, b))
    assert ma["segments"] == mb["segments"] and ma["verdict"] == mb["verdict"]
    for seg in ma["segments"]:  # the dumps the run kept (simulate.prune_dumps), byte for byte
        keys = {"all": ("atom_dump", "contact_dump"), "atoms": ("atom_dump",), "none": ()}
        for key in keys[seg.get("kept", "all")]:
            assert filecmp.cmp(a / seg[key], b / seg[key], shallow=False), seg[key]
        series = f"seg{seg['index']:04d}.ts.nc"
        if (a / series).exists() or (b / series).exists():
            with xr.open_dataset(a / series) as sa, xr.open_dataset(b / series) as sb:
                xr.testing.assert_equal(sa, sb)
    last = f"seg{ma['segments'][-1]['index']:04d}.restart"
    assert filecmp.cmp(a / last, b / last, shallow=False)
    assert not list(b.glob("*.part"))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    ref = tmp_path_factory.mktemp("ref") / "run"
    simulate(_scene(), ref, controller=_controller(), scene_name="ref", log=lambda _: None)
    return ref


@pytest.fixture
def tmpfs(tmp_path):
    """A 3 MiB tmpfs (root only); the test is skipped, saying why, where none can be mounted."""
    mnt = tmp_path / "tmpfs"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mnt)],
                         capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs to fill ({res.stderr.strip() or 'not root'}): the "
                    "full-disk case is untested here")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def _fill(mnt: Path, leave: int) -> Path:
    """Fill the file system of ``mnt`` but ``leave`` bytes."""
    st = os.statvfs(mnt)
    free = st.f_bavail * st.f_frsize
    filler = mnt / "filler"
    with open(filler, "wb") as fh:
        fh.write(b"\0" * max(free - leave, 0))
    return filler


class FillAfter:
    """A FixedController that fills the disk after segment ``k`` finishes."""

    def __init__(self, mnt: Path, k: int):
        self.inner, self.mnt, self.k, self.filler = _controller(), mnt, k, None
        self.transient_time = self.inner.transient_time

    def after_segment(self, scene, run_dir, state):
        if len(state.segments) == self.k and self.filler is None:
            self.filler = _fill(self.mnt, leave=24_000)  # the segment input fits, a dump not
        return self.inner.after_segment(scene, run_dir, state)


def _names_the_full_disk(message: str, mnt: Path) -> None:
    """A full disk is named as one: the path on it, its free space of its size (issue 37)."""
    assert re.search(rf"the disk holding {re.escape(str(mnt))}\S* is full \([0-9.]+ "
                     r"(bytes|kB) free of [0-9.]+ MB\): free space there and run again",
                     message), message
    assert "a full disk or a killed writer?" not in message


@pytest.mark.liggghts
def test_full_disk_for_a_moment_redoes_the_segment(tmpfs, reference):
    """Full during segment 2's first attempt, freed before its second: the job finishes."""
    run = tmpfs / "run"
    ctl = FillAfter(tmpfs, 1)
    lines: list[str] = []

    def log(line):
        lines.append(line)
        if "segment 2: " in line and ctl.filler is not None:
            ctl.filler.unlink()  # the disk frees up before the segment is run again

    simulate(_scene(), run, controller=ctl, scene_name="disk", log=log)
    text = "\n".join(lines)
    assert "seg0002.part.bin: " in text and "is run again" in text
    assert f"segment 2: the disk holding {run} is full (" in text  # named, with its free space
    _same_run(reference, run)


@pytest.mark.liggghts
def test_full_disk_fails_the_job_and_the_rerun_completes(tmpfs, reference):
    """Full through both attempts: the job fails naming the file, nothing is recorded as
    finished that is not, and the rerun (disk freed) ends bit-identical."""
    run = tmpfs / "run"
    ctl = FillAfter(tmpfs, 1)
    with pytest.raises(verify.IncompleteOutputError,
                       match=r"seg0002\.(part\.bin|\w+\.part): ") as failed:
        simulate(_scene(), run, controller=ctl, scene_name="disk", log=lambda _: None)
    _names_the_full_disk(str(failed.value), tmpfs)
    state = json.loads((run / "state.json").read_text())
    assert [s["index"] for s in state["segments"]] == [1]
    assert not list(run.glob("*.part*")) and not (run / "seg0002.bin").exists()
    ctl.filler.unlink()
    lines: list[str] = []
    simulate(_scene(), run, controller=_controller(), scene_name="disk", log=lines.append)
    assert any("resuming after segment 1 " in line for line in lines)
    _same_run(reference, run)


@pytest.mark.liggghts
def test_full_disk_while_settling_fails_and_the_rerun_completes(tmpfs, reference):
    """The settled restart is verified too: cut by a full disk, it is not kept."""
    run = tmpfs / "run"
    filler = _fill(tmpfs, leave=48_000)  # the scene's inputs fit, its settled restart not
    with pytest.raises(verify.IncompleteOutputError, match=r"settled.restart.part: ") as failed:
        simulate(_scene(), run, controller=_controller(), scene_name="settle",
                 log=lambda _: None)
    _names_the_full_disk(str(failed.value), tmpfs)
    assert not (run / "settled.restart").exists() and not list(run.glob("*.part*"))
    filler.unlink()
    simulate(_scene(), run, controller=_controller(), scene_name="settle", log=lambda _: None)
    _same_run(reference, run)


# ---- what ended a LIGGGHTS run, in words: a signal, a full disk (no LIGGGHTS needed) -----------
def _fake_liggghts(tmp_path: Path, monkeypatch, body: str) -> None:
    """``$GRANFLOW_LIGGGHTS`` a shell script running ``body``."""
    exe = tmp_path / "fake-liggghts"
    exe.write_text(f"#!/bin/sh\n{body}\n")
    exe.chmod(0o755)
    monkeypatch.setenv("GRANFLOW_LIGGGHTS", str(exe))


def _restart_header(path: Path) -> Path:
    """A file that starts like a LIGGGHTS restart (what the header check reads)."""
    version = b"Version LIGGGHTS-PUBLIC 3.8.0"
    path.write_bytes(b"\0\0\0\0" + struct.pack("<i", len(version)) + version + b"\0" * 64)
    return path


def test_a_killed_liggghts_says_it_was_killed(tmp_path, monkeypatch):
    _fake_liggghts(tmp_path, monkeypatch, "kill -9 $$")
    (tmp_path / "in.txt").write_text("")
    with pytest.raises(liggghts_run.LiggghtsError,
                       match=r"^LIGGGHTS was killed by SIGKILL \(it did not fail by itself\); "
                             r"see .*log\.liggghts"):
        liggghts_run.run("in.txt", tmp_path)
    _fake_liggghts(tmp_path, monkeypatch, "exit 137")  # as mpirun ends when a rank is killed
    with pytest.raises(liggghts_run.LiggghtsError,
                       match=r"^LIGGGHTS exited with code 137 \(128 \+ SIGKILL: a rank was "
                             r"killed\); see "):
        liggghts_run.run("in.txt", tmp_path)
    _fake_liggghts(tmp_path, monkeypatch, "kill -9 $$")
    # the LIGGGHTS reading a restart back killed: said so, not "cannot read it" alone
    restart = _restart_header(tmp_path / "seg0002.restart")
    with pytest.raises(verify.IncompleteOutputError,
                       match=r"seg0002\.restart: LIGGGHTS cannot read it back \(LIGGGHTS was "
                             r"killed by SIGKILL"):
        verify.check_restart_readable(restart)


def test_a_liggghts_stopped_by_sigterm_is_not_taken_for_finished(tmp_path, monkeypatch):
    """LIGGGHTS catches SIGINT and SIGTERM: it writes a forced restart and exits 0."""
    _fake_liggghts(tmp_path, monkeypatch,
                   "echo 'SIGINT/SIGTERM caught - Writing restart on next occasion and quitting "
                   "after that.'; touch restart_forced_liggghts_$$.data; exit 0")
    (tmp_path / "in.txt").write_text("")
    with pytest.raises(liggghts_run.LiggghtsError,
                       match=r"^LIGGGHTS was stopped by SIGINT or SIGTERM before the end of its "
                             r"input \(it then exits 0; its forced restart "
                             r"restart_forced_liggghts_\d+\.data deleted\); see "):
        liggghts_run.run("in.txt", tmp_path)
    assert not list(tmp_path.glob("restart_forced_*"))


def _children(name: str) -> list[int]:
    """The pids of this process's children running ``name``."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) == os.getpid() and f"({name}" in stat:
            out.append(int(pid))
    return out


@pytest.mark.liggghts
def test_a_real_liggghts_sent_sigterm_says_so(tmp_path):
    from granflow.engine import liggghts_input

    scene = _scene()
    liggghts_input.write_scene_files(scene, tmp_path, "sigterm")
    sent: list[int] = []

    def on_line(line: str) -> None:
        if not sent and line.split()[:1] == ["Step"]:  # the settle has started
            sent.extend(_children("liggghts"))
            for pid in sent:
                os.kill(pid, signal.SIGTERM)

    with pytest.raises(liggghts_run.LiggghtsError, match="stopped by SIGINT or SIGTERM"):
        liggghts_run.run("settle.in", tmp_path, tmp_path / "settle.log", on_line=on_line)
    assert sent and not list(tmp_path.glob("restart_forced_*"))


def _nearly_full(monkeypatch, free: int = 512, total: int = 3 << 20) -> None:
    usage = shutil.disk_usage("/")._replace(total=total, used=total - free, free=free)
    monkeypatch.setattr(liggghts_run.shutil, "disk_usage", lambda path: usage)


def test_a_liggghts_error_on_a_full_disk_names_the_disk(tmp_path, monkeypatch):
    _fake_liggghts(tmp_path, monkeypatch, "echo 'ERROR: Cannot open restart file'; exit 1")
    (tmp_path / "in.txt").write_text("")
    with pytest.raises(liggghts_run.LiggghtsError) as failed:
        liggghts_run.run("in.txt", tmp_path)
    assert "is full" not in str(failed.value)  # a disk with room: the error alone
    _nearly_full(monkeypatch)
    with pytest.raises(liggghts_run.LiggghtsError) as failed:
        liggghts_run.run("in.txt", tmp_path)
    assert str(failed.value).startswith(
        f"the disk holding {tmp_path.resolve()} is full (512 bytes free of 3.1 MB): free space "
        "there and run again; LIGGGHTS run failed ('ERROR: Cannot open restart file')")


def test_full_disk_words(monkeypatch):
    _nearly_full(monkeypatch, free=files.MIN_FREE_BYTES)
    assert files.full_disk("/") is None  # 1 MiB free: room enough by default
    assert files.full_disk("/", need=2 << 20) == (
        "the disk holding / is full (1.0 MB free of 3.1 MB): free space there and run again")
    monkeypatch.undo()
    words = files.full_disk("/", known=True)
    assert words.startswith("the disk holding / is full (") and " free of " in words
    assert files.full_disk("/", need=shutil.disk_usage("/").free + 1).startswith(
        "the disk holding / is full")  # less free than the run needs
    assert files.full_disk(Path("/no/such/dir")) is None


def test_no_space_for_a_file_granflow_writes_names_the_disk(tmp_path, monkeypatch):
    from granflow.run import simulate as simulate_module

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "run/bed.json.part"))

    monkeypatch.setattr(simulate_module, "_prepare", full)
    _nearly_full(monkeypatch, free=0)
    with pytest.raises(verify.IncompleteOutputError) as failed:
        simulate(_scene(), tmp_path / "run", controller=_controller(), log=lambda _: None)
    assert str(failed.value) == (
        f"the disk holding {tmp_path / 'run'} is full (0 bytes free of 3.1 MB): free space "
        f"there and run again; {tmp_path / 'run/bed.json.part'}: No space left on device; "
        "a rerun goes on from the last finished segment")


@pytest.mark.liggghts
@pytest.mark.parametrize("damage", ["cut dump", "empty restart", "cut contacts"])
def test_a_recorded_segment_that_is_incomplete_is_redone(tmp_path, reference, damage):
    """What an older granflow recorded as finished on a full disk is verified on resume."""
    run = tmp_path / "run"
    shutil.copytree(reference, run)
    (run / "manifest.json").unlink()
    if damage == "cut dump":
        data = (run / "seg0002.bin").read_bytes()
        (run / "seg0002.bin").write_bytes(data[:len(data) // 2])
        redo = 2
    elif damage == "empty restart":
        (run / "seg0003.restart").write_bytes(b"")
        redo = 3
    else:
        data = (run / "seg0003.contacts").read_bytes()
        (run / "seg0003.contacts").write_bytes(data[:-1])
        redo = 3
    lines: list[str] = []
    simulate(_scene(), run, controller=_controller(), scene_name="old", log=lines.append)
    assert any(f"segment {redo} is recorded as finished but its outputs are incomplete" in line
               for line in lines)
    _same_run(reference, run)


@pytest.mark.liggghts
def test_resumed_run_decides_again_under_new_steady_settings(tmp_path):
    """A run finished as steady under loose tolerances, resumed under a window longer than
    the run allows, must end unsteady like a fresh run under the new settings;
    and back again: a fresh run under the loose settings is matched too."""
    scene = tiny_scene(n_particles=200, timing=Timing(
        dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.147,
        average_time=0.049, samples_per_period=16))
    loose = SteadyController(SteadyCriteria(window=0.049, drift_tolerance=1e3,
                                            uniformity_tolerance=1e3,
                                            v_floor_over_sqrt_gd=1e3, min_flow_time=0.0))
    tight = SteadyController(SteadyCriteria(window=0.147, drift_tolerance=1e-9,
                                            uniformity_tolerance=1e-9,
                                            v_floor_over_sqrt_gd=1e-9, min_flow_time=0.0))
    quiet = lambda _: None  # noqa: E731
    edited, fresh_tight = tmp_path / "edited", tmp_path / "fresh_tight"
    first = simulate(scene, edited, controller=loose, scene_name="x", log=quiet)
    assert first["steady"]
    (edited / "manifest.json").unlink()  # what Snakemake does when the params change
    lines: list[str] = []
    again = simulate(scene, edited, controller=tight, scene_name="x", log=lines.append)
    assert any("deciding them again" in line for line in lines)
    ref = simulate(scene, fresh_tight, controller=tight, scene_name="x", log=quiet)
    assert not again["steady"] and again["verdict"] == ref["verdict"]
    assert again["segments"] == ref["segments"]
    assert again["average_segments"] == ref["average_segments"]
    # and back to the loose settings: fewer segments needed, the extra ones are deleted
    (edited / "manifest.json").unlink()
    back = simulate(scene, edited, controller=loose, scene_name="x", log=quiet)
    assert back["steady"] and back["segments"] == first["segments"]
    extra = {s["index"] for s in again["segments"]} - {s["index"] for s in back["segments"]}
    assert all(not (edited / f"seg{k:04d}.bin").exists() for k in extra)


DRIVER = textwrap.dedent("""\
    import json, sys
    from granflow.model.scene import Scene
    from granflow.core.joblog import die_with, job_pid
    from granflow.run.simulate import FixedController, simulate
    die_with(job_pid(), every=0.1)
    scene = Scene.from_dict(json.loads(open(sys.argv[1]).read()))
    simulate(scene, sys.argv[2], controller=FixedController(transient_time=0.098),
             scene_name="orphan", log=lambda line: print(line, flush=True))
    """)


def test_a_killed_unreaped_job_counts_as_ended():
    """A SIGKILLed Snakemake whose parent has not reaped it is a zombie: it has ended."""
    from granflow.core.joblog import _alive, _start_time

    proc = subprocess.Popen(["sleep", "30"])
    start = _start_time(proc.pid)
    assert _alive(proc.pid, start)
    os.kill(proc.pid, signal.SIGKILL)
    deadline = time.monotonic() + 5
    while Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert not _alive(proc.pid, start)
    proc.wait()
    assert not _alive(proc.pid, start)


def test_job_pid_finds_the_program_not_a_mention():
    from granflow.core.joblog import _runs

    assert _runs(b"/venv/bin/python\0/venv/bin/snakemake\0--cores\0002", "snakemake")
    assert _runs(b"python3\0-m\0snakemake\0-n", "snakemake")
    assert _runs(b"snakemake\0all", "snakemake")
    assert not _runs(b"/bin/bash\0-c\0set -euo pipefail; python .snakemake/scripts/t.py",
                     "snakemake")
#: stands in for Snakemake (a program named snakemake): runs the job through a shell whose
#: command line mentions .snakemake/, as Snakemake runs a script
JOB = ("import subprocess, sys\n"
       "subprocess.run(['bash', '-c', 'set -e; cd .; ' + sys.argv[1] + ' .snakemake/x; true'])\n")


def _python_in(run_dir: Path) -> list[int]:
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            continue
        if b"driver.py" in cmd and str(run_dir).encode() in cmd:
            out.append(int(pid))
    return out


@pytest.mark.liggghts
def test_orphaned_job_dies_with_its_workflow_and_the_rerun_completes(tmp_path, reference):
    run = tmp_path / "run"
    (tmp_path / "driver.py").write_text(DRIVER)
    (tmp_path / "scene.json").write_text(json.dumps(_scene().to_dict()))
    job = f"{sys.executable} {tmp_path / 'driver.py'} {tmp_path / 'scene.json'} {run}"
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "snakemake").write_text(JOB)
    fake = subprocess.Popen([sys.executable, str(tmp_path / "bin" / "snakemake"), job],
                            stdout=open(tmp_path / "job.log", "w"), stderr=subprocess.STDOUT,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not (run / "state.json").exists() or \
                not json.loads((run / "state.json").read_text())["segments"]:
            assert time.monotonic() < deadline and fake.poll() is None
            time.sleep(0.01)
        fake.send_signal(signal.SIGKILL)  # the Snakemake process alone
        fake.wait()
        deadline = time.monotonic() + 5
        while _python_in(run) and time.monotonic() < deadline:
            time.sleep(0.05)
        left = _python_in(run)
    finally:
        try:
            os.killpg(fake.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert not left, f"the job outlived its Snakemake: pids {left}"
    assert not (run / "manifest.json").exists()
    simulate(_scene(), run, controller=_controller(), scene_name="orphan", log=lambda _: None)
    _same_run(reference, run)


# ---- a finished workflow run heals, and only result keys rerun a simulation -------------------
# The workflow cases run Snakemake on tests/data/tiny_config.yaml (two scenes of 400 beads).
# Without LIGGGHTS, a finished run is made by `snakemake --touch -F` over empty outputs: every
# job is then recorded with its params as after a real run, which is what the dry runs compare.
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
ROOT = Path(__file__).resolve().parents[1]
TINY_SCENE = "theta~24/N~12500/gamma~0/dl~0.333"


def _smk(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(SNAKEMAKE + ["-s", str(ROOT / "Snakefile"), "-d", str(workdir),
                                       *args], capture_output=True, text=True, timeout=900)


def _tiny_workdir(path: Path) -> Path:
    (path / "config").mkdir(parents=True)
    shutil.copy(ROOT / "tests" / "data" / "tiny_config.yaml", path / "config" / "config.yaml")
    return path


def _planned(workdir: Path, *targets: str) -> dict[str, int]:
    """Rule -> job count of a dry run (its job stats table)."""
    out = _smk(workdir, "-n", "--cores", "1", "--quiet", "rules", *targets)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    text = out.stdout + out.stderr
    return {m.group(1): int(m.group(2)) for m in
            re.finditer(r"^(\w+)\s+(\d+)$", text, flags=re.M)
            if m.group(1) != "total"}


@pytest.fixture(scope="module")
def touched(tmp_path_factory):
    """A tiny workdir whose every output exists and is recorded (``--touch -F``)."""
    workdir = _tiny_workdir(tmp_path_factory.mktemp("touched"))
    summary = _smk(workdir, "--summary", "--cores", "1")
    assert summary.returncode == 0, summary.stderr[-2000:]
    plan = _smk(workdir, "-n", "-F", "--cores", "1")  # the benchmark files too
    benchmarks = [m.group(1) for m in re.finditer(
        r"^\s+benchmark: (\S+)$", plan.stdout + plan.stderr, flags=re.M)]
    for line in [*summary.stdout.splitlines()[1:], *benchmarks]:
        path = workdir / line.split("\t")[0]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    out = _smk(workdir, "--touch", "-F", "--cores", "1")
    assert out.returncode == 0, out.stderr[-2000:]
    assert _planned(workdir) == {}, "the touched run is not finished"
    return workdir


@pytest.fixture
def finished(touched, tmp_path):
    """A copy of the touched run (its .snakemake records too), free to edit."""
    workdir = tmp_path / "w"
    shutil.copytree(touched, workdir, symlinks=True)
    return workdir


def test_a_deleted_sweep_nc_is_redone(finished):
    (finished / "results" / "sweep" / "sweep.nc").unlink()
    planned = _planned(finished)
    assert planned.get("collect_sweep") == 1 and "simulate" not in planned, planned


def _cosmetic_leaves(node, path=()):
    """Dotted config keys (a ``[0]`` for a list item) the schema marks ``result: false``, or
    that lie under such a key."""
    from granflow.core import schema as core_schema

    if node.get("result") is False:
        if node.get("properties"):
            for key, sub in node["properties"].items():
                yield from _cosmetic_leaves({**sub, "result": False}, path + (key,))
        else:
            yield path, node
        return
    for key, sub in node.get("properties", {}).items():
        yield from _cosmetic_leaves(sub, path + (key,))
    if isinstance(node.get("items"), dict):
        yield from _cosmetic_leaves(node["items"], path + (0,))
    del core_schema


def _edited(value, node):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int) and node.get("type") == "integer":
        return value + 1
    if isinstance(value, (int, float)):
        return value * 1.5 if "maximum" not in node else (value + node["maximum"]) / 2
    if isinstance(value, str):
        return value + "x"
    raise AssertionError(f"no edit for {value!r}")


def _cosmetic_edits():
    import yaml

    from granflow.core import schema as core_schema
    from granflow.model import config as gconfig

    base = gconfig.load(ROOT / "tests" / "data" / "tiny_config.yaml",
                        presets_dir=ROOT / "config" / "presets")  # as the workdir has it
    user = yaml.safe_load((ROOT / "tests" / "data" / "tiny_config.yaml").read_text())
    edits = []
    for path, node in _cosmetic_leaves(core_schema.schema()):
        data, have = base, True
        for key in path:
            try:
                data = data[key]
            except (KeyError, IndexError, TypeError):
                have = False
                break
        if not have:
            continue  # not in this config (an h_stop grid's id): nothing to edit
        edit = copy.deepcopy(user)
        node_ = edit
        for key in path[:-1]:
            if isinstance(key, int):
                node_ = node_[key]
            else:
                node_ = node_.setdefault(key, {})
        node_[path[-1]] = _edited(data, node)
        edits.append(pytest.param(edit, id=".".join(map(str, path))))
    return edits


import copy  # noqa: E402 (used by the helpers above, which run at collection)

COSMETIC_EDITS = _cosmetic_edits()


def test_the_cosmetic_keys_the_edits_cover():
    ids = {p.id for p in COSMETIC_EDITS}
    assert {"timing.thermo_every", "limits.max_dump_gb", "limits.max_steps",
            "parallel.beads_per_rank", "parallel.max_ranks", "parallel.neighbor_skin_over_d",
            "grid.0.id"} <= ids, ids


def _write_config(workdir: Path, cfg: dict) -> None:
    import yaml

    (workdir / "config" / "config.yaml").write_text(yaml.safe_dump(cfg, sort_keys=False))


@pytest.mark.parametrize("edit", COSMETIC_EDITS)
def test_a_key_that_changes_no_result_reruns_no_simulation(finished, edit):
    _write_config(finished, edit)
    planned = _planned(finished)
    assert "simulate" not in planned and "reduce_profiles" not in planned, planned


def test_a_number_written_as_a_float_reruns_nothing(finished):
    import yaml

    cfg = yaml.safe_load((finished / "config" / "config.yaml").read_text())
    cfg["grid"][0]["theta"] = 24.0
    cfg["material"] = {"density": 2500, "d": 0.006}  # the defaults, written as int and float
    cfg["timing"]["max_time"] = int(round(cfg["timing"]["max_time"] * 1000)) / 1000
    _write_config(finished, cfg)
    assert _planned(finished) == {}


def test_a_result_key_still_reruns_the_simulations(finished):
    import yaml

    cfg = yaml.safe_load((finished / "config" / "config.yaml").read_text())
    cfg["material"] = {"friction_pp": 0.45}
    _write_config(finished, cfg)
    assert _planned(finished).get("simulate") == 2


def test_a_hostile_ablation_id_is_refused_before_anything_runs(finished):
    import yaml

    run = finished / "results" / "scenes" / TINY_SCENE
    before = {p: p.stat().st_mtime_ns for p in run.rglob("*")}
    cfg = yaml.safe_load((finished / "config" / "config.yaml").read_text())
    cfg["ablation"] = {"rows": {"t24": {}}, "gravity_rows": {},
                       "flowrule": {"theta": []},
                       "variants": [{"id": "..", "dt": 5.0e-5}]}
    _write_config(finished, cfg)
    out = _smk(finished, "--cores", "1", "ablation")
    assert out.returncode != 0
    assert "config key 'ablation.variants[0].id' = '..'" in out.stdout + out.stderr
    assert {p: p.stat().st_mtime_ns for p in run.rglob("*")} == before


# ---- the real thing: a tiny finished run, damaged, heals -----------------------------------
@pytest.fixture(scope="module")
def real_run(tmp_path_factory):
    workdir = _tiny_workdir(tmp_path_factory.mktemp("real"))
    out = _smk(workdir, "--cores", "2", "results/sweep/sweep.nc")
    assert out.returncode == 0, out.stderr[-3000:]
    return workdir


def _tiny_run(workdir: Path) -> str:
    """The tiny scene's run name: its point, then ``p~<digest>/seed~1`` (the tiny config is
    not the reproduction's)."""
    (run,) = (workdir / "results" / "scenes" / TINY_SCENE).glob("**/seed~1")
    return str(run.relative_to(workdir / "results" / "scenes"))


def _profiles_data(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load().drop_attrs()


@pytest.mark.liggghts
def test_a_damaged_kept_dump_is_named_and_the_same_snakemake_redoes_the_run(real_run):
    from granflow.run.reduction import check_kept_dumps

    name = _tiny_run(real_run)
    scene = real_run / "results" / "scenes" / name
    manifest = scene / "run" / "manifest.json"
    reference = _profiles_data(scene / "profiles.nc")
    check_kept_dumps(manifest)  # the undamaged run passes
    kept = json.loads(manifest.read_text())["reduced_segments"]
    dump = scene / "run" / f"seg{kept[-1]:04d}.bin"
    whole = dump.read_bytes()
    dump.write_bytes(whole[: len(whole) // 2])  # truncated
    with pytest.raises(verify.IncompleteOutputError, match=str(dump)):
        check_kept_dumps(manifest)
    dump.unlink()  # deleted
    with pytest.raises(verify.IncompleteOutputError, match=f"{dump}: missing"):
        check_kept_dumps(manifest)
    dump.write_bytes(whole[:-10])  # truncated, as the workflow meets it
    (scene / "profiles.nc").unlink()
    target = f"results/scenes/{name}/profiles.nc"
    first = _smk(real_run, "--cores", "2", target)
    text = first.stdout + first.stderr
    assert first.returncode == 0 and "Traceback" not in text, text[-3000:]
    lines = [line for line in text.splitlines() if line.startswith("granflow heal: ")]
    assert len(lines) == 1 and str(dump.relative_to(real_run)) in lines[0]
    assert "the run is redone" in lines[0]
    assert manifest.exists()
    assert _profiles_data(scene / "profiles.nc").equals(reference)


@pytest.mark.liggghts
def test_a_garbage_profiles_nc_is_named_and_reduced_again(real_run):
    name = _tiny_run(real_run)
    scene = real_run / "results" / "scenes" / name
    reference = _profiles_data(scene / "profiles.nc")
    (scene / "profiles.nc").write_bytes(b"not a netCDF file\n" * 20)
    (real_run / "results" / "sweep" / "sweep.nc").unlink()
    first = _smk(real_run, "--cores", "2", "results/sweep/sweep.nc")
    text = first.stdout + first.stderr
    assert first.returncode == 0 and "Traceback" not in text, text[-3000:]
    lines = [line for line in text.splitlines() if line.startswith("granflow heal: ")]
    assert len(lines) == 1
    assert f"results/scenes/{name}/profiles.nc: not a readable netCDF" in lines[0]
    assert "simulate" not in text.split("Job stats")[1].split("Select jobs")[0]
    assert _profiles_data(scene / "profiles.nc").equals(reference)
