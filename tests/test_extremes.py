"""Tiny scenes at the extremes of the parameter space.

Vibration Gamma = 0, 0.001, 6.4 and 20; tilt 0 and 45 deg under the production steady-state
controller (the flat pile is arrested at the first decision, the steep flow stops at the time
limit and says so, neither loops); a pile at rest at the default time step (it must not gain
energy); an unstable time step (caught at run time, the job fails naming its log). Each scene
has 200 beads on an 8d x 8d base and runs for a few seconds; a pile thinner than one layer is
refused before it runs (test_refusals_scene.py). ``benchmarks/extremes_report.py`` prints
the same cases as a table.
"""

import math

import numpy as np
import pytest
from helpers import tiny_scene

from granflow.core.schema import defaults
from granflow.engine.liggghts_run import LiggghtsError
from granflow.model.scene import G, Timing, Vibration
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, RunState, run_time_series, simulate
from granflow.run.steady import SteadyController, SteadyCriteria

#: two segments of two periods after a short settle: enough to see each regime start
SHORT = dict(dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.098,
             average_time=0.049)


def run(tmp_path, name, controller=None, **scene_kw):
    scene_kw.setdefault("timing", Timing(**SHORT))
    scene = tiny_scene(n_particles=200, **scene_kw)
    run_dir = tmp_path / name
    manifest = simulate(scene, run_dir, scene_name=name, log=lambda line: None,
                        controller=controller or FixedController(transient_time=0.049))
    ts = run_time_series(scene, run_dir, RunState.load(run_dir / "state.json"))
    return scene, run_dir, manifest, ts


@pytest.mark.liggghts
def test_vibration_extremes_run_and_order(tmp_path):
    """Gamma = 0, 0.001, 6.4, 20 at theta = 20 deg: every run finishes and reduces to finite
    profiles; the flow speeds up and the pile dilates with Gamma, and Gamma = 0.001 (an
    amplitude of 2.5e-5 d) behaves like no vibration."""
    out = {}
    for gamma in (0.0, 0.001, 6.4, 20.0):
        scene, run_dir, manifest, ts = run(tmp_path, f"g{gamma:g}", theta_deg=20.0,
                                           vibration=Vibration(gamma=gamma))
        assert (run_dir / "manifest.json").exists()
        assert manifest["scene"]["vibration"]["gamma"] == gamma
        ds = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc",
                        bin_width_over_d=1.0)
        assert np.all(np.isfinite(ds["phi"].values)) and float(ds["phi"].max()) > 0.2
        last = ts.sel(time=slice(ts.time.values[-1] - 0.049 + 1e-9, None))
        out[gamma] = (float(last.mean_vx.mean()), float(last.free_surface.mean()))
    vx = {g: v for g, (v, _) in out.items()}
    h = {g: s for g, (_, s) in out.items()}
    sqrt_gd = math.sqrt(G * 0.006)
    assert abs(vx[0.001] - vx[0.0]) < 0.01 * sqrt_gd
    assert abs(h[0.001] - h[0.0]) < 0.05 * 0.006
    assert vx[20.0] > vx[6.4] > vx[0.0] + 0.02 * sqrt_gd
    assert h[20.0] > h[0.0] + 0.5 * 0.006  # a strongly shaken pile dilates


#: the production controller with a 0.098 s window (2 segments of 0.049 s)
LIMIT = dict(dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, average_time=0.049)


def run_to_limit(tmp_path, theta, max_time):
    controller = SteadyController(SteadyCriteria(**{**defaults("steady"), "window": 0.098}))
    scene, run_dir, manifest, ts = run(tmp_path, f"t{theta:g}", controller=controller,
                                       theta_deg=theta, timing=Timing(**LIMIT,
                                                                      max_time=max_time))
    flow_segments = [s for s in manifest["segments"] if s["phase"] == "transient"]
    # never past max_time: the transient segments plus one averaging segment at most
    assert manifest["simulated_time"] - RunState.load(run_dir / "state.json").t_settled \
        <= max_time + 0.049 + 1e-9
    ds = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc", bin_width_over_d=1.0)
    assert ds.attrs["steady"] == int(manifest["steady"])
    assert ds.attrs["steady_reason"] == manifest["verdict"]["reason"]
    return manifest, ts, flow_segments


