"""The config resolves against the presets into scenes with named parameters. Its refusals
(key, value and range) are in test_refusals_config.py and test_refusals_scene.py."""

import pytest
import yaml

from granflow.model import config as gconfig
from granflow.model import sweep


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


def test_scene_names_say_their_parameters(root, user):
    cfg = resolve(root, user)
    names = [p.name for p in sweep.points(cfg)]
    assert "theta~24/N~12500/gamma~0/dl~0.333" in names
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
