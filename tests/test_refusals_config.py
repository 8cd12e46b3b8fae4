"""What the config lets through, by class, each rule stated once and tested on several keys
(and, where the class is open-ended, on every key there is). Every refusal names the key, the
value and the allowed range, before Snakemake builds a single job.

* **the schema**: types, ranges of single keys and unknown keys.

* **finiteness**: every number anywhere in the config is finite, or it is refused naming its
  own key (not a key it breaks later).
* **ranges and cross-key consistency**: each knob has a range that keeps the run finite,
  checked against the others (segment vs period and steps, max_time vs two steady windows,
  dt lowering, bed spheres vs bead, dump volume, base and N).
* **names and regexes agree**: every accepted theta or gamma gives a name the wildcard
  constraints match.
* **rows**: ``rows`` and ``hstop.rows`` name grid ids and grid values only.
* **collisions**: distinct scenes with one name (one directory) are refused naming both rows.
* **YAML**: a duplicated key, a syntax error or a non-mapping top level is refused naming the
  file.
"""

from __future__ import annotations

import copy
import math
import re
import shutil
import subprocess
import sys

import pytest
from helpers import ROOT, resolve_config

from granflow.model import config as gconfig
from granflow.model import sweep


def _set(data, path, value):
    node = data
    for key in path[:-1]:
        if isinstance(key, int):
            node = node[key]
        else:
            node = node.setdefault(key, {})
    node[path[-1]] = value


