"""A broken simulation fails its job, points at its log, and publishes nothing.

LIGGGHTS' failure modes are played by small stand-in executables (``$GRANFLOW_LIGGGHTS``):
a non-zero exit, an ``ERROR`` line, lost atoms, NaN in the thermo output, beads escaping
through the floor, a blow-up. NaN in a dump is refused by the reducer. With Snakemake's
``--keep-going`` a broken scene fails alone and the rest of the sweep completes.
"""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from helpers import tiny_scene

from granflow.engine import liggghts_run
from granflow.engine.dump import ATOM_COLUMNS
from granflow.engine.liggghts_run import LiggghtsError
from granflow.engine.verify import BrokenRunError
from granflow.model.scene import Timing
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, Progress, Watchdog, simulate

TINY = Timing(dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.098,
              average_time=0.049)
#: a thermo line of the settle/segment inputs: step atoms c_ke c_v2max c_zmax c_zmin
THERMO = "{step} 204 1e-5 {v2} 0.03 {zmin}"


def fake_liggghts(tmp_path: Path, body: str) -> Path:
    """An executable standing in for LIGGGHTS that runs the shell ``body``."""
    exe = tmp_path / "fake_liggghts"
    exe.write_text("#!/bin/sh\n" + textwrap.dedent(body))
    exe.chmod(0o755)
    return exe


FAILURES = {
    "exit code": ("echo 'LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0)'\nexit 3\n",
                  r"LIGGGHTS exited with code 3; see .*settle\.log"),
    "ERROR line": ("echo 'ERROR: Cannot open file initial.data (read_data.cpp:240)'\nexit 1\n",
                   r"LIGGGHTS run failed \('ERROR: Cannot open file initial.data.*'\); "
                   r"see .*settle\.log"),
    "ERROR, exit 0": ("echo 'ERROR on proc 0: Bad grid of processors'\nexit 0\n",
                      r"LIGGGHTS run failed \('ERROR on proc 0.*see .*settle\.log"),
    "lost atoms": ("echo 'ERROR: Lost atoms: original 204 current 190 (thermo.cpp:445)'\n"
                   "exit 1\n", r"LIGGGHTS lost atoms .*beads left the box.*see .*settle\.log"),
    "nan thermo": (f"echo '{THERMO.format(step=1000, v2='nan', zmin=0.01)}'\nexit 0\n",
                   r"non-finite bead state at step 1000 \(NaN or inf\); see .*settle\.log"),
    "escaped": (f"echo '{THERMO.format(step=0, v2=0.0, zmin=0.01)}'\n"
                f"echo '{THERMO.format(step=1000, v2=0.01, zmin=-0.02)}'\nsleep 5\n",
                r"beads escaped through the floor at step 1000: z_min = -0.02 m; "
                r"see .*settle\.log"),
    "blow-up": (f"echo '{THERMO.format(step=1000, v2=1e6, zmin=0.01)}'\nsleep 5\n",
                r"energy blow-up at step 1000: a bead moves at 1e\+03 m/s.*time step is "
                r"probably unstable; see .*settle\.log"),
}


@pytest.mark.parametrize("kind", list(FAILURES))
def test_simulate_fails_pointing_at_its_log(tmp_path, monkeypatch, kind):
    body, message = FAILURES[kind]
    monkeypatch.setenv("GRANFLOW_LIGGGHTS", str(fake_liggghts(tmp_path, body)))
    run_dir = tmp_path / "run"
    with pytest.raises(LiggghtsError, match=message) as err:
        simulate(tiny_scene(timing=TINY), run_dir, controller=FixedController(0.049),
                 log=lambda line: None)
    assert str((run_dir / "settle.log").resolve()) in str(err.value)
    assert not (run_dir / "manifest.json").exists()
    assert not (run_dir / "settled.restart").exists()
    assert not list(run_dir.glob("seg*.bin")) and not list(run_dir.glob("seg*.dump"))


