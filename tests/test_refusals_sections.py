"""Every section of the config goes through the one schema and the one cross-key checker.

* **every section, present and future**: the tests walk the schema itself -- every record
  (a mapping of named keys) refuses a typo key naming it and its section, and a partial
  record resolves to the same values as none (its other keys keep their defaults); every
  ``id`` refuses what would step out of its directory. A section added later is covered
  without a new test.
* **the study sections**: ``ablation`` and ``convergence`` are checked like ``rows`` and
  ``hstop``: rows that exist, bisection heights in order, variant ids unique and path-safe.
* **what the run can never satisfy**: a steady window with too few samples, a Gamma whose
  amplitude is absurd, a row selection with no scene, dumps (contacts included) above the
  disk limit.
* **the file itself**: an alias bomb and a non-UTF-8 file are refused naming the file, before
  anything walks their values.
"""

from __future__ import annotations

import copy
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import pytest
from helpers import ROOT, resolve_config

from granflow.core import schema as core_schema
from granflow.model import config as gconfig


def _records(node, path=()):
    """(path, node) of every record reachable from the top through ``properties``."""
    if gconfig._is_record(node) and path:
        yield path, node
    for key, sub in node.get("properties", {}).items():
        yield from _records(sub, path + (key,))


def _objects(node, path=()):
    """(path, node) of every schema node with ``properties``, through items and maps too."""
    if not isinstance(node, dict):
        return
    if node.get("properties"):
        yield path, node
    for key, sub in node.get("properties", {}).items():
        yield from _objects(sub, path + (key,))
    for word in ("items", "additionalProperties"):
        if isinstance(node.get(word), dict):
            yield from _objects(node[word], path + (f"<{word}>",))
    for word in ("oneOf", "anyOf"):
        for sub in node.get(word, []):
            yield from _objects(sub, path)


def _nested(path, value):
    out = value
    for key in reversed(path):
        out = {key: out}
    return out


def _at(data, path):
    for key in path:
        data = data[key]
    return data


def _without(data, path):
    data = copy.deepcopy(data)
    node = data
    for key in path[:-1]:
        if key not in node:
            return data
        node = node[key]
    node.pop(path[-1], None)
    return data


RECORDS = list(_records(core_schema.schema()))


def test_the_walk_finds_the_sections():
    paths = {".".join(p) for p, _ in RECORDS}
    assert {"material", "timing", "convergence.timing", "convergence.hstop",
            "ablation.flowrule", "ablation", "convergence"} <= paths


@pytest.mark.parametrize("path", [p for p, _ in RECORDS], ids=lambda p: ".".join(p))
def test_every_record_refuses_a_typo_key(user, path):
    cfg = gconfig.deep_merge(user, _nested(path, {"zz_typo": 1}))
    with pytest.raises(gconfig.ConfigError) as err:
        resolve_config(cfg)
    assert f"unknown key(s) ['zz_typo'] in config key '{'.'.join(path)}'" in str(err.value)


def _expected_default(path, key, node, preset):
    """What a key left out of its record resolves to: the preset's value, else the record's
    default, else the key's own."""
    try:
        return _at(preset, path)[key]
    except (KeyError, TypeError):
        pass
    if isinstance(node.get("default"), dict) and key in node["default"]:
        return node["default"][key]
    return node["properties"][key]["default"]


@pytest.mark.parametrize("path, node", RECORDS, ids=[".".join(p) for p, _ in RECORDS])
def test_every_partial_record_keeps_the_defaults_of_the_keys_it_leaves_out(user, path, node):
    preset = gconfig.read_yaml(ROOT / "config" / "presets" / f"{user['fidelity']}.yaml")
    try:
        given = dict(_at(user, path))
    except KeyError:
        given = {}
    record_default = node.get("default") if isinstance(node.get("default"), dict) else {}
    keys = [k for k, sub in node["properties"].items() if "default" in sub or k in
            record_default or k in (_at(preset, path) if _has(preset, path) else {})]
    checked = 0
    for key in keys:
        others = [k for k in keys if k != key]
        section = {k: v for k, v in given.items() if k != key}
        if not section and others:  # partial, not absent: one other key, at its default
            other = others[0]
            section = {other: _expected_default(path, other, node, preset)}
        cfg = _without(user, path)
        cfg = gconfig.deep_merge(cfg, _nested(path, section)) if section else cfg
        try:
            resolved = resolve_config(cfg)
        except gconfig.ConfigError:
            if key in given:  # a key the config needs as the user wrote it (hstop.grid)
                continue
            raise
        assert _at(resolved, path)[key] == _expected_default(path, key, node, preset), key
        checked += 1
    assert checked, f"no key of {'.'.join(path)} was checked"


def _has(data, path):
    try:
        _at(data, path)
        return True
    except (KeyError, TypeError):
        return False


