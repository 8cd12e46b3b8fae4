"""Load, merge and validate a granflow configuration before anything runs.

The user's config (``config/config.yaml`` plus ``--config`` overrides) is laid over the
preset named by ``fidelity`` (``config/presets/<fidelity>.yaml``): any single knob of a
preset can be overridden. The merged config is validated against the JSON schema
``granflow/schemas/config.schema.yaml``, which also fills defaults and refuses unknown keys.
Errors name the key, the value and the allowed range.

What is refused, one rule per class (config/README.md lists them):

* **YAML**: a syntax error, a top level that is not a mapping, a key given twice in one
  mapping (the second would silently replace the first), a file that is not UTF-8, or
  aliases that expand to more than ``MAX_VALUES`` values (counted before anything walks
  them) -- named with the file and line.
* **finiteness** (:func:`check_finite`): every number anywhere in the config must be finite;
  a NaN or an infinity is refused with its key before any other check can blame another key.
* **types and ranges**: the JSON schema (each key's own range), for every section alike: a
  record (a mapping of named keys) refuses unknown keys, and a partial record keeps the
  defaults of the keys it leaves out (``convergence.timing: {average_time: 1}``); ids that
  name directories refuse ``.``, ``..`` and ``/``.
* **cross-key consistency** (:func:`check_consistency`): a segment covers at least one
  vibration period and ``MIN_SEGMENT_STEPS`` steps; ``max_time`` and ``hstop.probe_time`` hold
  two steady windows; the requested ``dt`` is not lowered by more than ``MAX_DT_LOWERING`` to
  fit ``samples_per_period``; ``h_max_over_d > h_min_over_d`` and two windows a probe (in
  ``hstop`` and ``convergence.hstop``); a steady or arrest window holds at least
  ``MIN_WINDOW_SAMPLES`` samples; a vibration amplitude is at most ``MAX_AMPLITUDE_OVER_D``
  bead diameters; a scene's predicted dumps (atoms and contacts) are at most
  ``limits.max_dump_gb``.
* **rows**: ``rows``, ``hstop.rows``, ``ablation.rows`` and ``ablation.gravity_rows`` name
  existing grid ids and values of their grid row, ``ablation.flowrule`` an hstop.grid row
  and its theta; ablation variant ids are unique, not ``default``, and set a knob; ``rows``
  selects at least one scene.
* **collisions** (:func:`granflow.model.sweep.points`, :func:`granflow.model.sweep.hstop_cases`): two
  distinct scenes (or h_stop cases) whose names, and so directories, are the same.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any, Iterator, Mapping

import jsonschema
import yaml

from granflow.core import files
from granflow.core import schema as core_schema
from granflow.core.errors import ConfigError
from granflow.model import bed, phase, sweep
from granflow.model.cost import ATOM_BYTES, CONTACT_BYTES
from granflow.model.scene import G, n_for_height, steps_in_period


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
    path = files.require_readable(path, error=ConfigError)  # a named pipe would block
    try:
        data = yaml.load(path.read_text(encoding="utf-8"),  # noqa: S506 (safe)
                         Loader=_UniqueKeyLoader)
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not UTF-8 text (byte {err.object[err.start]:#04x} at "
                          f"offset {err.start}); save it as UTF-8") from None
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
    check_size(data, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: the top level must be a mapping of keys, "
                          f"not a {type(data).__name__}")
    return data


#: the most values a config may hold once YAML's aliases are expanded (the default config
#: holds about 300; a few nested aliases of a small file expand to billions)
MAX_VALUES = 100_000


def check_size(data: Any, where: str) -> None:
    """Refuse ``data`` (as YAML read it) if it holds more than :data:`MAX_VALUES` values once
    its aliases are expanded -- counted without expanding them, before anything walks it."""
    sizes: dict[int, int] = {}

    def size(node: Any) -> int:
        if not isinstance(node, (dict, list)):
            return 1
        if id(node) not in sizes:
            sizes[id(node)] = 0  # a recursive alias counts once
            children = node.values() if isinstance(node, dict) else node
            total = 1
            for child in children:
                total += size(child)
                if total > MAX_VALUES:
                    break
            sizes[id(node)] = total
        return sizes[id(node)]

    total = size(data)
    if total > MAX_VALUES:
        raise ConfigError(f"{where}: holds more than {MAX_VALUES} values once its YAML aliases "
                          "(*name) are expanded (an alias bomb?); write the values out")


def schema() -> dict[str, Any]:
    """The config schema (:func:`granflow.core.schema.schema`)."""
    return core_schema.schema()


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


#: a schema range keyword and how a message writes it
_LIMITS = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}


def _range(node: Mapping[str, Any]) -> str:
    """The range of a schema node in words, e.g. ``">= 1 and <= 2147483647"``."""
    return " and ".join(f"{op} {node[word]}" for word, op in _LIMITS.items() if word in node)


def _describe(error: jsonschema.ValidationError) -> str:
    if error.validator in ("oneOf", "anyOf") and error.context:
        # name the deepest failing key of the alternative that came closest
        return _describe(max(error.context, key=lambda e: len(e.absolute_path)))
    key = _key(iter(error.absolute_path))
    v, value = error.validator, error.instance
    if v in _LIMITS:
        allowed = _range(error.schema)
        both = f" (allowed: {allowed})" if " and " in allowed else ""
        return (f"config key '{key}' = {value!r}: must be {_LIMITS[v]} "
                f"{error.validator_value}{both}")
    if v in ("minItems", "maxItems"):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:56] + " ...]"
        low, high = error.schema.get("minItems", 0), error.schema.get("maxItems")
        allowed = f"{low} to {high}" if high is not None else f"at least {low}"
        return (f"config key '{key}' = {shown}: holds {len(value)} item(s); allowed: "
                f"{allowed}")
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


def _is_record(node: Mapping[str, Any]) -> bool:
    """A mapping of named keys (``properties``), not of ids (``additionalProperties``)."""
    return node.get("type") == "object" and bool(node.get("properties")) \
        and node.get("additionalProperties") is False


def _validator_with_defaults() -> type:
    base = jsonschema.Draft202012Validator

    def set_defaults(validator, properties, instance, schema_):  # type: ignore[no-untyped-def]
        if isinstance(instance, dict):
            for name, sub in properties.items():
                if "default" in sub and name not in instance:
                    instance[name] = copy.deepcopy(sub["default"])
                elif _is_record(sub) and isinstance(sub.get("default"), dict) \
                        and isinstance(instance.get(name), dict):
                    # a partial record (convergence.timing: {average_time: 1}) keeps the
                    # default of every key it leaves out
                    for key, value in sub["default"].items():
                        instance[name].setdefault(key, copy.deepcopy(value))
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


#: a number as YAML 1.2 reads it (PyYAML, a YAML 1.1 reader, leaves ``5.0e6`` a string)
_NUMBER = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def _wants(node: Mapping[str, Any]) -> tuple[set[str], list[Any]]:
    """The JSON types a schema node accepts, and its constants (``const``/``enum``)."""
    types: set[str] = set()
    consts: list[Any] = []
    kind = node.get("type")
    types.update([kind] if isinstance(kind, str) else (kind or []))
    if "const" in node:
        consts.append(node["const"])
    consts.extend(node.get("enum", []))
    for branch in [*node.get("oneOf", []), *node.get("anyOf", [])]:
        t, c = _wants(branch)
        types |= t
        consts += c
    return types, consts


def _sub(node: Mapping[str, Any], key: Any) -> Mapping[str, Any]:
    """The schema node of mapping key ``key`` (or list items, key None) under ``node``."""
    for branch in [node, *node.get("oneOf", []), *node.get("anyOf", [])]:
        if key is None and isinstance(branch.get("items"), Mapping):
            return branch["items"]
        if key is not None:
            if key in branch.get("properties", {}):
                return branch["properties"][key]
            if isinstance(branch.get("additionalProperties"), Mapping):
                return branch["additionalProperties"]
    return {}


def coerce(value: Any, node: Mapping[str, Any] | None = None) -> Any:
    """``value`` with strings read as YAML would where the schema wants no string.

    Snakemake passes nested ``--config`` values (``--config 'timing={dt: 5.0e-5}'``) as
    strings, read by YAML's base loader; and PyYAML, a YAML 1.1 reader, leaves an exponent
    without a sign (``5.0e6``) a string even in a config file. Where the schema node of a
    key accepts no string (or only other constants), such a string is read as YAML reads
    it, and a YAML 1.2 number (``5.0e6``) as that number; everything else is left for the
    schema to judge (and name).
    """
    node = schema() if node is None else node
    if isinstance(value, str):
        types, consts = _wants(node)
        if value in consts or ("string" in types and not consts):
            return value
        if "string" in types and consts and not {"object", "array"} & types:
            return value  # an enum of strings: the schema names the allowed values
        try:
            parsed = yaml.safe_load(value)
        except yaml.YAMLError:
            return value
        check_size(parsed, f"config value {value[:40]!r}")
        if isinstance(parsed, bool) and value.strip().lower() not in ("true", "false"):
            return value  # YAML 1.1's yes/no/on/off: a boolean is written true or false
        if isinstance(parsed, str) and _NUMBER.fullmatch(parsed.strip()):
            number = float(parsed)
            parsed = int(number) if "integer" in types and number.is_integer() else number
        if isinstance(parsed, (Mapping, list)):
            return coerce(parsed, node)
        return parsed if parsed is not None or "null" in types else value
    if isinstance(value, Mapping):
        return {k: coerce(v, _sub(node, k)) for k, v in value.items()}
    if isinstance(value, list):
        item = _sub(node, None)
        return [coerce(v, item) for v in value]
    return value


def validate(config: Mapping[str, Any]) -> dict[str, Any]:
    """Validate a merged config, fill its defaults, and return it; raise :class:`ConfigError`.

    Strings where the schema wants a number, a boolean, a list or a mapping are first read
    as YAML would read them (:func:`coerce`).
    """
    config = coerce(dict(config))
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
    if not sweep.points(data) and not sweep.hstop_cases(data):
        raise ConfigError(f"config key 'rows' = {data['rows']!r}: selects no scene of the "
                          f"grid (rows {[r['id'] for r in data['grid']]}) and the config has "
                          "no h_stop chain; name at least one row, or write rows: all")
    sweep.hstop_cases(data)
    phase.check(data)  # the phase section: angles below theta_c, h in the probe range
    return data


#: a segment covers at least this many time steps
MIN_SEGMENT_STEPS = 10
#: samples_per_period may lower the requested dt by at most this factor
MAX_DT_LOWERING = 2.0


def check_consistency(config: Mapping[str, Any]) -> None:
    """Cross-key checks: what each key allows depends on others (see the module docstring)."""
    t, st, hs = config["timing"], config["steady"], config["hstop"]
    period = 1.0 / config["vibration"]["frequency"]
    k = t["samples_per_period"]
    steps_per_period = steps_in_period(period, t["dt"], k)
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
    sample = period / k  # the time series and the atom dumps: k samples a period
    shortest = MIN_WINDOW_SAMPLES * sample
    windows = [("steady.window", st["window"])]
    if hs["grid"]:
        errors += _check_bisection("hstop", hs)
        windows.append(("hstop.window", hs["window"]))
        if hs["protocol"] == "step_down" and \
                hs["observation_time"] < t["segment_time"] * (1 - 1e-9):
            errors.append(f"config key 'hstop.observation_time' = {hs['observation_time']!r}: "
                          f"must be at least one segment, timing.segment_time = "
                          f"{t['segment_time']:g} s (a probe's layer is judged once per "
                          "segment)")
    if isinstance(conv.get("hstop"), Mapping):
        errors += _check_bisection("convergence.hstop", conv["hstop"])
        windows.append(("convergence.hstop.window", conv["hstop"].get("window")))
    for key, value in windows:
        if value is not None and value < shortest * (1 - 1e-9):
            errors.append(f"config key '{key}' = {value!r}: must be at least "
                          f"{MIN_WINDOW_SAMPLES} samples of the time series, "
                          f"{MIN_WINDOW_SAMPLES} x 1/(timing.samples_per_period x "
                          f"vibration.frequency) = {shortest:.4g} s: a shorter window holds too "
                          "few samples for the steady test, which never calls it steady")
    errors += _check_amplitudes(config)
    if errors:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(errors))
    _check_dump_volume(config, period, k)


#: a steady (or arrest) window holds at least this many samples (granflow.run.steady's
#: MIN_SAMPLES: a window with fewer is never judged)
MIN_WINDOW_SAMPLES = 10
#: the largest vibration amplitude, in bead diameters (the paper's largest: 0.16 d)
MAX_AMPLITUDE_OVER_D = 10.0


def _check_bisection(prefix: str, hs: Mapping[str, Any]) -> list[str]:
    """The cross-key rules of an h_stop bisection (``hstop``, ``convergence.hstop``)."""
    errors = []
    if hs["probe_time"] < 2 * hs["window"] * (1 - 1e-9):
        errors.append(f"config key '{prefix}.probe_time' = {hs['probe_time']!r}: must be at "
                      f"least two windows, 2 x {prefix}.window = {2 * hs['window']:g} s")
    if hs["h_max_over_d"] <= hs["h_min_over_d"]:
        errors.append(f"config key '{prefix}.h_max_over_d' = {hs['h_max_over_d']!r}: must be "
                      f"> {prefix}.h_min_over_d = {hs['h_min_over_d']!r}")
    return errors


def _check_amplitudes(config: Mapping[str, Any]) -> list[str]:
    """Refuse a Gamma whose amplitude Gamma g / (2 pi f)^2 is above MAX_AMPLITUDE_OVER_D d."""
    omega = 2 * math.pi * config["vibration"]["frequency"]
    d = config["material"]["d"]
    gammas = [(f"grid row {row['id']}", g) for row in config["grid"] for g in row["gamma"]]
    gammas += [(f"hstop.grid row {row['id']}", g) for row in config["hstop"]["grid"]
               for g in row["gamma"]]
    conv = config.get("convergence", {})
    gammas += [(f"convergence.{k}", conv[k]["gamma"]) for k in ("gravity", "vibration")
               if isinstance(conv.get(k), Mapping) and "gamma" in conv[k]]
    errors = []
    for where, gamma in gammas:
        amplitude = gamma * G / omega**2
        if amplitude > MAX_AMPLITUDE_OVER_D * d:
            errors.append(f"{where}: gamma = {gamma!r} gives a vibration amplitude Gamma g / "
                          f"(2 pi f)^2 = {amplitude:.3g} m = {amplitude / d:.3g} d, above "
                          f"{MAX_AMPLITUDE_OVER_D:g} d (the paper's largest is 0.16 d); lower "
                          "gamma or raise vibration.frequency")
    return errors


def _check_dump_volume(config: Mapping[str, Any], period: float, k: int) -> None:
    """Refuse a scene whose atom dumps are predicted above ``limits.max_dump_gb``."""
    t, lim = config["timing"], config["limits"]
    seconds = t["max_time"] + t["average_time"]
    snapshots = math.ceil(seconds / period) * k
    steps_per_period = steps_in_period(period, t["dt"], k)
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
    kc = t["contact_samples_per_period"]
    for what, n, base, lam, snaps, times, secs in cases:
        n_bed = bed.bed_count(base.lx_over_d, base.ly_over_d, lam, config["bed"]["coverage"])
        contact_snaps = snaps // k * kc
        atoms = (n + n_bed) * snaps * ATOM_BYTES / 1e9
        contacts = n * contact_snaps * CONTACT_BYTES / 1e9
        gb = atoms + contacts
        if gb > lim["max_dump_gb"]:
            raise ConfigError(
                f"{what}: its dumps would hold about {gb:.3g} GB (atoms {atoms:.3g} GB: "
                f"{n} beads x {snaps} snapshots, {k} per period; contacts {contacts:.3g} GB: "
                f"{contact_snaps} snapshots, {kc} per period; over {times} = {secs:g} s), "
                f"above limits.max_dump_gb = {lim['max_dump_gb']:g}; lower "
                "timing.samples_per_period, timing.contact_samples_per_period or the times, "
                "or raise limits.max_dump_gb")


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
    abl = config.get("ablation", {})
    for key in ("rows", "gravity_rows"):  # the ablation's rows are rows of the grid
        _check_row_selection(f"ablation.{key}", abl.get(key, {}), grid)
    _check_ablation(config)
    if rows == "all":
        return
    _check_row_selection("rows", rows, grid)


def _check_row_selection(key: str, rows: Mapping[str, Any], grid: Mapping[str, Any]) -> None:
    """A mapping row id -> subsets of N and gamma (``rows``, ``ablation.rows``): every id a
    grid row's, every value one of that row's."""
    for row_id, subset in rows.items():
        if row_id not in grid:
            raise ConfigError(f"config key '{key}.{row_id}': no grid row with that id; "
                              f"allowed: {sorted(grid)}")
        for sub in ("N", "gamma"):
            extra = sorted(set(subset.get(sub, [])) - set(grid[row_id][sub]))
            if extra:
                raise ConfigError(f"config key '{key}.{row_id}.{sub}' = {extra!r}: not in "
                                  f"grid row {row_id}, whose {sub} are {grid[row_id][sub]}")


#: the variant id of the default sweep (granflow.studies.ablation.BASELINE)
ABLATION_BASELINE = "default"


def _check_ablation(config: Mapping[str, Any]) -> None:
    """The ablation's variants: ids unique and not the default sweep's; a knob each; the
    flow-rule chains (when a variant asks for them) on an hstop.grid row, at its theta and
    at Gamma = 0."""
    abl = config.get("ablation")
    if not abl:
        return
    ids = [v["id"] for v in abl.get("variants", [])]
    for i, v in enumerate(abl.get("variants", [])):
        if v["id"] == ABLATION_BASELINE or ids.count(v["id"]) > 1:
            raise ConfigError(f"config key 'ablation.variants[{i}].id' = {v['id']!r}: ids must "
                              f"be unique and not {ABLATION_BASELINE!r} (the default sweep's); "
                              f"ids: {ids}")
        knobs = sorted(set(v) - {"id", "parts"})
        if not knobs:
            raise ConfigError(f"config key 'ablation.variants[{i}]' ({v['id']!r}): sets no "
                              "knob; allowed knobs: ['coverage', 'dt', 'floor', "
                              "'torsion_torque']")
    flow = abl.get("flowrule", {})
    if not flow.get("theta"):  # the default sweep's flow-rule chains are always compared
        return
    grid = {row["id"]: row for row in config["hstop"]["grid"]}
    if flow["row"] not in grid:
        raise ConfigError(f"config key 'ablation.flowrule.row' = {flow['row']!r}: no "
                          f"hstop.grid row with that id; allowed: {sorted(grid)} (or "
                          "ablation.flowrule.theta: [] for no flow-rule chains)")
    row = grid[flow["row"]]
    extra = [t for t in flow["theta"] if t not in row["theta"]]
    if extra:
        raise ConfigError(f"config key 'ablation.flowrule.theta' = {extra!r}: not in "
                          f"hstop.grid row {row['id']}, whose theta are {row['theta']}")
    if 0 not in row["gamma"]:
        raise ConfigError(f"config key 'ablation.flowrule.row' = {flow['row']!r}: the chains "
                          f"run at Gamma = 0, not in that row's gamma {row['gamma']}")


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


def result_subset(subset: Mapping[str, Any]) -> dict[str, Any]:
    """A scene's config subset (:func:`granflow.model.sweep.scene_config_subset`) without
    the keys that change no result, numbers normalised
    (:func:`granflow.core.schema.result_part`): what a reduce rule records, so that a
    renamed row, a log frequency or a disk limit reruns no reduction."""
    out = core_schema.result_part({k: v for k, v in subset.items() if k != "grid_row"})
    if "grid_row" in subset:
        out["grid_row"] = core_schema.result_part(subset["grid_row"],
                                                  core_schema.node("grid")["items"])
    return out


#: the project's own directory (a source checkout: src/granflow/model/ -> the root)
PROJECT_ROOT = Path(__file__).resolve().parents[3]


def project_presets() -> Path:
    """The project's ``config/presets`` -- where the workflow looks, whatever the config file."""
    for root in (PROJECT_ROOT, Path.cwd()):
        if (root / "config" / "presets").is_dir():
            return root / "config" / "presets"
    return PROJECT_ROOT / "config" / "presets"


