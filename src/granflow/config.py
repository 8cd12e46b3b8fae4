"""Load, merge and validate a granflow configuration before anything runs.

The user's config (``config/config.yaml`` plus ``--config`` overrides) is laid over the
preset named by ``fidelity`` (``config/presets/<fidelity>.yaml``): any single knob of a
preset can be overridden. The merged config is validated against the JSON schema
``granflow/schemas/config.schema.yaml``, which also fills defaults and refuses unknown keys.
Errors name the key, the value and the allowed range.
"""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any, Iterator, Mapping

import jsonschema
import yaml


class ConfigError(ValueError):
    """The configuration is invalid; the message names key, value and what is allowed."""


def schema() -> dict[str, Any]:
    text = resources.files("granflow").joinpath("schemas", "config.schema.yaml").read_text()
    return yaml.safe_load(text)


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``over`` laid on ``base``: nested mappings merge, everything else is replaced."""
    out = copy.deepcopy(dict(base))
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_preset(fidelity: str, presets_dir: str | Path) -> dict[str, Any]:
    path = Path(presets_dir) / f"{fidelity}.yaml"
    if not path.exists():
        names = sorted(p.stem for p in Path(presets_dir).glob("*.yaml"))
        raise ConfigError(f"config key 'fidelity' = {fidelity!r}: no preset {path}; "
                          f"allowed: {names}")
    return yaml.safe_load(path.read_text()) or {}


def _key(path: Iterator[Any]) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _describe(error: jsonschema.ValidationError) -> str:
    if error.validator in ("oneOf", "anyOf") and error.context:
        # name the deepest failing key of the alternative that came closest
        return _describe(max(error.context, key=lambda e: len(e.absolute_path)))
    key = _key(iter(error.absolute_path))
    v, value = error.validator, error.instance
    limits = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=",
              "exclusiveMaximum": "<"}
    if v in limits:
        return f"config key '{key}' = {value!r}: must be {limits[v]} {error.validator_value}"
    if v == "enum":
        return f"config key '{key}' = {value!r}: allowed values are {error.validator_value}"
    if v == "type":
        return f"config key '{key}' = {value!r}: must be of type {error.validator_value}"
    if v == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(value) - set(allowed)) if isinstance(value, Mapping) else []
        where = f"config key '{key}'" if error.absolute_path else "the config"
        return (f"unknown key(s) {extra} in {where}; allowed keys: {allowed}")
    if v == "required":
        return f"config key '{key}': {error.message}"
    return f"config key '{key}' = {value!r}: {error.message}"


def _validator_with_defaults() -> type:
    base = jsonschema.Draft202012Validator

    def set_defaults(validator, properties, instance, schema_):  # type: ignore[no-untyped-def]
        if isinstance(instance, dict):
            for name, sub in properties.items():
                if "default" in sub and name not in instance:
                    instance[name] = copy.deepcopy(sub["default"])
        yield from base.VALIDATORS["properties"](validator, properties, instance, schema_)

    return jsonschema.validators.extend(base, {"properties": set_defaults})


def validate(config: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a merged config, fill its defaults, and return it; raise :class:`ConfigError`."""
    data = copy.deepcopy(dict(config))
    validator = _validator_with_defaults()(schema())
    errors = sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        raise ConfigError("invalid configuration:\n  " +
                          "\n  ".join(_describe(e) for e in errors))
    _check_rows(data)
    return data


def _check_rows(config: Mapping[str, Any]) -> None:
    rows = config["rows"]
    grid = {row["id"]: row for row in config["grid"]}
    if len(grid) != len(config["grid"]):
        raise ConfigError("config key 'grid': row ids must be unique")
    for row_id in config.get("boxes", {}):
        if row_id not in grid:
            raise ConfigError(f"config key 'boxes.{row_id}': no grid row with that id; "
                              f"allowed: {sorted(grid)}")
    if rows == "all":
        return
    for row_id, subset in rows.items():
        if row_id not in grid:
            raise ConfigError(f"config key 'rows.{row_id}': no grid row with that id; "
                              f"allowed: {sorted(grid)}")
        for key in ("N", "gamma"):
            extra = sorted(set(subset.get(key, [])) - set(grid[row_id][key]))
            if extra:
                raise ConfigError(f"config key 'rows.{row_id}.{key}' = {extra!r}: not in "
                                  f"grid row {row_id}, whose {key} are {grid[row_id][key]}")


def resolve(user_config: Mapping[str, Any], presets_dir: str | Path) -> dict[str, Any]:
    """Merge the preset named by ``fidelity`` under ``user_config`` and validate."""
    fidelity = user_config.get("fidelity", "quick")
    if not isinstance(fidelity, str):
        raise ConfigError(f"config key 'fidelity' = {fidelity!r}: must be a preset name")
    merged = deep_merge(load_preset(fidelity, presets_dir), user_config)
    merged["fidelity"] = fidelity
    return validate(merged)


def load(config_file: str | Path, presets_dir: str | Path | None = None,
         overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Read a config file (and optional overrides) and resolve it against its presets."""
    config_file = Path(config_file)
    user = yaml.safe_load(config_file.read_text()) or {}
    if overrides:
        user = deep_merge(user, overrides)
    presets = Path(presets_dir) if presets_dir else config_file.parent / "presets"
    return resolve(user, presets)
