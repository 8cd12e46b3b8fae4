"""A simulate job killed with SIGKILL resumes from its last finished segment.

The job runs in a subprocess (as Snakemake runs it); once ``state.json`` lists a finished
segment it is killed with SIGKILL in the middle of the next one, then started again with the
same command. The rerun must continue (not start from zero), leave no ``.part`` file, write
``manifest.json`` only at the end, and give the profiles of an uninterrupted run.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import xarray as xr
from helpers import tiny_scene

from granflow.model.scene import Timing
from granflow.run.reduction import reduce_run
from granflow.run.simulate import simulate

DRIVER = textwrap.dedent("""\
    import json, sys
    from granflow.model.scene import Scene
    from granflow.run.simulate import FixedController, simulate
    scene = Scene.from_dict(json.loads(open(sys.argv[1]).read()))
    simulate(scene, sys.argv[2], controller=FixedController(transient_time=0.098),
             scene_name="resume", log=lambda line: print(line, flush=True))
    """)


def scene_dict():
    sys.path.insert(0, str(Path(__file__).parent))
    from helpers import tiny_scene

    from granflow.model.scene import Timing

    return tiny_scene(n_particles=200, timing=Timing(
        dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.098,
        average_time=0.147)).to_dict()


def start(tmp_path: Path, run_dir: Path, log: Path) -> subprocess.Popen:
    (tmp_path / "driver.py").write_text(DRIVER)
    (tmp_path / "scene.json").write_text(json.dumps(scene_dict()))
    return subprocess.Popen([sys.executable, str(tmp_path / "driver.py"),
                             str(tmp_path / "scene.json"), str(run_dir)],
                            stdout=open(log, "a"), stderr=subprocess.STDOUT,
                            start_new_session=True)


def finished_segments(run_dir: Path) -> int:
    try:
        return len(json.loads((run_dir / "state.json").read_text())["segments"])
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        return 0


def liggghts_in(run_dir: Path) -> list[int]:
    """Processes whose working directory is ``run_dir`` (a LIGGGHTS left running)."""
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if Path(os.readlink(f"/proc/{pid}/cwd")) == run_dir.resolve():
                out.append(int(pid))
        except OSError:
            pass
    return out


def run_and_kill(tmp_path: Path, run_dir: Path, log: Path) -> tuple[float, int]:
    """Start the job, SIGKILL it during the segment after the first finished one."""
    t0 = time.monotonic()
    proc = start(tmp_path, run_dir, log)
    try:
        while finished_segments(run_dir) < 1:
            assert proc.poll() is None, log.read_text()
            assert not (run_dir / "manifest.json").exists()
            time.sleep(0.01)
        time.sleep(0.15)  # well into segment 2
        k = finished_segments(run_dir)
        proc.send_signal(signal.SIGKILL)  # the Python job only: LIGGGHTS must die with it
        proc.wait()
        time.sleep(0.3)
        orphans = liggghts_in(run_dir)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # nothing of ours is left running
        except ProcessLookupError:
            pass
    assert not orphans, f"LIGGGHTS outlived its killed job: pids {orphans}"
    return time.monotonic() - t0, k


def run_to_end(tmp_path: Path, run_dir: Path, log: Path) -> float:
    t0 = time.monotonic()
    proc = start(tmp_path, run_dir, log)
    assert proc.wait(timeout=120) == 0, log.read_text()
    return time.monotonic() - t0


def first_segment(run_dir: Path) -> dict[str, int]:
    """Modification times of segment 1's files (its restart is deleted two segments on)."""
    return {p.name: p.stat().st_mtime_ns for p in run_dir.glob("seg0001.*")
            if p.suffix != ".restart"}


def bulk_phi(run_dir: Path) -> tuple[float, xr.Dataset]:
    ds = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc", bin_width_over_d=1.0)
    z = ds["z_over_d"].values
    # the pile of 200 beads is ~2 layers deep: the bins just below and above the bed top
    return float(ds["phi"].values[(z > -1) & (z < 1)].mean()), ds