@pytest.mark.liggghts
def test_flat_pile_is_arrested_at_the_first_decision(tmp_path):
    """theta = 0: nothing drives the pile along x, so it is at rest. The controller calls it
    steady and arrested (not flowing) at the first segment whose samples span two windows
    (2 x 0.098 s; the samples start one interval after settling, so after 5 segments of
    0.049 s), well before its 0.343 s (7 segments) limit, with |v_x| below
    v_floor = 0.01 sqrt(g d) = 0.01 x 0.242611 m/s = 0.00242611 m/s."""
    manifest, ts, flow_segments = run_to_limit(tmp_path, 0.0, max_time=0.343)
    assert manifest["steady"] is True and manifest["verdict"]["flowing"] is False
    assert manifest["verdict"]["reason"] == ("steady, arrested: |v_x| < v_floor = 0.00242611 "
                                             "m/s and not growing")
    assert len(flow_segments) == 5
    assert [s["phase"] for s in manifest["segments"]] == ["transient"] * 5 + ["average"]
    assert float(abs(ts.mean_vx[-20:]).max()) < 0.00242611


@pytest.mark.liggghts
def test_steep_flow_gives_up_at_the_time_limit(tmp_path):
    """theta = 45 deg, far above the angle of repose: the flow accelerates, so the controller
    runs to max_time (0.245 s, 5 segments), says 'not steady' and does not loop."""
    manifest, ts, flow_segments = run_to_limit(tmp_path, 45.0, max_time=0.245)
    assert manifest["steady"] is False
    assert len(flow_segments) == 5 and len(manifest["segments"]) == 5
    assert manifest["verdict"]["reason"].startswith("not steady at the time limit 0.245 s")
    assert float(ts.mean_vx[-1]) > float(ts.mean_vx[0])  # still accelerating


@pytest.mark.liggghts
def test_pile_at_rest_does_not_gain_energy(tmp_path):
    """theta = 0, Gamma = 0, the default dt (5e-5 s): after settling, the translational
    kinetic energy over 0.49 s (640 Hertz contact times at 1 m/s) only decays."""
    timing = Timing(settle_time=0.2, tilt_time=0.0, segment_time=0.098, max_time=0.49,
                    average_time=0.098)
    assert timing.dt == Timing().dt
    scene, run_dir, manifest, ts = run(tmp_path, "rest", theta_deg=0.0, timing=timing,
                                       controller=FixedController(transient_time=0.392))
    t_c = 0.77e-3
    t = ts.time.values - ts.time.values[0]
    ke = ts.kinetic_energy.values
    assert t[-1] > 500 * t_c
    rest = t > 0.15  # settled: compare the rest of the run with its start
    early, late = ke[rest & (t < 0.3)], ke[t > t[-1] - 0.1]
    assert late.max() <= early.max()
    slope = np.polyfit(t[rest], np.log(ke[rest]), 1)[0]
    assert slope < 0, f"kinetic energy grows at rest: d ln KE/dt = {slope:.3g} /s"
    potential = scene.n_particles * scene.material.mass * G * scene.d
    assert late.mean() < 1e-6 * potential


@pytest.mark.liggghts
def test_unstable_time_step_caught_at_run_time(tmp_path):
    """dt = 4e-4 s (above the Rayleigh time) with the override: the pile explodes, LIGGGHTS
    loses atoms, the job fails with a message naming the log, and nothing is published."""
    timing = Timing(**{**SHORT, "dt": 4e-4}, allow_unstable_dt=True)
    with pytest.raises(LiggghtsError, match=r"lost atoms .*unstable time step.*see "
                                            r".*/unstable/settle\.log"):
        run(tmp_path, "unstable", timing=timing)
    assert not (tmp_path / "unstable" / "manifest.json").exists()
    assert (tmp_path / "unstable" / "settle.log").exists()
    assert not (tmp_path / "unstable" / "settled.restart").exists()
