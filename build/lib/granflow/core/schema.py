"""The config schema (``granflow/schemas/config.schema.yaml``): the one home of the config's
keys, ranges and defaults.

:mod:`granflow.model.config` validates a config against it (and fills in the defaults); the
model's dataclasses take their field defaults from it (:func:`default`), so that a value
left out means the same in a config file and in a hand-built ``Material()``.
"""

from __future__ import annotations

import copy
import functools
from importlib import resources
from typing import Any, Mapping

import yaml

__all__ = ["schema", "defaults", "default", "counts", "result_part", "node"]


@functools.lru_cache(maxsize=1)
def _schema() -> dict[str, Any]:
    text = resources.files("granflow").joinpath("schemas", "config.schema.yaml").read_text()
    return yaml.safe_load(text)


def schema() -> dict[str, Any]:
    """The parsed schema (a fresh copy: callers may change it)."""
    return copy.deepcopy(_schema())


def defaults(section: str) -> dict[str, Any]:
    """The schema's default of every key of the config section ``section`` that has one.

    The code reads the validated config (where validation filled the defaults in); this is
    for building a section by hand, e.g. ``SteadyCriteria(**{**defaults("steady"),
    "window": 0.1})`` in a test.
    """
    props = _schema()["properties"][section].get("properties", {})
    return {key: copy.deepcopy(sub["default"]) for key, sub in props.items()
            if "default" in sub}


def default(section: str, key: str) -> Any:
    """The schema's default of config key ``section.key`` (top level: ``section=""``)."""
    node = _schema()["properties"]
    sub = node[key] if not section else node[section]["properties"][key]
    return copy.deepcopy(sub["default"])


def node(path: str) -> dict[str, Any]:
    """The schema node of the dotted config key ``path`` (e.g. ``timing.thermo_every``)."""
    out: dict[str, Any] = _schema()
    for part in path.split(".") if path else []:
        out = out["properties"][part]
    return copy.deepcopy(out)


def counts(path: str) -> bool:
    """Whether config key ``path`` can change a run's result (the schema marks the keys that
    cannot ``result: false``; a key under such a key counts no more than it)."""
    out: dict[str, Any] = _schema()
    for part in path.split(".") if path else []:
        out = out.get("properties", {}).get(part, {})
        if out.get("result") is False:
            return False
    return True


def _branches(node_: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    return [node_, *node_.get("oneOf", []), *node_.get("anyOf", [])]


def result_part(value: Any, node_: Mapping[str, Any] | None = None) -> Any:
    """``value`` (a config, a section or a key's value) without the keys marked
    ``result: false``, numbers normalised (a schema ``number`` is a float: ``28`` and
    ``28.0`` are one value) and mapping keys sorted (the order a config file writes them in
    is not a result), so that two configs of the same result give equal values and equal
    ``repr`` -- what a rule's recorded params are compared by."""
    node_ = _schema() if node_ is None else node_
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        types = set()
        for branch in _branches(node_):
            kind = branch.get("type")
            types.update([kind] if isinstance(kind, str) else (kind or []))
        return value + 0.0 if "number" in types and "integer" not in types else value
    if isinstance(value, Mapping):
        out = {}
        for key, sub in sorted(value.items(), key=lambda item: str(item[0])):
            child: Mapping[str, Any] = {}
            for branch in _branches(node_):
                if key in branch.get("properties", {}):
                    child = branch["properties"][key]
                    break
                if isinstance(branch.get("additionalProperties"), Mapping):
                    child = branch["additionalProperties"]
                    break
            if child.get("result") is False:
                continue
            out[key] = result_part(sub, child)
        return out
    if isinstance(value, (list, tuple)):
        item: Mapping[str, Any] = {}
        for branch in _branches(node_):
            if isinstance(branch.get("items"), Mapping):
                item = branch["items"]
                break
        return [result_part(v, item) for v in value]
    return value
