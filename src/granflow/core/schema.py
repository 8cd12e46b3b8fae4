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
from typing import Any

import yaml

__all__ = ["schema", "defaults", "default"]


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
