"""Reliability report: tiny scenes at the extremes, and the cost of a killed job.

Runs, on one rank, 200 beads on an 8d x 8d base at dt = 1e-4 s (dt = 5e-5 s for the pile at
rest), and prints one table row per case: Gamma = 0, 0.001, 6.4, 20 at theta = 20 deg;
theta = 0 and 45 deg under the production steady-state controller with a 0.245 s limit; a pile
thinner than one layer; a pile at rest over 0.49 s; an unstable time step. Then it kills a
``simulate`` job with SIGKILL after its first segment, runs it again, and prints the wall time
lost against an uninterrupted run. Takes about a minute.

    .venv/bin/python benchmarks/extremes_report.py [--out /tmp/granflow-extremes]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

from granflow.core.schema import defaults
from granflow.engine.liggghts_run import LiggghtsError
from granflow.model.material import Material, SceneError
from granflow.model.scene import Bed, Box, G, Scene, Timing, Vibration
from granflow.run.reduction import reduce_run
from granflow.run.rundir import RunState, run_time_series
from granflow.run.simulate import FixedController, simulate
from granflow.run.steady import SteadyController, SteadyCriteria

D = 0.006
SHORT = {"dt": 1e-4, "settle_time": 0.1, "tilt_time": 0.05, "segment_time": 0.049,
         "max_time": 0.098, "average_time": 0.049}


def make(theta=20.0, gamma=0.0, n=200, seed=1, **timing) -> Scene:
    return Scene(material=Material(), box=Box(8, 8), bed=Bed(), theta_deg=theta,
                 n_particles=n, vibration=Vibration(gamma=gamma),
                 timing=Timing(**{**SHORT, **timing}), seed=seed)


def case(out: Path, name: str, build, controller) -> dict:
    row = {"case": name}
    t0 = time.monotonic()
    try:
        scene = build()
    except SceneError as err:
        return {**row, "outcome": "refused", "note": str(err)}
    run_dir = out / name.replace(" ", "_").replace("=", "")
    shutil.rmtree(run_dir, ignore_errors=True)
    try:
        manifest = simulate(scene, run_dir, controller=controller, log=lambda line: None)
    except LiggghtsError as err:
        return {**row, "outcome": "failed", "wall": time.monotonic() - t0,
                "note": str(err).replace(str(out) + "/", "")}
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc", bin_width_over_d=1.0)
    last = ts.sel(time=slice(float(ts.time[-1]) - 0.049 + 1e-9, None))
    ke = ts.kinetic_energy.values
    return {**row, "outcome": "steady" if manifest["steady"] else "not steady",
            "segments": len(manifest["segments"]), "wall": time.monotonic() - t0,
            "vx": float(last.mean_vx.mean()) / math.sqrt(G * D),
            "h": float(last.free_surface.mean()) / D,
            "ke_ratio": float(ke[-5:].mean() / ke[:5].mean()),
            "note": manifest["verdict"].get("reason", "")}


def print_table(rows: list[dict]) -> None:
    head = (f"{'case':<22} {'outcome':<11} {'seg':>3} {'wall s':>6} {'vx/sqrt(gd)':>11} "
            f"{'h/d':>5} {'KE end/start':>12}  note")
    print(head)
    print("-" * len(head))
    for r in rows:
        def num(key: str, f: str, r: dict = r) -> str:
            return format(r[key], f) if key in r else ""
        print(f"{r['case']:<22} {r['outcome']:<11} {num('segments', 'd'):>3} "
              f"{num('wall', '.1f'):>6} {num('vx', '.4f'):>11} {num('h', '.2f'):>5} "
              f"{num('ke_ratio', '.2g'):>12}  {r.get('note', '')[:110]}")


DRIVER = textwrap.dedent("""\
    import json, sys
    from granflow.model.scene import Scene
    from granflow.run.simulate import FixedController, simulate
    scene = Scene.from_dict(json.loads(open(sys.argv[1]).read()))
    simulate(scene, sys.argv[2], controller=FixedController(transient_time=0.098),
             log=lambda line: print(line, flush=True))
    """)


def kill_and_resume(out: Path) -> None:
    """Wall time of an uninterrupted job against a job killed in segment 2 and rerun."""
    scene = make(theta=24.0, max_time=0.098, average_time=0.147)
    (out / "driver.py").write_text(DRIVER)
    (out / "resume_scene.json").write_text(scene.to_json())
    cmd = [sys.executable, str(out / "driver.py"), str(out / "resume_scene.json")]

    def job(run_dir: Path) -> subprocess.Popen:
        return subprocess.Popen(cmd + [str(run_dir)], stdout=subprocess.DEVNULL,
                                stderr=subprocess.STDOUT, start_new_session=True)

    def segments(run_dir: Path) -> int:
        try:
            return len(json.loads((run_dir / "state.json").read_text())["segments"])
        except (OSError, ValueError, KeyError):
            return 0

    ref, killed = out / "resume_ref", out / "resume_killed"
    for d in (ref, killed):
        shutil.rmtree(d, ignore_errors=True)
    t0 = time.monotonic()
    job(ref).wait()
    t_ref = time.monotonic() - t0
    for kill_after in (1, 3):
        shutil.rmtree(killed, ignore_errors=True)
        t0 = time.monotonic()
        proc = job(killed)
        while segments(killed) < kill_after and proc.poll() is None:
            time.sleep(0.01)
        time.sleep(0.15)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        t_kill = time.monotonic() - t0
        t0 = time.monotonic()
        job(killed).wait()
        t_resume = time.monotonic() - t0
        a = reduce_run(ref / "manifest.json", ref / "profiles.nc", bin_width_over_d=1.0)
        b = reduce_run(killed / "manifest.json", killed / "profiles.nc", bin_width_over_d=1.0)
        dphi = float(np.nanmax(np.abs(a["phi"].values - b["phi"].values)))
        print(f"killed after segment {kill_after} of 5: uninterrupted {t_ref:.1f} s, killed "
              f"at {t_kill:.1f} s + resumed {t_resume:.1f} s = {t_kill + t_resume:.1f} s; "
              f"time lost {t_kill + t_resume - t_ref:+.1f} s; max |phi - phi_ref| = {dphi:.2g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/granflow-extremes"))
    args = ap.parse_args()
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    fixed = FixedController(transient_time=0.049)
    limit = {"max_time": 0.245}
    rows = [case(out, f"Gamma={g:g}", lambda g=g: make(gamma=g), fixed)
            for g in (0.0, 0.001, 6.4, 20.0)]
    for theta in (0.0, 45.0):
        rows.append(case(out, f"theta={theta:g} (limit)", lambda t=theta: make(theta=t, **limit),
                         SteadyController(SteadyCriteria(**{**defaults("steady"), "window": 0.098}))))
    rows.append(case(out, "N=63 (< 1 layer)", lambda: make(n=63), fixed))
    rows.append(case(out, "at rest, dt=5e-5", lambda: make(
        theta=0.0, dt=5e-5, settle_time=0.2, tilt_time=0.0, segment_time=0.098,
        max_time=0.49, average_time=0.098), FixedController(transient_time=0.392)))
    rows.append(case(out, "dt=4e-4 (override)", lambda: Scene(
        **{**make().__dict__, "timing": Timing(**{**SHORT, "dt": 4e-4},
                                               allow_unstable_dt=True)}), fixed))
    rows.append(case(out, "dt=4e-4 (no override)",
                     lambda: make(dt=4e-4), fixed))
    print_table(rows)
    print()
    kill_and_resume(out)


if __name__ == "__main__":
    main()
