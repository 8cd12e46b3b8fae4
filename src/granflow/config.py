"""Load, merge and validate a granflow configuration before anything runs.

The user's config (``config/config.yaml`` plus ``--config`` overrides) is laid over the
preset named by ``fidelity`` (``config/presets/<fidelity>.yaml``): any single knob of a
preset can be overridden. The merged config is validated against the JSON schema
``granflow/schemas/config.schema.yaml``, which also fills defaults and refuses unknown keys.
Errors name the key, the value and the allowed range.

What is refused, one rule per class (issue 16; config/README.md lists them):

* **YAML**: a syntax error, a top level that is not a mapping, or a key given twice in one
  mapping (the second would silently replace the first) -- named with the file and line.
* **finiteness** (:func:`check_finite`): every number anywhere in the config must be finite;
  a NaN or an infinity is refused with its key before any other check can blame another key.
* **types and ranges**: the JSON schema (each key's own range).
* **cross-key consistency** (:func:`check_consistency`): a segment covers at least one
  vibration period and ``MIN_SEGMENT_STEPS`` steps; ``max_time`` and ``hstop.probe_time`` hold
  two steady windows; the requested ``dt`` is not lowered by more than ``MAX_DT_LOWERING`` to
  fit ``samples_per_period``; ``h_max_over_d > h_min_over_d``; a scene's predicted atom dump
  is at most ``limits.max_dump_gb``.
* **rows**: ``rows`` and ``hstop.rows`` name existing grid ids and values of their grid row.
* **collisions** (:func:`granflow.sweep.points`, :func:`granflow.sweep.hstop_cases`): two
  distinct scenes (or h_stop cases) whose names, and so directories, are the same.
"""

from __future__ import annotations

import copy
import math
from importlib import resources
from pathlib import Path
from typing import Any, Iterator, Mapping

import jsonschema
import yaml


class ConfigError(ValueError):
    """The configuration is invalid; the message names key, value and what is allowed."""


class _UniqueKeyLoader(yaml.SafeLoader):
    """A safe YAML loader refusing a key given twice in one mapping."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, Any] = {}
    for key_node, _value in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"key {key!r} is given twice (first at line "
                            f"{seen[key].start_mark.line + 1}); the second would replace "
                            "the first", key_node.start_mark)
        seen[key] = key_node
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _construct_mapping)


def read_yaml(path: str | Path) -> dict[str, Any]:
    """A YAML config file as a mapping; :class:`ConfigError` naming the file otherwise."""
    path = Path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_UniqueKeyLoader)  # noqa: S506 (safe)
    except yaml.YAMLError as err:
        where = ""
        mark = getattr(err, "problem_mark", None)
        if mark is not None:
            where = f" line {mark.line + 1}"
        problem = getattr(err, "problem", None) or str(err)
        raise ConfigError(f"{path}{where}: {problem}") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read it ({err.strerror or err})") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys, "
                          f"not a {type(data).__name__}")
    return data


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
    return read_yaml(path)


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


def _walk(node: Any, path: tuple) -> Iterator[tuple[tuple, Any]]:
    if isinstance(node, Mapping):
        for key, value in node.items():
            yield from _walk(value, path + (key,))
    elif isinstance(node, (list, tuple)):
        for i, value in enumerate(node):
            yield from _walk(value, path + (i,))
    else:
        yield path, node


def check_finite(config: Mapping[str, Any]) -> None:
    """The finiteness rule: refuse every NaN or infinity in ``config``, naming its key.

    One rule for every numeric key, present and future: a non-finite number cannot be a
    time, a size, a tolerance or a material constant, and passed on it fails far from its
    cause (or not at all).
    """
    bad = [(_key(iter(path)), value) for path, value in _walk(config, ())
           if isinstance(value, float) and not math.isfinite(value)]
    if bad:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(
            f"config key '{key}' = {value!r}: must be a finite number" for key, value in bad))


def validate(config: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a merged config, fill its defaults, and return it; raise :class:`ConfigError`."""
    check_finite(config)
    data = copy.deepcopy(dict(config))
    validator = _validator_with_defaults()(schema())
    errors = sorted(validator.iter_errors(data), key=lambda e: list(e.absolute_path))
    if errors:
        raise ConfigError("invalid configuration:\n  " +
                          "\n  ".join(_describe(e) for e in errors))
    _check_rows(data)
    check_finite(data)  # the defaults too
    check_consistency(data)
    from granflow import sweep  # the names of the scenes: collisions are refused there

    sweep.points(data)
    sweep.hstop_cases(data)
    return data