def _numeric_leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _numeric_leaves(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _numeric_leaves(v, path + (i,))
    elif isinstance(node, (int, float)) and not isinstance(node, bool):
        yield path


def _key(path):
    return gconfig._key(iter(path))


# ---- the schema: refused before Snakemake builds a single job ---------------------------
@pytest.mark.parametrize("path, value, message", [
    (("grid", 0, "theta"), 90, r"'grid\[0\].theta' = 90: must be < 90"),
    (("grid", 0, "theta"), "steep", r"'grid\[0\].theta' = 'steep': must be of type number"),
    # a bad value inside 'rows' (a oneOf) is named by its own key
    (("rows",), {"g24a": {"gamma": [-0.5]}},
     r"config key 'rows.g24a.gamma\[0\]' = -0.5: must be >= 0"),
    (("vibration", "frequency"), -40.8, r"'vibration.frequency' = -40.8: must be > 0"),
    (("material", "d"), -0.006, r"'material.d' = -0.006: must be > 0"),
    (("grid", 0, "lambda_over_d"), -3, r"'grid\[0\].lambda_over_d' = -3: must be >= 1"),
    (("material", "restitution"), -0.2, r"'material.restitution' = -0.2: must be > 0"),
    (("material", "restitution"), 1.0001, r"'material.restitution' = 1.0001: must be <= 1"),
    (("grid", 0, "N"), [0], r"'grid\[0\].N\[0\]' = 0: must be >= 1"),
    (("box", "lx_over_d"), 0, r"'box.lx_over_d' = 0: must be > 0"),
    (("timing", "dt"), 0, r"'timing.dt' = 0: must be > 0"),
    (("timing", "dtt"), 1e-5, r"unknown key\(s\) \['dtt'\] in config key 'timing'"),
    (("grid", 0, "mu"), 0.4, r"unknown key\(s\) \['mu'\] in config key 'grid\[0\]'"),
    (("steady", "windows"), 1, r"unknown key\(s\) \['windows'\] in config key 'steady'"),
    (("timing", "allow_unstable_dt"), "yes",
     r"'timing.allow_unstable_dt' = 'yes': must be of type boolean"),
    # the ends of the ranges and the other schema keys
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
    (("rows",), {"g24a": {"N": [999]}}, r"'rows.g24a.N' = \[999\]: not in grid row g24a"),
    (("timing", "samples_per_period"), 0, r"'timing.samples_per_period' = 0: must be >= 1"),
])
def test_config_refused_with_key_value_range(user, path, value, message):
    bad = copy.deepcopy(user)
    _set(bad, path, value)
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config(bad)


# ---- finiteness ----------------------------------------------------------------------------
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("path", [
    ("material", "friction_pp"), ("material", "d"), ("material", "youngs_modulus"),
    ("timing", "settle_time"), ("timing", "segment_time"), ("timing", "launch_time"),
    ("timing", "average_time"), ("timing", "max_time"), ("steady", "window"),
    ("steady", "drift_tolerance"), ("profiles", "bin_width_over_d"),
    ("parallel", "neighbor_skin_over_d"), ("hstop", "probe_time"), ("hstop", "h_max_over_d"),
    ("box", "lx_over_d"), ("vibration", "frequency"), ("grid", 0, "theta"),
    ("grid", 0, "gamma", 0), ("hstop", "grid", 0, "theta", 1),
])
def test_non_finite_refused_naming_its_own_key(user, path, value):
    bad = copy.deepcopy(user)
    _set(bad, path, value)
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(bad)
    msg = str(exc.value)
    assert f"config key '{_key(path)}' = {value!r}: must be a finite number" in msg
    # the message blames that key only (material.d = inf once blamed timing.dt)
    assert msg.count("config key") == 1


def test_every_numeric_key_has_the_finiteness_rule(user):
    """The class test: every number the resolved default config holds (defaults included)
    refuses NaN naming itself; a key added later is covered without a new check."""
    full = resolve_config(user)
    paths = list(_numeric_leaves(full))
    assert len(paths) > 80
    for path in paths:
        bad = copy.deepcopy(full)
        _set(bad, path, math.nan)
        with pytest.raises(gconfig.ConfigError, match=re.escape(f"'{_key(path)}' = nan")):
            gconfig.validate(bad)


# ---- ranges and cross-key checks -----------------------------------------------------------
@pytest.mark.parametrize("overrides, message", [
    # segments that round to `run 0`: the loop never ended
    ({"timing": {"segment_time": 1.0e-12}},
     r"'timing.segment_time' = 1e-12: must be at least one vibration period "
     r"1/vibration.frequency = 0.0245 s"),
    ({"vibration": {"frequency": 1.0e-9}},
     r"'timing.segment_time' = 0.49: must be at least one vibration period "
     r"1/vibration.frequency = 1e\+09 s"),
    ({"timing": {"segment_time": 0.0245, "dt": 5e-3, "allow_unstable_dt": True}},
     r"'timing.segment_time' = 0.0245: must cover at least 10 time steps"),
    # bed generation hung on bed spheres far smaller than a bead
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 0.01, "theta": 24,
                "N": [62500], "gamma": [0]}], "rows": "all"},
     r"'grid\[0\].lambda_over_d' = 0.01: must be >= 1"),
    ({"hstop": {"grid": [{"id": "h", "lambda_over_d": 1.0e-6, "theta": [24], "gamma": [0]}],
                "rows": "all"}},
     r"'hstop.grid\[0\].lambda_over_d' = 1e-06: must be >= 1"),
    ({"convergence": {"lambda_over_d": 0.5}}, r"'convergence.lambda_over_d' = 0.5: must be >= 1"),
    # dt lowered 4000x and a dump every step
    ({"timing": {"samples_per_period": 1000000}},
     r"'timing.samples_per_period' = 1000000: lowers timing.dt from 0.0001 s to 2.45e-08 s"),
    # two steady windows must fit in max_time (the old smoke preset: 0.98 s < 2 x 0.5 s)
    ({"timing": {"max_time": 0.98}, "steady": {"window": 0.5}},
     r"'timing.max_time' = 0.98: must be at least two steady windows, 2 x steady.window = 1 s"),
    ({"steady": {"window": 3.5}}, r"'timing.max_time' = 5.0: must be at least two steady"),
    ({"hstop": {"probe_time": 0.5, "window": 0.5}},
     r"'hstop.probe_time' = 0.5: must be at least two windows"),
    ({"hstop": {"h_max_over_d": 1.0, "h_min_over_d": 1.5}},
     r"'hstop.h_max_over_d' = 1.0: must be > hstop.h_min_over_d = 1.5"),
    # a predicted dump volume above the limit is refused with the number
    ({"limits": {"max_dump_gb": 0.001}},
     r"dumps would hold about [0-9.]+ GB .* above limits.max_dump_gb = 0.001"),
    ({"timing": {"samples_per_period": 400}, "box": {"lx_over_d": 200, "ly_over_d": 200}},
     r"dumps would hold about [0-9.e+]+ GB"),
    ({"limits": {"max_dump_gb": 0.5}, "hstop": {"h_max_over_d": 300}},
     r"h_stop probe of flowrule: its dumps would hold about [0-9.]+ GB"),
    # a time step that makes a scene last for ever
    ({"timing": {"dt": 1.0e-9}},
     r"'timing.dt' = 1e-09: a scene would take about 7.4e\+09 time steps .* above "
     r"limits.max_steps = 1e\+08"),
    # bins finer than d/100 (a reduction asked for 134 GiB) and a skin that swamps the lists
    ({"profiles": {"bin_width_over_d": 1.0e-9}},
     r"'profiles.bin_width_over_d' = 1e-09: must be >= 0.01"),
    ({"convergence": {"bins_over_d": [0.5, 1.0e-6]}},
     r"'convergence.bins_over_d\[1\]' = 1e-06: must be >= 0.01"),
    ({"parallel": {"neighbor_skin_over_d": 1.0e6}},
     r"'parallel.neighbor_skin_over_d' = 1000000.0: must be <= 5"),
    # the convergence study's segments follow the same rule
    ({"convergence": {"short_time": 1.0e-6}},
     r"'convergence.short_time' = 1e-06: must be at least one vibration period"),
    ({"convergence": {"timing": {"segment_time": 0.001}}},
     r"'convergence.timing.segment_time' = 0.001: must be at least one vibration period"),
])
def test_ranges_and_cross_key_checks(user, overrides, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config(gconfig.deep_merge(user, overrides))


SHIPPED = sorted(p.stem for p in (ROOT / "config" / "presets").glob("*.yaml")) + [
    "tests/data/tiny_config.yaml", "tests/slurm/slurm_config.yaml"]


@pytest.mark.parametrize("shipped", SHIPPED)
def test_shipped_configs_pass_every_check(root, user, shipped):
    """Every preset (with the default config) and every test config is accepted, and each of
    its scenes passes the Scene checks: the refusals refuse nothing the repository ships (the
    old smoke preset had max_time < two steady windows). A refusal fails the test with its
    one-line message."""
    if shipped.endswith(".yaml"):
        cfg = gconfig.load(root / shipped, presets_dir=root / "config" / "presets")
    else:
        cfg = resolve_config({**user, "fidelity": shipped})
    points = sweep.points(cfg)
    assert points or sweep.hstop_cases(cfg), "a shipped config plans no scene and no chain"
    for point in points:
        sweep.scene(cfg, point)


# ---- names and regexes agree ---------------------------------------------------------------
@pytest.mark.parametrize("theta, gamma", [
    (24, 1.0e-5), (-0.0, 0), (0, 1.0e-300), (89.99999, 4.26), (24.5, 64.25), (1.0e-5, 0.021),
])
def test_every_accepted_value_gives_a_name_the_wildcards_match(root, user, theta, gamma):
    grid = [{"id": "x", "regime": "vibration", "lambda_over_d": 3, "theta": theta,
             "N": [62500], "gamma": [gamma]}]
    cfg = resolve_config({**user, "grid": grid, "rows": "all"})
    smk = (root / "workflow" / "rules" / "common.smk").read_text()
    assert "_N = sweep.NUMBER_RE" in smk and "theta=_N" in smk and "gamma=_N" in smk
    for p in sweep.points(cfg):
        for key in ("theta", "gamma"):
            assert re.fullmatch(sweep.NUMBER_RE, p.wildcards[key]), p.wildcards
        assert re.fullmatch(r"[0-9]+\.[0-9][0-9][0-9]", p.wildcards["dl"])
    hs = {"grid": [{"id": "h", "lambda_over_d": 3, "theta": [theta], "gamma": [gamma]}],
          "rows": "all"}
    cfg = resolve_config({**user, "hstop": hs})
    for c in sweep.hstop_cases(cfg):
        assert all(re.fullmatch(sweep.NUMBER_RE, c.wildcards[k]) for k in ("theta", "gamma"))
    assert "-" not in sweep.fmt(-0.0)


# ---- rows ----------------------------------------------------------------------------------
@pytest.mark.parametrize("rows, message", [
    ({"flowrul": {}}, r"'hstop.rows.flowrul': no hstop.grid row with that id; allowed: "
                      r"\['flowrule', 'gammac', 'phase10d'\]"),
    ({"flowrule": {"theta": [2.8]}}, r"'hstop.rows.flowrule.theta' = \[2.8\]: not in "
                                     r"hstop.grid row flowrule"),
    ({"gammac": {"gamma": [0.5]}}, r"'hstop.rows.gammac.gamma' = \[0.5\]: not in"),
])
def test_hstop_rows_refused_as_the_grid_rows_are(user, rows, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config(gconfig.deep_merge(user, {"hstop": {"rows": rows}}))
    with pytest.raises(gconfig.ConfigError, match=r"'rows.nope': no grid row with that id"):
        resolve_config({**user, "rows": {"nope": {}}})


# ---- collisions ----------------------------------------------------------------------------
def _row(id_, **kw):
    return {"id": id_, "regime": "gravity", "lambda_over_d": 3, "theta": 24, "N": [62500],
            "gamma": [0], **kw}


@pytest.mark.parametrize("grid, boxes", [
    ([_row("a"), _row("b", regime="vibration")], {}),                    # another regime
    ([_row("a"), _row("b")], {"b": {"ly_over_d": 20}}),                  # N on another base
    ([_row("a"), _row("b", theta=24.0000001)], {}),                      # 6 digits
    ([_row("a"), _row("b", lambda_over_d=3.0004)], {}),                  # dl to 3 digits
])
def test_distinct_scenes_with_one_name_refused_naming_both_rows(user, grid, boxes):
    with pytest.raises(gconfig.ConfigError,
                       match=r"rows 'a' and 'b' give distinct scenes with the same name "
                             r"theta~24/N~\d+/gamma~0/dl~0.333"):
        resolve_config({**user, "grid": grid, "rows": "all", "boxes": boxes})


def test_the_same_scene_twice_is_one_scene(user):
    cfg = resolve_config({**user, "grid": [_row("a"), _row("b")], "rows": "all"})
    assert len(sweep.points(cfg)) == 1


def test_hstop_cases_with_one_name_refused(user):
    hs = {"grid": [{"id": "a", "lambda_over_d": 3, "theta": [24], "gamma": [0]},
                   {"id": "b", "lambda_over_d": 3.0004, "theta": [24], "gamma": [0]}],
          "rows": "all"}
    with pytest.raises(gconfig.ConfigError, match=r"'hstop.grid' rows 'a' and 'b' give "
                                                  r"distinct scenes with the same name"):
        resolve_config({**user, "hstop": hs})


# ---- YAML ----------------------------------------------------------------------------------
@pytest.mark.parametrize("text, message", [
    ("fidelity: smoke\ntiming: {dt: 1.0e-4}\nseed: 2\ntiming: {max_time: 9}\n",
     r"line 4: key 'timing' is given twice \(first at line 2\)"),
    ("material:\n  d: 0.006\n  d: 0.004\n", r"line 3: key 'd' is given twice"),
    ("fidelity: smoke\ntiming: {dt: 1.0e-4\n", r"cfg.yaml line \d+: "),
    ("- fidelity: smoke\n", r"the top level must be a mapping of keys, not a list"),
    ("just text\n", r"the top level must be a mapping of keys, not a str"),
])
def test_yaml_refused_naming_the_file(tmp_path, root, text, message):
    path = tmp_path / "cfg.yaml"
    path.write_text(text)
    with pytest.raises(gconfig.ConfigError, match=re.escape(str(path)) + ".*" + message
                       if not message.startswith("cfg") else message):
        gconfig.load(path, presets_dir=root / "config" / "presets")


# ---- the same rules in the workflow (Snakemake dry runs on the tiny config) ----------------
@pytest.mark.parametrize("edit, ok, text", [
    # an accepted tiny Gamma plans its jobs (it was a MissingInputException)
    ("grid:\n  - {id: t, regime: vibration, lambda_over_d: 3, theta: 20, N: [12500], "
     "gamma: [1.0e-5]}\n", True, "gamma~1e-05"),
    ("timing: {dt: 1.0e-4, max_time: 0.196}\n", False, "key 'timing' is given twice"),
    ("seed: .nan\n", False, "config key 'seed' = nan: must be a finite number"),
    # it passed the schema, and the DAG build died with a PeriodicWildcardError
    ("seeds: [99999999999999999999]\n", False,
     "config key 'seeds[0]' = 99999999999999999999: must be <= 2147483647"),
    # a study of one's own wrote into the reproduction's results/
    ("study: reproduction\n", False, "config key 'study' = 'reproduction': not allowed"),
])
def test_workflow_applies_the_rules(root, tmp_path, edit, ok, text):
    (tmp_path / "config").mkdir()
    base = (root / "tests" / "data" / "tiny_config.yaml").read_text()
    if edit.startswith("grid:"):
        base = base.split("grid:")[0] + edit + "rows: all\nhstop: {rows: all}\n"
    else:
        base += edit
    (tmp_path / "config" / "config.yaml").write_text(base)
    shutil.copytree(root / "config" / "presets", tmp_path / "config" / "presets")
    out = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"),
                          "-d", str(tmp_path), "-n", "--cores", "1"],
                         capture_output=True, text=True, timeout=300)
    assert (out.returncode == 0) == ok, out.stderr[-2000:]
    assert text in out.stdout + out.stderr


