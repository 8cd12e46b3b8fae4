"""A scene that cannot run is refused before LIGGGHTS starts; a time step is lowered, and said so.

Each refusal names the key, the value and the allowed range in its message. The cases go
through the typed ``Scene`` (``granflow.model.scene``), built directly or from a config by
``granflow.model.sweep.scene`` (the checks that need more than one key: N against the base,
the base against lambda, dt against the Rayleigh and Hertz times). A time step that does not
divide the vibration period is lowered and *reported*: logged by ``simulate`` and recorded in
the manifest. The config schema's own refusals are in test_refusals_config.py, the command
line's in test_refusals_cli.py.
"""

import pytest
from helpers import fake_liggghts, resolve_config, tiny_scene

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.model.material import Material, SceneError
from granflow.model.scene import Bed, Box, Timing, Vibration
from granflow.run import simulate as gsim


# ---- the scene: physical checks that need more than one key ---------------------------
def _config_scenes(user, overrides):
    cfg = resolve_config(gconfig.deep_merge(user, overrides))
    return [sweep.scene(cfg, p) for p in sweep.points(cfg)]


@pytest.mark.parametrize("overrides, message", [
    # 10d x 10d base: one layer is 100 beads; Table 2's N = 1000 scales to 50
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24,
                "N": [1000], "gamma": [0]}], "rows": "all"},
     r"n_beads = 50 is not allowed: n_beads >= 100 \(one layer of beads on the 10d x 10d base\)"),
    # lambda = 6d needs a base of at least 12d
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 6, "theta": 24,
                "N": [62500], "gamma": [0]}], "rows": "all"},
     r"box.lx_over_d = 10 is not allowed: >= 2 lambda/d = 12 \(a base narrower than 2 lambda"),
    ({"timing": {"dt": 2e-4}},
     r"timing.dt = 0.0002 is not allowed: dt <= 0.3 x Rayleigh time = 0.000113 s"),
    # below the Rayleigh limit but a collision would be resolved by fewer than 1/0.05 steps
    ({"timing": {"dt": 5e-5, "max_dt_collision_fraction": 0.05}},
     r"timing.dt = 5e-05 is not allowed: dt <= 0.05 x Hertz contact time at 1 m/s = "
     r"3.8\de-05 s \(collisions unresolved above; set timing.allow_unstable_dt: true"),
    # a base narrower than a bead, or one that holds N = 0 beads: refused before LIGGGHTS
    ({"box": {"lx_over_d": 0.5, "ly_over_d": 0.5}},
     r"box.lx_over_d = 0.5 is not allowed: >= 2 lambda/d"),
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 1, "theta": 24, "N": [1],
                "gamma": [0]}], "rows": "all"},
     r"n_beads = 0 is not allowed: n_beads >= 100"),
    ({"timing": {"dt": 3e-4}}, r"timing.dt = 0.0003 is not allowed: dt <= 0.3 x Rayleigh"),
    ({"box": {"lx_over_d": 4, "ly_over_d": 10}}, r"box.lx_over_d = 4 .*narrower than 2"),
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24,
                "N": [100], "gamma": [0]}], "rows": "all"}, r"n_beads = 5 .*one layer"),
    # a whole number of bed spheres above RSA's jamming on a small base (test_bed.py)
    ({"box": {"lx_over_d": 8, "ly_over_d": 8}, "bed": {"coverage": 0.5}},
     r"bed.coverage = 0.5 is not allowed: .* 8d x 8d base covers at most 0.547 .*\(5 spheres "
     r"of diameter 3d would cover 0.552"),
])
def test_scene_refused_from_config(user, overrides, message):
    with pytest.raises(SceneError, match=message):
        _config_scenes(user, overrides)
    with pytest.raises(ValueError, match="^scene theta~.*: " + message):  # while planning
        sweep.check_scenes(resolve_config(gconfig.deep_merge(user, overrides)))