def _default_design(presets_dir: Path) -> dict[str, Any]:
    """``grid`` and ``hstop.grid`` of the project's default config (beside ``presets_dir``)."""
    path = Path(presets_dir).parent / "config.yaml"
    if not path.is_file():
        return {}
    default = coerce(read_yaml(path))
    return {"grid": default.get("grid"),
            "hstop_grid": (default.get("hstop") or {}).get("grid")}


def own_design(user_config: Mapping[str, Any], presets_dir: str | Path) -> dict[str, Any]:
    """The preset's row selections where they apply, for a user's own ``grid``.

    A preset's ``rows`` (and ``hstop.rows``) select rows of the default design, the
    ``grid`` (and ``hstop.grid``) of ``config/config.yaml``. With a grid of one's own
    (any other list of rows), every row of it runs unless ``rows`` is set in the user's
    config; and the default h_stop cases, which belong to the default grid, run only when
    asked for: a ``hstop.grid`` of one's own, or ``hstop.rows`` set by the user. Returns
    the keys to lay over the preset (empty for the default design).
    """
    default = _default_design(Path(presets_dir))
    user = coerce(dict(user_config))
    out: dict[str, Any] = {}
    if not default:
        return out
    hs = user.get("hstop") or {}
    own_grid = "grid" in user and user["grid"] != default["grid"]
    own_hstop = "grid" in hs and hs["grid"] != default["hstop_grid"]
    if own_grid:
        out["rows"] = "all"  # the user's own rows (if any) replace it, not merge into it
    if own_hstop:
        out["hstop"] = {"rows": "all"}
    elif own_grid:
        out["hstop"] = {"rows": "all"}
        if "rows" not in hs:  # the default h_stop cases belong to the default grid
            out["hstop"]["grid"] = []
    # the ablation's default rows and flow-rule chains name rows of the default design
    abl = user.get("ablation") or {}
    if own_grid:
        for key in ("rows", "gravity_rows"):
            if key not in abl:
                out.setdefault("ablation", {})[key] = {}
    if (own_hstop or own_grid) and "flowrule" not in abl:
        out.setdefault("ablation", {})["flowrule"] = {"theta": []}
    return out