# ---- a refusal naming a value the user did not write says where it came from -------------
def test_a_refusal_naming_a_default_says_it_is_a_default(user):
    """At the smoke preset a phase section with angles but no h_over_d was refused naming
    ``phase.h_over_d = 10``, a default the user never wrote, and the preset's range."""
    bad = {**user, "fidelity": "smoke", "phase": {"protocols": {"rest": [15.0]}}}
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(bad)
    text = str(exc.value)
    assert "config key 'phase.h_over_d' = 10: must be inside the h_stop probe range" in text
    assert ("(not written in the config: phase.h_over_d = [10] is its default; "
            "hstop.h_min_over_d = 1.5 is the smoke preset's; hstop.h_max_over_d = 8 is the "
            "smoke preset's)") in text
    written = {**bad, "phase": {**bad["phase"], "h_over_d": [10]}}
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(written)
    assert "phase.h_over_d = [10] is its default" not in str(exc.value)
    assert "hstop.h_max_over_d = 8 is the smoke preset's" in str(exc.value)


def test_a_refusal_naming_only_written_keys_is_unchanged(user):
    bad = {**user, "timing": {"dt": 1.0e-4, "max_time": 0.4}, "steady": {"window": 0.5}}
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(bad)
    assert str(exc.value).endswith("or no run can ever be called steady")


def test_name_unwritten_reads_dotted_and_quoted_keys():
    said = gconfig.name_unwritten(
        "invalid configuration:\n  config key 'seeds[0]' = 2: below steady.window = 0.5 s",
        {"seeds": ([2], "the quick preset's"), "steady.window": (0.5, "its default")})
    assert said.split("\n")[0] == "invalid configuration:"
    assert said.endswith("(not written in the config: seeds = [2] is the quick preset's; "
                         "steady.window = 0.5 is its default)")