def test_watchdog_stops_a_running_binary(tmp_path, monkeypatch):
    """The watchdog kills LIGGGHTS at once: the stand-in would sleep 5 s after escaping."""
    import time

    body, message = FAILURES["escaped"]
    monkeypatch.setenv("GRANFLOW_LIGGGHTS", str(fake_liggghts(tmp_path, body)))
    scene = tiny_scene(timing=TINY)
    watchdog = Watchdog(scene, Progress("x", lambda s: None, scene))
    t0 = time.monotonic()
    with pytest.raises(LiggghtsError, match=message.replace("settle", "x")):
        liggghts_run.run("in", tmp_path, tmp_path / "x.log", on_line=watchdog)
    assert time.monotonic() - t0 < 4


def test_check_output_names_the_line_and_the_log():
    with pytest.raises(LiggghtsError, match=r"\('ERROR: Illegal fix move command'\); see a.log"):
        liggghts_run.check_output("Setting up run ...\nERROR: Illegal fix move command\n",
                                  "a.log")
    liggghts_run.check_output("Loop time of 1.2 on 1 procs for 1000 steps\n", "a.log")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("finished") / "run"
    simulate(tiny_scene(n_particles=200, timing=TINY), run_dir,
             controller=FixedController(0.049), log=lambda line: None)
    return run_dir


@pytest.mark.liggghts
@pytest.mark.parametrize("dump, value", [("seg0002.bin", "nan"), ("seg0002.bin", "-inf"),
                                         ("seg0002.contacts", "nan")])
def test_reducer_refuses_nan_in_a_dump(finished_run, tmp_path, dump, value):
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    (run_dir / "timeseries.nc").unlink(missing_ok=True)
    path = run_dir / dump
    if dump.endswith(".bin"):  # binary atom dump: 100-byte header, a chunk length, values
        data = bytearray(path.read_bytes())
        ncol, vx = len(ATOM_COLUMNS), ATOM_COLUMNS.index("vx")
        offset = 104 + 8 * (3 * ncol + vx)  # atom row 4, column vx of the first snapshot
        data[offset:offset + 8] = np.array([float(value)], "<f8").tobytes()
        path.write_bytes(bytes(data))
        where = f": vx = {value} of atom row 4 "
    else:
        lines = path.read_text().splitlines()
        row = lines[12].split()
        row[4] = value
        lines[12] = " ".join(row)
        path.write_text("\n".join(lines) + "\n")
        where = " line 13 "
    out = run_dir / "profiles.nc"
    log = dump.split(".")[0] + ".log"
    with pytest.raises(BrokenRunError, match=rf"non-finite value in .*{dump}(?:{where}).*"
                                             rf"the simulation blew up; see .*{log}"):
        reduce_run(run_dir / "manifest.json", out, bin_width_over_d=1.0)
    assert not out.exists() and not out.with_name("profiles.nc.part").exists()


@pytest.mark.liggghts
def test_reducer_accepts_the_clean_run(finished_run, tmp_path):
    run_dir = tmp_path / "run"
    shutil.copytree(finished_run, run_dir)
    ds = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc", bin_width_over_d=1.0)
    assert (run_dir / "profiles.nc").exists() and float(ds["phi"].max()) > 0.3