#: a segment covers at least this many time steps
MIN_SEGMENT_STEPS = 10
#: samples_per_period may lower the requested dt by at most this factor
MAX_DT_LOWERING = 2.0
#: bytes per bead per snapshot of the atom dump (binary: 8 columns of doubles)
DUMP_BYTES_PER_ATOM = 64


def check_consistency(config: Mapping[str, Any]) -> None:
    """Cross-key checks: what each key allows depends on others (see the module docstring)."""
    t, st, hs = config["timing"], config["steady"], config["hstop"]
    period = 1.0 / config["vibration"]["frequency"]
    k = t["samples_per_period"]
    steps_per_period = k * max(1, math.ceil(period / (k * t["dt"]) - 1e-9))
    dt = period / steps_per_period
    errors = []
    conv = config.get("convergence", {})
    for key, value in [("convergence.timing.segment_time",
                        conv.get("timing", {}).get("segment_time")),
                       ("convergence.short_time", conv.get("short_time"))]:
        if value is not None and value < period * (1 - 1e-9):
            errors.append(f"config key '{key}' = {value!r}: must be at least one vibration "
                          f"period 1/vibration.frequency = {period:.6g} s")
    if t["segment_time"] < period * (1 - 1e-9):
        errors.append(f"config key 'timing.segment_time' = {t['segment_time']!r}: must be at "
                      f"least one vibration period 1/vibration.frequency = {period:.6g} s "
                      "(a segment is a whole number of periods)")
    elif math.ceil(t["segment_time"] / period - 1e-9) * steps_per_period < MIN_SEGMENT_STEPS:
        errors.append(f"config key 'timing.segment_time' = {t['segment_time']!r}: must cover "
                      f"at least {MIN_SEGMENT_STEPS} time steps of {dt:.6g} s")
    if dt < t["dt"] / MAX_DT_LOWERING:
        errors.append(f"config key 'timing.samples_per_period' = {k!r}: lowers timing.dt from "
                      f"{t['dt']:.6g} s to {dt:.6g} s (a sample every step of a period of "
                      f"{period:.6g} s); allowed: at most {period / t['dt']:.6g} samples, "
                      "i.e. samples no closer than the requested dt")
    if t["max_time"] < 2 * st["window"] * (1 - 1e-9):
        errors.append(f"config key 'timing.max_time' = {t['max_time']!r}: must be at least "
                      f"two steady windows, 2 x steady.window = {2 * st['window']:g} s, or no "
                      "run can ever be called steady")
    if hs["probe_time"] < 2 * hs["window"] * (1 - 1e-9) and hs["grid"]:
        errors.append(f"config key 'hstop.probe_time' = {hs['probe_time']!r}: must be at "
                      f"least two windows, 2 x hstop.window = {2 * hs['window']:g} s")
    if hs["h_max_over_d"] <= hs["h_min_over_d"] and hs["grid"]:
        errors.append(f"config key 'hstop.h_max_over_d' = {hs['h_max_over_d']!r}: must be "
                      f"> hstop.h_min_over_d = {hs['h_min_over_d']!r}")
    if errors:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(errors))
    _check_dump_volume(config, period, k)