@pytest.mark.liggghts
def test_killed_job_resumes_from_its_last_segment(tmp_path):
    ref_dir, run_dir = tmp_path / "uninterrupted", tmp_path / "killed"
    t_ref = run_to_end(tmp_path, ref_dir, tmp_path / "ref.log")

    log = tmp_path / "killed.log"
    t_killed, k = run_and_kill(tmp_path, run_dir, log)
    assert k >= 1
    assert not (run_dir / "manifest.json").exists()
    state = json.loads((run_dir / "state.json").read_text())
    for seg in state["segments"]:  # what state.json calls finished is under its final name
        assert (run_dir / seg["atom_dump"]).stat().st_size > 0
    # a half-written segment exists only under a .part name
    assert not (run_dir / f"seg{k + 1:04d}.bin").exists()
    kept = first_segment(run_dir)
    settled = (run_dir / "settle.log").stat().st_mtime_ns

    t_resumed = run_to_end(tmp_path, run_dir, log)
    text = log.read_text()
    assert f"resuming after segment {k} " in text
    assert (run_dir / "settle.log").stat().st_mtime_ns == settled  # not settled again
    after = first_segment(run_dir)  # untouched, less the dumps pruned at the end
    assert all(after[name] == kept[name] for name in after)
    seg1 = json.loads((run_dir / "manifest.json").read_text())["segments"][0]
    pruned = {"all": set(), "atoms": {"seg0001.contacts"},
              "none": {"seg0001.bin", "seg0001.contacts"}}[seg1["kept"]]
    assert set(kept) - set(after) == pruned
    assert not list(run_dir.glob("*.part"))
    ref = json.loads((ref_dir / "manifest.json").read_text())
    got = json.loads((run_dir / "manifest.json").read_text())
    assert [s["index"] for s in got["segments"]] == [s["index"] for s in ref["segments"]]
    assert got["average_segments"] == ref["average_segments"]
    assert got["simulated_time"] == pytest.approx(ref["simulated_time"], abs=1e-12)

    phi_ref, ds_ref = bulk_phi(ref_dir)
    phi, ds = bulk_phi(run_dir)
    assert phi == pytest.approx(phi_ref, rel=0.03)
    assert float(ds["vx"].mean()) == pytest.approx(float(ds_ref["vx"].mean()), rel=0.1,
                                                   abs=0.01)
    lost = t_killed + t_resumed - t_ref
    print(f"\nkill-and-resume: uninterrupted {t_ref:.1f} s; killed after segment {k} at "
          f"{t_killed:.1f} s, resumed in {t_resumed:.1f} s; time lost {lost:.1f} s; "
          f"bulk phi {phi:.4f} vs {phi_ref:.4f}; max |d phi| "
          f"{float(abs(ds['phi'] - ds_ref['phi']).max()):.2g}")


@pytest.mark.liggghts
def test_finished_probe_keeps_only_what_is_read_again(tmp_path):
    """A decided probe (production controller) keeps every segment's time series, the
    restarts and the last snapshot of its last segment; the other dumps are deleted."""
    from granflow.engine import dump
    from granflow.run.hstop import ProbeController
    from granflow.run.simulate import RunState, run_time_series

    run_dir = tmp_path / "probe"
    lines: list[str] = []
    scene = tiny_scene(n_particles=200, timing=Timing(
        dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.3,
        average_time=0.049))
    manifest = simulate(scene, run_dir, controller=ProbeController(threshold=0.01, window=0.098,
                                                                  probe_time=0.3),
                        log=lines.append, reduced=False)
    segs = manifest["segments"]
    assert len(segs) >= 2 and all(s["phase"] == "transient" for s in segs)
    for s in segs:
        assert (run_dir / f"seg{s['index']:04d}.ts.nc").exists()
    assert [s["kept"] for s in segs[:-1]] == ["none"] * (len(segs) - 1)
    assert not any((run_dir / s["atom_dump"]).exists() for s in segs[:-1])
    last = segs[-1]
    assert last["kept"] == "last" and not (run_dir / last["contact_dump"]).exists()
    assert len(dump.read_snapshots(run_dir / last["atom_dump"])) == 1
    assert any("MB of dumps no reducer reads deleted" in line for line in lines)
    # the steady state can still be decided from the kept time series
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    assert ts.sizes["time"] >= len(segs)