OBJECTS = list(_objects(core_schema.schema()))


@pytest.mark.parametrize("path, node", OBJECTS, ids=[".".join(p) or "top" for p, _ in OBJECTS])
def test_every_mapping_of_named_keys_forbids_other_keys(path, node):
    assert node.get("additionalProperties") is False, ".".join(path)


def _ids(node, path=()):
    if not isinstance(node, dict):
        return
    if "id" in node.get("properties", {}):
        yield path, node["properties"]["id"]
    for key, sub in node.get("properties", {}).items():
        yield from _ids(sub, path + (key,))
    for word in ("items", "additionalProperties"):
        if isinstance(node.get(word), dict):
            yield from _ids(node[word], path + (word,))


IDS = list(_ids(core_schema.schema()))


@pytest.mark.parametrize("path, node", IDS, ids=[".".join(p) for p, _ in IDS])
@pytest.mark.parametrize("bad", ["..", ".", "a/b", "", "../x", "/abs"])
def test_every_id_is_a_safe_directory_name(path, node, bad):
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, node)


def test_the_ids_the_configs_use_stay_allowed():
    for path, node in IDS:
        for good in ("v20", "g24a", "dt_5e-5", "coverage_0.35") if "ablation" in path \
                else ("v20", "flowrule"):
            jsonschema.validate(good, node)


# ---- the study sections, as the issue found them ----------------------------------------
def test_an_ablation_variant_id_dot_dot_is_refused(user):
    cfg = {**user, "ablation": {"variants": [{"id": "..", "dt": 5.0e-5}]}}
    with pytest.raises(gconfig.ConfigError, match=r"'ablation.variants\[0\].id' = '\.\.'"):
        resolve_config(cfg)


