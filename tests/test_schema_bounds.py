"""Every integer of the config schema has a range and every list a length range (issue 37):
a value no run can use is refused at validation, naming key, value and allowed range, and
``granflow estimate`` and the workflow refuse the same config.

``seeds: [99999999999999999999]`` passed the schema, and the DAG build died with Snakemake's
"PeriodicWildcardError"; ``granflow estimate`` accepted it with rc 0.
"""

from __future__ import annotations

import copy
import re
from typing import Any, Iterator, Mapping

import jsonschema
import pytest
from helpers import ROOT, resolve_config, tiny_scene

from granflow import cli
from granflow.core import schema as core_schema
from granflow.model import config as gconfig
from granflow.model.material import SceneError

LOWER, UPPER = ("minimum", "exclusiveMinimum"), ("maximum", "exclusiveMaximum")
#: the lists of the ``hstop`` section (the walk must reach them: they are bounded too)
HSTOP_LISTS = {"hstop.grid", "hstop.grid[].theta", "hstop.grid[].gamma",
               "hstop.rows<1>.*.theta", "hstop.rows<1>.*.gamma"}


def _types(node: Mapping[str, Any]) -> set[str]:
    kind = node.get("type")
    return set([kind] if isinstance(kind, str) else (kind or []))


def _nodes(node: Mapping[str, Any], path: str = "") -> Iterator[tuple[str, Mapping]]:
    """Every schema node under ``node`` with its path: ``a.b`` for a key, ``[]`` for a
    list's items, ``*`` for any key of a mapping of ids, ``<k>`` for the k-th oneOf/anyOf
    branch."""
    yield path, node
    for key, sub in node.get("properties", {}).items():
        yield from _nodes(sub, f"{path}.{key}" if path else key)
    if isinstance(node.get("additionalProperties"), Mapping):
        yield from _nodes(node["additionalProperties"], f"{path}.*")
    if isinstance(node.get("items"), Mapping):
        yield from _nodes(node["items"], f"{path}[]")
    for word in ("oneOf", "anyOf", "allOf"):
        for k, branch in enumerate(node.get(word, [])):
            yield from _nodes(branch, f"{path}<{k}>")


def test_the_walk_finds_every_kind_of_node():
    """The walk reaches lists of records, mappings of ids and oneOf branches."""
    paths = {p for p, _ in _nodes(core_schema.schema())}
    for path in ("seed", "seeds[]", "grid[].N[]", "rows<1>.*.N[]", "ladder.rung_seeds.*[]",
                 "ablation.variants[].parts", "hstop.max_probes", *HSTOP_LISTS):
        assert path in paths, path


def test_every_integer_has_a_range():
    bad = [path for path, node in _nodes(core_schema.schema()) if "integer" in _types(node)
           and not (any(w in node for w in LOWER) and any(w in node for w in UPPER))]
    assert not bad, f"integer keys without a minimum and a maximum: {bad}"


def test_every_list_has_a_length_range():
    nodes = list(_nodes(core_schema.schema()))
    lists = [path for path, node in nodes if "array" in _types(node)]
    assert len(lists) > 30
    bad = [path for path, node in nodes if "array" in _types(node)
           and not ("minItems" in node and "maxItems" in node)]
    assert not bad, f"lists without minItems and maxItems: {bad}"
    for path, node in nodes:
        if "minItems" in node and "maxItems" in node:
            assert 0 <= node["minItems"] <= node["maxItems"], path


def test_every_default_lies_in_its_range():
    """A range that refused its own default would refuse every config leaving it out."""
    for path, node in _nodes(core_schema.schema()):
        if "default" in node:
            jsonschema.validate(node["default"], {k: v for k, v in node.items()
                                                  if k != "default"})