@pytest.mark.liggghts
def test_keep_going_finishes_the_rest_of_the_sweep(root, tmp_path):
    """One scene's LIGGGHTS fails (theta = 20): its job fails naming its log and writes no
    profiles.nc; with --keep-going the theta = 24 scene still completes."""
    real = shutil.which("liggghts")
    assert real, "LIGGGHTS is not installed"
    wrapper = fake_liggghts(tmp_path, f"""\
        case "$PWD" in
          *theta~20*) echo 'ERROR: Lost atoms: original 604 current 598 (thermo.cpp:445)'
                      exit 1 ;;
        esac
        exec {real} "$@"
        """)
    work = tmp_path / "work"
    (work / "config").mkdir(parents=True)
    shutil.copy(root / "tests" / "data" / "tiny_config.yaml", work / "config" / "config.yaml")
    env = {**os.environ, "GRANFLOW_LIGGGHTS": str(wrapper)}
    cmd = [sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"), "-d", str(work),
           "--cores", "2", "--keep-going"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=env)
    text = out.stdout + out.stderr
    assert out.returncode != 0, text[-2000:]
    # the runs' directories end in [p~<digest>/]seed~1 below the scene's point
    good = work / "results/scenes/theta~24/N~12500/gamma~0/dl~0.333"
    bad = work / "results/scenes/theta~20/N~12500/gamma~4.26/dl~0.333"
    assert list(good.glob("**/seed~1/profiles.nc")), text[-3000:]
    assert not list(bad.glob("**/profiles.nc")) and not list(bad.glob("**/run/manifest.json"))
    logs = work / "logs/simulate/theta~20/N~12500/gamma~4.26/dl~0.333"
    (log_path,) = logs.glob("**/seed~1.log")
    run = bad / log_path.relative_to(logs)
    run = run.with_suffix("")
    log = log_path.read_text()
    assert "LIGGGHTS lost atoms" in log and f"see {run / 'run' / 'settle.log'}" in log
    assert str(log_path.relative_to(work)) in text


def _progress_rates(tmp_path, monkeypatch, body: str) -> list[float]:
    monkeypatch.setenv("GRANFLOW_LIGGGHTS", str(fake_liggghts(tmp_path, body)))
    scene = tiny_scene(timing=TINY)
    lines: list[str] = []
    progress = Progress("x", lines.append, scene, every=0.0)
    progress.start("segment 1", 0.0, 10.0)
    liggghts_run.run("in", tmp_path, tmp_path / "x.log",
                     on_line=Watchdog(scene, progress))
    import re
    return [float(re.search(r"([0-9,]+) steps/s", s).group(1).replace(",", ""))
            for s in lines]


def test_progress_rates_use_liggghts_clock_when_lines_come_in_a_burst(tmp_path, monkeypatch):
    # 11 thermo lines written at once (as a block-buffered pipe delivers them); LIGGGHTS'
    # cpu column says 1000 steps took 0.5 s of loop time, and a second run command restarts
    # the clock: every printed rate must be 2000 steps/s (the arrival times would say ~1e8)
    rows = [THERMO.format(step=1000 * k, v2=0.0, zmin=0.01) + f" {0.5 * k}" for k in range(6)]
    rows += [THERMO.format(step=5000 + 1000 * k, v2=0.0, zmin=0.01) + f" {0.5 * k}"
             for k in range(6)]
    body = "".join(f"echo '{r}'\n" for r in rows)
    rates = _progress_rates(tmp_path, monkeypatch, body)
    assert len(rates) == 11 and all(r == pytest.approx(2000, rel=1e-6) for r in rates)


def test_progress_rates_from_arrival_times_without_the_clock(tmp_path, monkeypatch):
    # no cpu column: a line every 0.2 s, 1000 steps apart, is 5000 steps/s within 20 %
    body = "".join(f"echo '{THERMO.format(step=1000 * k, v2=0.0, zmin=0.01)}'\nsleep 0.2\n"
                   for k in range(6))
    rates = _progress_rates(tmp_path, monkeypatch, body)
    assert len(rates) == 5 and all(r == pytest.approx(5000, rel=0.2) for r in rates)


def test_progress_says_no_rate_before_a_step_is_measured():
    # a second thermo line at the first one's step (LIGGGHTS prints step 0 twice around a
    # run command) has no rate yet: it must not divide by zero into a time left of 1e13 s
    scene = tiny_scene(timing=TINY)
    lines: list[str] = []
    progress = Progress("x", lines.append, scene, every=0.0)
    progress.start("segment 1", 0.0, 10.0)
    progress.thermo(0, 0.0)
    progress.thermo(0, 0.0)
    progress.thermo(1000, 0.5)
    assert lines[0].endswith("no step measured yet") and "time left" not in lines[0]
    assert lines[1].endswith("2,000 steps/s, time left <= " + f"{(10.0 / scene.dt - 1000) / 2000:,.0f} s")