@pytest.mark.parametrize("variants, message", [
    ([{"id": "default", "dt": 5.0e-5}], r"'ablation.variants\[0\].id' = 'default'"),
    ([{"id": "a", "dt": 5.0e-5}, {"id": "a", "floor": "still"}],
     r"'ablation.variants\[0\].id' = 'a': ids must be unique"),
    ([{"id": "a"}], r"'ablation.variants\[0\]' \('a'\): sets no knob"),
])
def test_ablation_variants_unique_with_a_knob(user, variants, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config({**user, "ablation": {"variants": variants}})


@pytest.mark.parametrize("ablation, message", [
    ({"rows": {"v2O": {"N": [62500]}}},
     r"config key 'ablation.rows.v2O': no grid row with that id; allowed: \['g21a', .*'v20'"),
    ({"rows": {"v20": {"gamma": [9.9]}}},
     r"config key 'ablation.rows.v20.gamma' = \[9.9\]: not in grid row v20"),
    ({"gravity_rows": {"g24": {}}}, r"config key 'ablation.gravity_rows.g24': no grid row"),
    ({"flowrule": {"row": "flowrul"}},
     r"config key 'ablation.flowrule.row' = 'flowrul': no hstop.grid row with that id"),
    ({"flowrule": {"theta": [27]}},
     r"config key 'ablation.flowrule.theta' = \[27\]: not in hstop.grid row flowrule"),
    ({"rows": {"v20": {"N": [62500], "colour": 1}}}, r"unknown key\(s\) \['colour'\]"),
])
def test_ablation_rows_name_existing_rows(user, ablation, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config({**user, "ablation": ablation})


def test_a_partial_convergence_timing_and_hstop_merge_with_their_defaults(user):
    cfg = resolve_config({**user, "convergence": {"timing": {"average_time": 0.5},
                                                  "hstop": {"theta": 24}}})
    timing = cfg["convergence"]["timing"]
    assert timing["average_time"] == 0.5 and timing["settle_time"] == 0.3
    assert timing["transient_time"] == 0.98
    assert cfg["convergence"]["hstop"]["theta"] == 24
    assert cfg["convergence"]["hstop"]["h_max_over_d"] == 8


@pytest.mark.parametrize("hstop, message", [
    ({"h_min_over_d": 9}, r"'convergence.hstop.h_max_over_d' = 8: must be > "
                          r"convergence.hstop.h_min_over_d = 9"),
    ({"probe_time": 0.3}, r"'convergence.hstop.probe_time' = 0.3: must be at least two"),
])
def test_convergence_hstop_cross_keys(user, hstop, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config({**user, "convergence": {"hstop": hstop}})


def test_an_own_grid_needs_no_ablation_rows_of_the_default_design(user):
    grid = [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 24, "N": [62500],
             "gamma": [0]}]
    cfg = resolve_config({**user, "grid": grid})
    assert cfg["ablation"]["rows"] == {} and cfg["ablation"]["flowrule"]["theta"] == []
    with pytest.raises(gconfig.ConfigError, match=r"'ablation.rows.v20': no grid row"):
        resolve_config({**user, "grid": grid, "ablation": {"rows": {"v20": {}}}})


# ---- what a run could never satisfy -------------------------------------------------------
@pytest.mark.parametrize("over, message", [
    ({"steady": {"window": 1.0e-6}},
     r"'steady.window' = 1e-06: must be at least 10 samples .* = 0.06125 s: a shorter window "
     r"holds too few samples for the steady test"),
    ({"hstop": {"window": 0.01}}, r"'hstop.window' = 0.01: must be at least 10 samples"),
    ({"grid": [{"id": "x", "regime": "vibration", "lambda_over_d": 3, "theta": 20,
                "N": [62500], "gamma": [1.0e6]}]},
     r"grid row x: gamma = 1000000.0 gives a vibration amplitude .* = 149 m"),
    ({"grid": [{"id": "x", "regime": "gravity", "lambda_over_d": 3, "theta": 20,
                "N": [62500], "gamma": [0]}], "rows": {}},
     r"config key 'rows' = \{\}: selects no scene of the grid \(rows \['x'\]\)"),
    ({"timing": {"contact_samples_per_period": 1000}, "limits": {"max_dump_gb": 5}},
     r"contacts [0-9.]+ GB: 245000 snapshots, 1000 per period.* above limits.max_dump_gb = 5"),
])
def test_what_a_run_could_never_satisfy_is_refused(user, over, message):
    with pytest.raises(gconfig.ConfigError, match=message):
        resolve_config(gconfig.deep_merge(user, over))


def test_the_shortest_window_allowed_is_judged_by_the_steady_test():
    import numpy as np
    import xarray as xr

    from granflow.run import steady

    assert gconfig.MIN_WINDOW_SAMPLES >= max(steady.MIN_SAMPLES, steady.N_BATCHES)
    f, k = 40.816326530612244, 4
    window = gconfig.MIN_WINDOW_SAMPLES / (k * f)
    t = np.arange(0, 3 * window, 1 / (k * f))  # a run's series is longer than two windows
    series = xr.DataArray(np.ones_like(t) + 1e-3 * np.sin(t), coords={"time": t},
                          dims="time")
    assert steady.window_stats(series, window) is not None


# ---- the file itself --------------------------------------------------------------------
def _bomb(path: Path) -> Path:
    """About 330 bytes: ten levels of eight aliases, 8**10 (a billion) values expanded."""
    names = "abcdefghij"
    lines = ["fidelity: smoke", "a: &a [x,x,x,x,x,x,x,x]"]
    lines += [f"{n}: &{n} [{','.join([f'*{p}'] * 8)}]" for p, n in zip(names, names[1:])]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_an_alias_bomb_is_refused_fast_naming_the_file(tmp_path):
    bomb = _bomb(tmp_path / "bomb.yaml")
    assert bomb.stat().st_size < 400
    start = time.process_time()
    with pytest.raises(gconfig.ConfigError, match=r"bomb.yaml: holds more than 100000 values "
                                                  r"once its YAML aliases"):
        gconfig.load(bomb)
    assert time.process_time() - start < 5
    anchors = tmp_path / "anchors.yaml"  # aliases of a sensible size stay allowed
    anchors.write_text("fidelity: smoke\ngrid:\n - &r {id: a, regime: gravity, "
                       "lambda_over_d: 3, theta: 24, N: [62500], gamma: [0]}\nrows: all\n")
    assert gconfig.load(anchors)["grid"][0]["id"] == "a"


def test_an_alias_bomb_fails_fast_in_estimate_and_in_a_dry_run(tmp_path):
    bomb = _bomb(tmp_path / "bomb.yaml")
    cli = subprocess.run([sys.executable, "-m", "granflow.cli", "estimate", str(bomb)],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and "Traceback" not in cli.stderr
    assert len(cli.stderr.strip().splitlines()) == 1 and "bomb.yaml: holds more" in cli.stderr
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(
        (ROOT / "tests" / "data" / "tiny_config.yaml").read_text())
    smk = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                          "-d", str(tmp_path), "-n", "--cores", "1", "--configfile",
                          str(bomb)], capture_output=True, text=True, timeout=120)
    assert smk.returncode != 0 and "bomb.yaml: holds more than 100000 values" in \
        smk.stdout + smk.stderr


def test_a_non_utf8_config_is_refused_naming_the_file(tmp_path):
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes("fidelity: smoke\n# r\xe9sum\xe9\n".encode("latin-1"))
    with pytest.raises(gconfig.ConfigError, match=r"latin1.yaml: not UTF-8 text \(byte 0xe9"):
        gconfig.load(bad)
    cli = subprocess.run([sys.executable, "-m", "granflow.cli", "estimate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and "latin1.yaml: not UTF-8" in cli.stderr
    assert "Traceback" not in cli.stderr