def resolve(user_config: Mapping[str, Any], presets_dir: str | Path) -> dict[str, Any]:
    """Merge the preset named by ``fidelity`` under ``user_config`` and validate.

    With a ``grid`` of one's own the preset's row selections do not apply
    (:func:`own_design`).
    """
    user_config = coerce(dict(user_config))  # nested --config strings before the merge
    fidelity = user_config.get("fidelity", "quick")
    if not isinstance(fidelity, str):
        raise ConfigError(f"config key 'fidelity' = {fidelity!r}: must be a preset name")
    preset = deep_merge(load_preset(fidelity, presets_dir), own_design(user_config, presets_dir))
    merged = deep_merge(preset, user_config)
    named = sweep.named_seeds(user_config)
    if named is not None:  # a seed the user named is the run's only one
        merged["seeds"] = named
    for key, value in own_design(user_config, presets_dir).get("hstop", {}).items():
        if key == "grid":  # the default h_stop grid inherited from config/config.yaml
            merged["hstop"]["grid"] = value
    merged["fidelity"] = fidelity
    return validate(merged)


def load(config_file: str | Path, presets_dir: str | Path | None = None,
         overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Read a config file (and optional overrides) and resolve it as the workflow does.

    As ``snakemake --configfile FILE`` does, FILE is laid over the project's
    ``config/config.yaml`` (unless it is that file) and the presets are the project's
    ``config/presets`` (:func:`project_presets`), wherever FILE lives; ``presets_dir``
    overrides that (and then FILE stands alone).
    """
    config_file = Path(config_file)
    user = read_yaml(config_file)
    if presets_dir is None:
        presets = project_presets()
        base = presets.parent / "config.yaml"
        if base.is_file() and not _same(base, config_file):
            user = deep_merge(read_yaml(base), user)
    else:
        presets = Path(presets_dir)
    if overrides:
        user = deep_merge(user, overrides)
    return resolve(user, presets)


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False