def _check_dump_volume(config: Mapping[str, Any], period: float, k: int) -> None:
    """Refuse a scene whose atom dumps are predicted above ``limits.max_dump_gb``."""
    from granflow import sweep

    from granflow.scene import n_for_height

    t, lim = config["timing"], config["limits"]
    seconds = t["max_time"] + t["average_time"]
    snapshots = math.ceil(seconds / period) * k
    steps_per_period = k * max(1, math.ceil(period / (k * t["dt"]) - 1e-9))
    prep = t["settle_time"] + 2 * t["tilt_time"] + t["launch_time"]
    steps = math.ceil((seconds + prep) / period) * steps_per_period
    if steps > lim["max_steps"]:
        raise ConfigError(
            f"config key 'timing.dt' = {t['dt']!r}: a scene would take about {steps:.3g} time "
            f"steps ({seconds + prep:g} s of settle, tilt, launch, max_time and average_time "
            f"at {period / steps_per_period:.3g} s), above limits.max_steps = "
            f"{lim['max_steps']:g}; raise timing.dt, shorten the times or raise "
            "limits.max_steps")
    cases = [(f"scene {p.name}", p.n, sweep.box(config, p.row), p.lambda_over_d, snapshots,
              "timing.max_time + average_time", seconds) for p in sweep.points(config)]
    hs = config["hstop"]
    if hs["grid"]:  # every h_stop probe starts from at most h_max_over_d
        base = sweep.box(config)
        n_max = n_for_height(hs["h_max_over_d"], base)
        probe = math.ceil(hs["probe_time"] / period) * k
        cases += [(f"h_stop probe of {row['id']}", n_max, base, row["lambda_over_d"], probe,
                   "hstop.probe_time", hs["probe_time"]) for row in hs["grid"]]
    for what, n, base, lam, snaps, times, secs in cases:
        n_bed = base.area_d2() / lam**2 * 4 / math.pi * config["bed"]["coverage"]
        gb = (n + n_bed) * snaps * DUMP_BYTES_PER_ATOM / 1e9
        if gb > lim["max_dump_gb"]:
            raise ConfigError(
                f"{what}: its atom dumps would hold about {gb:.3g} GB ({n} beads x {snaps} "
                f"snapshots over {times} = {secs:g} s at {k} per period), above "
                f"limits.max_dump_gb = {lim['max_dump_gb']:g}; lower "
                "timing.samples_per_period or the times, or raise limits.max_dump_gb")


def _check_rows(config: Mapping[str, Any]) -> None:
    rows = config["rows"]
    grid = {row["id"]: row for row in config["grid"]}
    if len(grid) != len(config["grid"]):
        raise ConfigError("config key 'grid': row ids must be unique")
    for row_id in config.get("boxes", {}):
        if row_id not in grid:
            raise ConfigError(f"config key 'boxes.{row_id}': no grid row with that id; "
                              f"allowed: {sorted(grid)}")
    _check_hstop_rows(config["hstop"])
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


def _check_hstop_rows(hs: Mapping[str, Any]) -> None:
    """``hstop.rows`` as ``rows``: existing ids, values of their grid row."""
    grid = {row["id"]: row for row in hs["grid"]}
    if len(grid) != len(hs["grid"]):
        raise ConfigError("config key 'hstop.grid': row ids must be unique")
    if hs["rows"] == "all":
        return
    for row_id, subset in hs["rows"].items():
        if row_id not in grid:
            raise ConfigError(f"config key 'hstop.rows.{row_id}': no hstop.grid row with that "
                              f"id; allowed: {sorted(grid)}")
        for key in ("theta", "gamma"):
            extra = [v for v in subset.get(key, []) if v not in grid[row_id][key]]
            if extra:
                raise ConfigError(f"config key 'hstop.rows.{row_id}.{key}' = {extra!r}: not "
                                  f"in hstop.grid row {row_id}, whose {key} are "
                                  f"{grid[row_id][key]}")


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
    user = read_yaml(config_file)
    if overrides:
        user = deep_merge(user, overrides)
    presets = Path(presets_dir) if presets_dir else config_file.parent / "presets"
    return resolve(user, presets)