# ---- refused at validation, naming key, value and range ----------------------------------
@pytest.mark.parametrize("key, value, message", [
    ("seeds", [99999999999999999999],
     "config key 'seeds[0]' = 99999999999999999999: must be <= 2147483647 "
     "(allowed: >= 1 and <= 2147483647)"),
    ("seed", 2 ** 31, "config key 'seed' = 2147483648: must be <= 2147483647"),
    ("seeds", list(range(1, 1002)), "holds 1001 item(s); allowed: 1 to 1000"),
    ("seeds", [], "config key 'seeds' = []: holds 0 item(s); allowed: 1 to 1000"),
])
def test_seeds_refused_with_key_value_range(user, key, value, message):
    bad = {**copy.deepcopy(user), key: value}
    with pytest.raises(gconfig.ConfigError) as exc:
        resolve_config(bad)
    assert message in str(exc.value)


def _schema_node(path: tuple) -> Mapping[str, Any]:
    node: Mapping[str, Any] = core_schema.schema()
    for part in path:
        node = gconfig._sub(node, None if isinstance(part, int) else part)
    return node


def _leaves(node: Any, path: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    """Every value of a config, lists included, with its path."""
    yield path, node
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaves(value, path + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from _leaves(value, path + (i,))


def _set(data: Any, path: tuple, value: Any) -> None:
    for part in path[:-1]:
        data = data[part]
    data[path[-1]] = value


def test_every_integer_of_the_config_refused_above_its_maximum(user):
    """The class test on the resolved default config (every preset's integers there): one
    above the maximum is refused naming its own key, the value and the range."""
    full = resolve_config(user)
    found = 0
    for path, value in _leaves(full):
        node = _schema_node(path)
        if "integer" not in _types(node) or isinstance(value, bool) or "maximum" not in node:
            continue
        found += 1
        bad = copy.deepcopy(full)
        _set(bad, path, node["maximum"] + 1)
        with pytest.raises(gconfig.ConfigError) as exc:
            gconfig.validate(bad)
        assert (f"config key '{gconfig._key(iter(path))}' = {node['maximum'] + 1}: must be <= "
                f"{node['maximum']}") in str(exc.value)
    assert found >= 10


def test_every_list_of_the_config_refused_above_its_length(user):
    """Each non-empty list of the resolved default config, one item too long, is refused
    naming its key and the allowed lengths."""
    full = resolve_config(user)
    found = 0
    for path, value in _leaves(full):
        node = _schema_node(path)
        if not isinstance(value, list) or not value or "maxItems" not in node:
            continue
        found += 1
        longer = [copy.deepcopy(value[i % len(value)]) for i in range(node["maxItems"] + 1)]
        if node.get("uniqueItems") and isinstance(value[0], int):
            longer = list(range(1, node["maxItems"] + 2))
        bad = copy.deepcopy(full)
        _set(bad, path, longer)
        with pytest.raises(gconfig.ConfigError) as exc:
            gconfig.validate(bad)
        low = node.get("minItems", 0)
        assert re.search(re.escape(f"config key '{gconfig._key(iter(path))}' = ") + r".*"
                         + re.escape(f": holds {node['maxItems'] + 1} item(s); allowed: {low} "
                                     f"to {node['maxItems']}"), str(exc.value)), str(exc.value)
    assert found >= 10


# ---- the same config refused by granflow estimate ------------------------------------------
def test_estimate_refuses_an_unbounded_seed(tmp_path, capsys):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("seeds: [99999999999999999999]\n")
    for args in (["estimate", str(cfg)],
                 ["estimate", str(ROOT / "config" / "config.yaml"), "--config-override",
                  "seeds=[99999999999999999999]"]):
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert "config key 'seeds[0]' = 99999999999999999999: must be <= 2147483647" in err
        assert "Traceback" not in err


def test_a_scene_built_by_hand_has_the_schema_range_of_seeds():
    tiny_scene(seed=2 ** 31 - 1)
    with pytest.raises(SceneError, match=r"seed = 2147483648 is not allowed: an integer from 1 "
                                         r"to 2147483647"):
        tiny_scene(seed=2 ** 31)


# ---- the walk reaches every integer and every list of the schema ---------------------------
#: values of the keys the default config leaves empty or out, so that the walk below reaches
#: every integer and every list the schema has (a test names the one it cannot reach)
REACH = {"ladder": {"seeds": [1], "rung_seeds": {"quick": [1]}},
         "ablation": {"gravity_rows": {"g24a": {"N": [62500], "gamma": [0]}},
                      "variants": [{"id": "v", "dt": 5.0e-5, "parts": ["vibration"]}]},
         "phase": {"protocols": {"rest": [15], "flow": [15]}},
         "hstop": {"rows": {"flowrule": {"theta": [24], "gamma": [0]}}},
         "rows": {"v20": {"N": [62500], "gamma": [4.26]}}}


def _schema_path(path: tuple) -> str:
    """The walk's name (:func:`_nodes`) of the schema node of config value ``path``."""
    node: Mapping[str, Any] = core_schema.schema()
    out = ""
    for part in path:
        for k, branch in enumerate([node, *node.get("oneOf", []), *node.get("anyOf", [])]):
            tag = f"<{k - 1}>" if k else ""
            if isinstance(part, int) and isinstance(branch.get("items"), Mapping):
                node, out = branch["items"], f"{out}{tag}[]"
                break
            if not isinstance(part, int) and part in branch.get("properties", {}):
                node = branch["properties"][part]
                out = f"{out}{tag}.{part}" if out or tag else part
                break
            if not isinstance(part, int) and isinstance(branch.get("additionalProperties"),
                                                        Mapping):
                node, out = branch["additionalProperties"], f"{out}{tag}.*"
                break
        else:
            raise AssertionError(f"no schema node for {path}")
    return out


def _reached(user: Mapping[str, Any]) -> dict[str, list[tuple]]:
    """Schema path -> the config values there, over the resolved default config and REACH."""
    full = gconfig.deep_merge(resolve_config(user), REACH)
    found: dict[str, list[tuple]] = {}
    for path, _ in _leaves(full):
        if path:
            found.setdefault(_schema_path(path), []).append(path)
    return found


def test_the_walk_checks_every_integer_and_every_list_of_the_schema(user):
    """Every integer node and every list node of the schema holds a value of the walked
    configs, each one above its maximum (or one item too many) refused naming its key: the
    two tests above cover the resolved default config, this one the rest."""
    found = _reached(user)
    full = gconfig.deep_merge(resolve_config(user), REACH)
    nodes = dict(_nodes(core_schema.schema()))
    ints = {p for p, n in nodes.items() if "integer" in _types(n)}
    lists = {p for p, n in nodes.items() if "array" in _types(n)}
    assert ints <= set(found), f"integers the walk does not reach: {sorted(ints - set(found))}"
    assert lists <= set(found), f"lists the walk does not reach: {sorted(lists - set(found))}"
    for spath in sorted(ints | lists):
        path = found[spath][0]
        node = nodes[spath]
        bad = copy.deepcopy(full)
        if spath in ints:
            _set(bad, path, node["maximum"] + 1)
            want = f"config key '{gconfig._key(iter(path))}' = {node['maximum'] + 1}: must be <="
        else:
            _set(bad, path, list(range(1, node["maxItems"] + 2)))
            want = f"holds {node['maxItems'] + 1} item(s); allowed: "
        with pytest.raises(gconfig.ConfigError) as exc:
            gconfig.validate(bad)
        assert want in str(exc.value) and gconfig._key(iter(path)) in str(exc.value), spath


def test_every_mapping_of_ids_has_a_size_limit(user):
    """rows, boxes and the other mappings of ids hold at most maxProperties entries."""
    maps = [(p, n) for p, n in _nodes(core_schema.schema())
            if isinstance(n.get("additionalProperties"), Mapping)]
    assert len(maps) >= 5
    assert not [p for p, n in maps if "maxProperties" not in n]
    bad = {**copy.deepcopy(user), "boxes": {f"r{i}": {} for i in range(1001)}}
    with pytest.raises(gconfig.ConfigError, match=r"config key 'boxes': holds 1001 entries; "
                                                  r"allowed: at most 1000"):
        resolve_config(bad)