@pytest.mark.parametrize("make, message", [
    (lambda: tiny_scene(theta_deg=90), r"theta = 90 is not allowed: 0 <= theta < 90 deg"),
    (lambda: Vibration(gamma=-0.001), r"vibration.gamma = -0.001 is not allowed: Gamma >= 0"),
    (lambda: Vibration(frequency=-1), r"vibration.frequency = -1 is not allowed: f > 0 Hz"),
    (lambda: Material(d=-0.006), r"material.d = -0.006 is not allowed: d > 0 m"),
    (lambda: Bed(lambda_over_d=-3), r"bed.lambda_over_d = -3 is not allowed: lambda/d > 0"),
    (lambda: Material(restitution=-0.5), r"material.restitution = -0.5 .*0 < e <= 1"),
    # a pile thinner than one layer of beads on the base (8 x 8 = 64, 10 x 10 = 100)
    (lambda: tiny_scene(n_particles=63),
     r"n_beads = 63 is not allowed: n_beads >= 64 \(one layer of beads on the 8d x 8d base\)"),
    (lambda: tiny_scene(n_particles=1), r"n_beads = 1 is not allowed: n_beads >= 64 \(one layer"),
    (lambda: tiny_scene(n_particles=99, box=Box(10, 10)),
     r"n_beads = 99 is not allowed: n_beads >= 100 \(one layer of beads on the 10d x 10d base\)"),
    # a non-integer base: one layer counts whole bead columns (8 x 8 on 8.9d x 8.9d)
    (lambda: tiny_scene(box=Box(8.9, 8.9), n_particles=63), r"n_beads = 63 .*n_beads >= 64"),
    (lambda: tiny_scene(box=Box(5.99, 8)), r"box.lx_over_d = 5.99 .*>= 2 lambda/d = 6"),
    (lambda: tiny_scene(timing=Timing(dt=4e-4)), r"timing.dt = 0.0004 .*Rayleigh time"),
    (lambda: tiny_scene(timing=Timing(dt=5e-5, max_dt_collision_fraction=0.05)),
     r"timing.dt = 5e-05 .*Hertz contact time"),
    (lambda: Timing(dt=0), r"timing.dt = 0 is not allowed: dt > 0 s"),
    (lambda: Timing(segment_time=0), r"timing.segment_time = 0 is not allowed: > 0 s"),
    (lambda: tiny_scene(mpi_ranks=0), r"mpi_ranks = 0 is not allowed: >= 1"),
    (lambda: tiny_scene(theta_deg=95), r"theta = 95 .*0 <= theta < 90"),
    (lambda: tiny_scene(theta_deg=-1), r"theta = -1 "),
    (lambda: Vibration(gamma=-1), r"vibration.gamma = -1 .*Gamma >= 0"),
    (lambda: Vibration(frequency=0), r"vibration.frequency = 0 .*f > 0"),
    (lambda: Material(d=0), r"material.d = 0 .*d > 0"),
    (lambda: Material(restitution=0), r"material.restitution = 0 .*0 < e <= 1"),
    (lambda: Material(restitution=1.2), r"material.restitution = 1.2"),
    (lambda: Bed(lambda_over_d=0), r"bed.lambda_over_d = 0 .*lambda/d > 0"),
    (lambda: tiny_scene(n_particles=10), r"n_beads = 10 .*n_beads >= 64 \(one layer"),
    (lambda: tiny_scene(box=Box(5, 8)), r"box.lx_over_d = 5 .*>= 2 lambda/d = 6"),
    (lambda: tiny_scene(box=Box(8, 4)), r"box.ly_over_d = 4 .*narrower than 2 lambda"),
    (lambda: Material(youngs_modulus=1e6), r"material.youngs_modulus = 1000000.0 .*5e6"),
    (lambda: Material(poisson_ratio=0.5), r"material.poisson_ratio = 0.5"),
    # between 0.3 and 1 Rayleigh time (dt = 4e-4 above is beyond the Rayleigh time itself)
    (lambda: tiny_scene(timing=Timing(dt=2e-4)), r"timing.dt = 0.0002 .*Rayleigh time"),
])
def test_scene_refused_with_key_value_range(make, message):
    with pytest.raises(SceneError, match=message):
        make()


def test_edges_are_accepted():
    """The closed ends of each range are allowed: theta = 0, Gamma = 0, e = 1, N = 1 layer,
    a base of exactly 2 lambda, and an unstable dt with the explicit override."""
    tiny_scene(theta_deg=0.0, vibration=Vibration(gamma=0.0))
    tiny_scene(material=Material(restitution=1.0))
    tiny_scene(n_particles=64)
    tiny_scene(box=Box(6, 6), n_particles=36)
    for dt in (2e-4, 4e-4):
        s = tiny_scene(timing=Timing(dt=dt, allow_unstable_dt=True))
        assert s.dt <= dt


# ---- a time step that does not divide the period: lowered, and said so ----------------
def _no_verification(monkeypatch):
    """The fake LIGGGHTS writes empty outputs: skip their verification (granflow.engine.verify)."""
    monkeypatch.setattr(gsim, "_verify_segment", lambda *args, **kwargs: None)
    monkeypatch.setattr(gsim.verify, "check_restart_readable", lambda *args, **kwargs: 0)


def test_adjusted_dt_is_logged_and_recorded(tmp_path, monkeypatch):
    monkeypatch.setattr(gsim.liggghts_run, "run", fake_liggghts)
    monkeypatch.setattr(gsim.liggghts_run, "version", lambda: "fake")
    _no_verification(monkeypatch)
    scene = tiny_scene(timing=Timing(dt=7.3e-5, settle_time=0.05, tilt_time=0.0,
                                     segment_time=0.0245, max_time=0.049,
                                     average_time=0.0245))
    assert scene.steps_per_period == 336 and scene.dt < 7.3e-5
    lines = []
    manifest = gsim.simulate(scene, tmp_path / "run", scene_name="dt",
                             controller=gsim.FixedController(transient_time=0.0245),
                             log=lines.append)
    text = "\n".join(lines)
    assert ("time step lowered from the requested 7.3e-05 s to 7.29167e-05 s so that the "
            "vibration period 0.0245 s is exactly 336 steps") in text
    assert manifest["dt_requested"] == 7.3e-5
    assert manifest["dt"] == pytest.approx(0.0245 / 336, rel=1e-12)


def test_exact_dt_is_not_reported(tmp_path, monkeypatch):
    monkeypatch.setattr(gsim.liggghts_run, "run", fake_liggghts)
    monkeypatch.setattr(gsim.liggghts_run, "version", lambda: "fake")
    _no_verification(monkeypatch)
    scene = tiny_scene(timing=Timing(dt=0.0245 / 400, settle_time=0.05, tilt_time=0.0,
                                     segment_time=0.0245, max_time=0.0245,
                                     average_time=0.0245))
    lines = []
    gsim.simulate(scene, tmp_path / "run", controller=gsim.FixedController(0.0245),
                  log=lines.append)
    assert not any("time step lowered" in line for line in lines)
