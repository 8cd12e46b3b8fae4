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


# ---- a key written with the value it has when left out changes nothing (issue 37) ---------
def _unwritten_keys(resolved, written, node, path=()):
    """The keys of ``resolved`` that ``written`` (the user's config) leaves out, as paths: a
    record's keys one by one (and the record whole), anything else (a list, a mapping of
    ids, a value) whole."""
    from granflow.core import schema as core_schema

    for key, value in resolved.items():
        child = core_schema._child(node, key)
        here = path + (key,)
        mine = written.get(key, {}) if isinstance(written, dict) else None
        if not isinstance(written, dict) or key not in written:
            yield here
        if isinstance(value, dict) and child.get("properties") and isinstance(mine, dict):
            yield from _unwritten_keys(value, mine, child, here)


def _write(config, path, value):
    node = config
    for key in path[:-1]:
        node = node.setdefault(key, {})
    node[path[-1]] = value


#: keys whose written value means more than the value they have when left out, and why
WRITTEN_MEANS_MORE = {
    # schema: "given without seeds, the run's only seed" (quick's seeds are [1, 2, 3])
    ("seed",): "a seed written is the run's only one",
}


@pytest.mark.parametrize("config", ["config/config.yaml", "tests/data/tiny_config.yaml"])
def test_every_key_written_with_the_value_it_has_when_left_out_changes_nothing(root, config):
    """The class test: every key a config leaves out (the preset's, the schema's default,
    what a grid of one's own gets), written out with the value it resolves to, gives the
    same resolved config -- so the same run names and recorded params, nothing rerun. And a
    key with no default whose absence means a value (``absent`` in the schema:
    ``bed.coverage_reading: area``) is the same written out."""
    from granflow.core import schema as core_schema

    user = yaml.safe_load((root / config).read_text())
    full = resolve(root, user)
    checked = 0
    for path in _unwritten_keys(full, user, core_schema.schema()):
        if path in WRITTEN_MEANS_MORE:
            continue
        value = full
        for key in path:
            value = value[key]
        written = yaml.safe_load(yaml.safe_dump(user))
        _write(written, path, value)
        assert resolve(root, written) == full, path
        checked += 1
    assert checked > 100
    for path, node in [(("bed", "coverage_reading"), core_schema.node("bed.coverage_reading"))]:
        written = yaml.safe_load(yaml.safe_dump(user))
        _write(written, path, node[core_schema.ABSENT])
        assert resolve(root, written) == full, path
    runs = [r.name for r in sweep.scene_runs(full)]
    assert runs and runs == [r.name for r in sweep.scene_runs(resolve(root, written))]


def test_every_absent_value_is_allowed_and_the_model_reads_it(root, user):
    """A key marked ``absent: V`` has no default and V among its allowed values; the scene
    reads V where it is left out."""
    from granflow.core import schema as core_schema

    marked = [(p, n) for p, n in _schema_nodes(core_schema.schema()) if core_schema.ABSENT in n]
    assert [p for p, _ in marked] == ["bed.coverage_reading"]
    for _, node in marked:
        assert "default" not in node and node[core_schema.ABSENT] in node["enum"]
    cfg = resolve(root, user)
    assert "coverage_reading" not in cfg["bed"]
    assert sweep.scene(cfg, sweep.points(cfg)[0]).bed.coverage_reading == "area"


def _schema_nodes(node, path=""):
    for key, sub in node.get("properties", {}).items():
        here = f"{path}.{key}" if path else key
        yield here, sub
        yield from _schema_nodes(sub, here)
