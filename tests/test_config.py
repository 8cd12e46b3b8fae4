"""The config is validated before anything runs; errors name key, value and range."""

import copy

import pytest
import yaml

from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.model.material import SceneError


@pytest.fixture
def user(root):
    return yaml.safe_load((root / "config" / "config.yaml").read_text())


def resolve(root, user):
    return gconfig.resolve(user, root / "config" / "presets")


def test_default_config_resolves_with_defaults(root, user):
    cfg = resolve(root, user)
    assert cfg["fidelity"] == "quick"
    assert cfg["steady"]["uniformity_tolerance"] == 0.05  # filled from the schema
    pts = sweep.points(cfg)
    assert pts and all(sweep.scene(cfg, p) for p in pts)


def test_preset_knob_overridden_by_user(root, user):
    preset = yaml.safe_load((root / "config" / "presets" / "quick.yaml").read_text())
    user["timing"] = {"dt": 2e-5}
    cfg = resolve(root, user)
    assert cfg["timing"]["dt"] == 2e-5
    assert cfg["timing"]["max_time"] == preset["timing"]["max_time"]  # the rest stays


def _set(data, path, value):
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


@pytest.mark.parametrize("path, value, message", [
    (("grid", 0, "theta"), 95, r"'grid\[0\].theta' = 95: must be < 90"),
    (("grid", 0, "theta"), -3, r"'grid\[0\].theta' = -3: must be >= 0"),
    (("grid", 0, "gamma"), [-1], r"'grid\[0\].gamma\[0\]' = -1: must be >= 0"),
    (("vibration", "frequency"), 0, r"'vibration.frequency' = 0: must be > 0"),
    (("material", "d"), 0, r"'material.d' = 0: must be > 0"),
    (("material", "restitution"), 1.5, r"'material.restitution' = 1.5: must be <= 1"),
    (("material", "restitution"), 0, r"'material.restitution' = 0: must be > 0"),
    (("grid", 0, "lambda_over_d"), 0, r"'grid\[0\].lambda_over_d' = 0: must be >= 1"),
    (("material", "youngs_modulus"), 1e5, r"'material.youngs_modulus' = 100000.0: must be >= 5"),
    (("fidelity",), "fast", r"'fidelity' = 'fast'"),
    (("material", "colour"), "red", r"unknown key\(s\) \['colour'\] in config key 'material'"),
    (("speed",), 3, r"unknown key\(s\) \['speed'\] in the config"),
    (("grid", 0, "regime"), "chaos", r"'grid\[0\].regime' = 'chaos': allowed values"),
    (("seed",), 0, r"'seed' = 0: must be >= 1"),
    (("bed", "coverage"), 0.8, r"'bed.coverage' = 0.8: must be <= 0.5"),
    (("rows",), {"nope": {}}, r"'rows.nope': no grid row with that id"),
    (("rows",), {"g24a": {"N": [999]}}, r"'rows.g24a.N' = \[999\]: not in grid row g24a"),
    (("timing", "samples_per_period"), 0, r"'timing.samples_per_period' = 0: must be >= 1"),
])
def test_bad_config_refused(root, user, path, value, message):
    bad = copy.deepcopy(user)
    if path[0] == "timing":
        bad["timing"] = {"dt": 5e-5}
    _set(bad, path, value)
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve(root, bad)


@pytest.mark.parametrize("overrides, message", [
    ({"timing": {"dt": 3e-4}}, r"timing.dt = 0.0003 is not allowed: dt <= 0.3 x Rayleigh"),
    ({"box": {"lx_over_d": 4, "ly_over_d": 10}}, r"box.lx_over_d = 4 .*narrower than 2"),
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24,
                "N": [100], "gamma": [0]}], "rows": "all"}, r"N = 5 .*one layer"),
])
def test_bad_scene_refused_before_running(root, user, overrides, message):
    cfg = resolve(root, gconfig.deep_merge(user, overrides))
    with pytest.raises(SceneError, match=message):
        for p in sweep.points(cfg):
            sweep.scene(cfg, p)


def test_scene_names_say_their_parameters(root, user):
    cfg = resolve(root, user)
    names = [p.name for p in sweep.points(cfg)]
    assert "theta~24/N~625/gamma~0/dl~0.333" in names
    assert len(names) == len(set(names))


def test_row_box_override_scales_n_with_its_area(root, user):
    user["boxes"] = {"v20": {"ly_over_d": 40}}
    cfg = resolve(root, user)
    v20 = [p for p in sweep.points(cfg) if p.row == "v20"]
    other = [p for p in sweep.points(cfg) if p.row == "g24a"]
    assert v20 and all(p.n == round(p.n_paper * 400 / 2000) for p in v20)
    assert sweep.scene(cfg, v20[0]).box.ly_over_d == 40
    assert sweep.scene(cfg, other[0]).box.ly_over_d == 10
    user["boxes"] = {"nope": {"ly_over_d": 40}}
    with pytest.raises(gconfig.ConfigError, match="'boxes.nope': no grid row"):
        resolve(root, user)
