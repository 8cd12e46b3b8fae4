"""The fits as a labelled xarray Dataset: built from ``(condition, FitResult)`` pairs,
selected, read back, and written as ``fits.nc`` and ``fits.csv`` (made from the Dataset).

Layout (:func:`fits_dataset`): dimensions ``fit`` (one per FitResult, in the order of the
analysis) and ``parameter`` (every fitted parameter, with ``units`` and ``unit_meaning``
from the law registry :mod:`granflow.analysis.laws`); per fit the coordinates ``law``,
``condition`` (display text) and the condition's numbers ``theta`` (degree), ``n_paper``,
``gamma``, ``lambda_over_d`` (NaN where a fit has none) and texts ``regime``,
``temperature``, ``hstop_eff``, ``scene``. Figures select with :func:`select_fits` (or
``ds.where``/``ds.sel``) and rebuild a FitResult with :func:`fit_at`.

Realizations (:func:`combine_realizations`): the fits of every seed are matched by law,
condition and scene (its name without the ``/seed~K`` part, :func:`base_scene`); ``value`` is
the mean over the seeds whose fit converged, ``stderr`` its standard error (std / sqrt(n),
NaN with fewer than 2), ``std`` = ``fit_stderr`` the fits' own one-sigma error (mean over
seeds), ``value_per_seed(fit, parameter, seed)``, ``converged_per_seed(fit, seed)``,
``n_realizations(fit)``; ``verdict(fit, parameter)`` and ``band_low``/``band_high`` from the
registry's band (:class:`granflow.analysis.laws.Band`). Units: a variable whose parameters
share one unit carries it as ``units``; ``value``, ``std``, ... hold parameters of several
units and carry theirs in the per-parameter coordinate ``units`` (CF: ``ancillary
variables``-style, named in each variable's ``comment``).
"""

from __future__ import annotations

import json
import math
import re
import warnings
from dataclasses import dataclass, replace
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow import __version__
from granflow.analysis import applicable, laws
from granflow.analysis.fit_table import band_text, fit_rows, write_fits_csv
from granflow.analysis.fitting import FitResult
from granflow.analysis.laws import parameter_units
from granflow.core import paper_values as paper
from granflow.core.paper_values import Condition
from granflow.core.provenance import text_labels, write_dataset

__all__ = ["fits_dataset", "froude_of", "theta_c_of", "fit_at", "fit_pairs", "select_fits",
           "table_rows_of", "write_fits", "load_fits", "NUMERIC_COORDS", "TEXT_COORDS",
           "Realizations", "combine_realizations", "base_scene", "xi_points_of", "xi_points"]

Pair = tuple[str, FitResult]
#: the seed label of a realization whose seed no dataset records
SEED_UNKNOWN = -1
_SEED_PART = re.compile(r"/seed~-?\d+$")


def base_scene(name: str) -> str:
    """A scene's name without its last ``/seed~K`` part: the same scene of every seed."""
    return _SEED_PART.sub("", str(name))


@dataclass(frozen=True)
class Realizations:
    """The per-seed fits behind combined pairs: ``per_fit[k][s]`` is the FitResult of fit k
    for ``seeds[s]`` (None where that seed has no such fit)."""

    seeds: tuple[int, ...]
    per_fit: tuple[tuple[FitResult | None, ...], ...]


def _key(cond: str, fit: FitResult) -> tuple[str, str, str]:
    items = {k: v for k, v in (cond.items_ if isinstance(cond, Condition)
                               else paper.parse_condition(cond)).items()
             if str(k).lower() != "unsteady"}
    return (str(fit.extra.get("key", fit.name)), str(Condition(items)),
            base_scene(fit.extra.get("scene", "")))


def _mean(values: Sequence[float]) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(np.nanmean(values)) if len(values) else math.nan


def _combined(fits: Sequence[FitResult | None], seeds: Sequence[int]) -> FitResult:
    """One FitResult for a law over the seeds: the mean of the converged ones."""
    have = [(s, f) for s, f in zip(seeds, fits) if f is not None]
    conv = [f for _, f in have if f.converged]
    first = conv[0] if conv else have[0][1]
    extra = dict(first.extra)
    if "scene" in extra:
        extra["scene"] = base_scene(extra["scene"])
    if len(have) == 1:
        return replace(first, extra=extra)
    if not conv:
        msgs = list(dict.fromkeys(f.message for _, f in have))
        msg = msgs[0] if len(msgs) == 1 else "; ".join(
            f"seed {s}: {f.message}" for s, f in have)
        return replace(first, message=msg, extra=extra,
                       n_points=int(sum(f.n_points for _, f in have)))
    failed = {str(s): f.message for s, f in have if not f.converged}
    if failed:
        extra["failed_seeds"] = failed
    return FitResult(name=first.name,
                     params={p: _mean([f.params[p] for f in conv]) for p in first.params},
                     stds={p: _mean([f.stds[p] for f in conv]) for p in first.params},
                     converged=True, message="",
                     n_points=int(sum(f.n_points for _, f in have)),
                     r2=_mean([f.r2 for f in conv]), extra=extra)


def combine_realizations(per_seed: Mapping[int, Sequence[Pair]]
                         ) -> tuple[list[Pair], Realizations]:
    """The pairs of every seed, matched by law, condition and scene (:func:`base_scene`),
    combined: per matched fit the mean of the seeds whose fit converged (a seed's failure
    kept in ``extra["failed_seeds"]``; all failed: the failure, one message per seed when
    they differ). The order is the first seed's, fits only other seeds have appended."""
    seeds = tuple(sorted(per_seed))
    order: list[tuple[str, str, str]] = []
    table: dict[tuple[str, str, str], list[FitResult | None]] = {}
    conds: dict[tuple[str, str, str], str] = {}
    for s_i, seed in enumerate(seeds):
        seen: dict[tuple[str, str, str], int] = {}
        for cond, fit in per_seed[seed]:
            base = _key(cond, fit)
            seen[base] = seen.get(base, 0) + 1
            key = (*base[:2], f"{base[2]}#{seen[base]}")
            if key not in table:
                order.append(key)
                table[key] = [None] * len(seeds)
            if key not in conds or (fit.converged and not any(
                    f is not None and f.converged for f in table[key])):
                conds[key] = cond  # the condition of the first seed whose fit converged
            table[key][s_i] = fit
    pairs = [(conds[k], _combined(table[k], seeds)) for k in order]
    return pairs, Realizations(seeds, tuple(tuple(table[k]) for k in order))


def same(a: Any, b: Any) -> bool:
    """Equal, numbers compared as numbers (relative 1e-9)."""
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items() if k != "covariance"}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    return x


#: condition items that are numeric coordinates of the fits Dataset: (item, coordinate,
#: units, long name); NaN where a fit's condition has no such item
NUMERIC_COORDS = (("theta", "theta", "degree", "tilt angle theta"),
                  ("N", "n_paper", "1", "number of beads N of the paper's Table 2"),
                  ("gamma", "gamma", "1", "relative acceleration Gamma = a omega^2 / g"),
                  ("lambda_over_d", "lambda_over_d", "1", "bed bead diameter lambda / d"))
#: condition items (or extras) that are text coordinates: (item, coordinate)
TEXT_COORDS = (("regime", "regime"), ("T", "temperature"), ("hstop_eff", "hstop_eff"),
               ("height", "height"))
_FROUDE = "froude_"
#: the comment of a variable whose parameters carry their units in the ``units`` coordinate
_PER_PARAMETER = ("units per parameter: the parameter's units coordinate (degree, or 1 as "
                  "unit_meaning says)")


def _items(cond: str) -> dict[str, Any]:
    """A condition's items, keys lower-cased (a plain string is parsed)."""
    if isinstance(cond, Condition):
        return {k.lower(): v for k, v in cond.items_.items()}
    return paper.parse_condition(cond)


def fits_dataset(pairs: Sequence[Pair], attrs: dict[str, Any] | None = None,
                 froude: xr.Dataset | None = None, theta_c_fit_index: int = -1,
                 realizations: Realizations | None = None,
                 xi_points: xr.Dataset | None = None) -> xr.Dataset:
    """The fits as a labelled Dataset (what ``fits.nc`` holds and ``fits.csv`` is made of).

    Dimensions ``fit`` (one per FitResult, in the order of the analysis) and ``parameter``
    (every fitted parameter; coordinates ``units`` and ``unit_meaning`` from the law
    registry). Per (fit, parameter): ``value``, ``std`` (NaN when the fit failed or the
    parameter is not the fit's), ``paper_value``, ``rel_deviation`` and ``order`` (the
    parameter's place in the fit, -1 if not the fit's). Per fit: coordinates ``law`` (the
    registry key), ``condition`` (display text), the numbers ``theta`` (degree), ``n_paper``,
    ``gamma``, ``lambda_over_d`` (NaN where the condition has none), ``regime``,
    ``temperature``, ``hstop_eff``, ``height`` (Eq. 1's h_stop: measured or N), ``scene``
    (text, "" where none), ``unsteady``;
    variables ``fit_name``, ``converged``, ``status``, ``message``, ``n_points``, ``r2``,
    ``extra`` and ``condition_items`` (JSON). Select with :func:`select_fits`.

    ``froude``: the per-scene table of Eqs. 5-6 (:func:`froude_table`), stored with a
    ``froude_`` prefix on dimension ``froude_scene`` (read back with :func:`froude_of`);
    ``theta_c_fit_index``: which fit gives θc (attribute, -1 for none).
    ``realizations``: the per-seed fits behind ``pairs`` (:func:`combine_realizations`;
    default: ``pairs`` are one realization of an unrecorded seed): dimension ``seed`` and the
    variables of the module docstring. ``xi_points``: Fig. 10's points (:func:`xi_points_of`),
    merged on dimension ``xi_point``.
    """
    names, grids, order = _parameter_grids(pairs)
    fitv = [f for _, f in pairs]
    coords = _fit_coords(pairs, names)
    data = _fit_variables(pairs, grids, order)
    real = realizations or Realizations((SEED_UNKNOWN,), tuple((f,) for f in fitv))
    data.update(_seed_variables(real, names, fitv, grids["value"], grids["paper_value"],
                                order))
    data["fit_stderr"] = (("fit", "parameter"), grids["std"],
                          {"long_name": "the fit's own one-sigma error (mean over the "
                                        "realizations; the same as std)",
                           "comment": _PER_PARAMETER})
    coords["seed"] = ("seed", np.array(real.seeds, dtype=np.int64),
                      {"long_name": "realization: the seed of the scenes' beds and packs "
                                    f"({SEED_UNKNOWN}: not recorded)"})
    ds = xr.Dataset(data, coords=coords)
    if xi_points is not None:
        ds = ds.merge(xi_points)
    if froude is not None:
        ft = froude.rename({v: _FROUDE + v for v in list(froude.variables)})
        ds = ds.merge(ft)
    ds.attrs.update({"title": "granflow fits of the paper's laws",
                     "granflow_version": __version__,
                     "liggghts_version": "; ".join(sorted(_liggghts_versions(attrs))),
                     "theta_c_fit": int(theta_c_fit_index), **dict(attrs or {})})
    return ds


def _parameter_grids(pairs: Sequence[Pair]
                     ) -> tuple[list[str], dict[str, np.ndarray], np.ndarray]:
    """Every fitted parameter in the order met, the (fit, parameter) grids of ``value``,
    ``std``, ``paper_value`` and ``rel_deviation`` (NaN where not the fit's), and ``order``
    (the parameter's place in the fit's rows, -1 if not the fit's)."""
    rows = [fit_rows(f, c) for c, f in pairs]
    names: list[str] = []
    for c, f in pairs:
        names += [p for p in f.params if p not in names]
    nf, npar = len(pairs), len(names)
    col = {p: j for j, p in enumerate(names)}
    grids = {k: np.full((nf, npar), np.nan) for k in ("value", "std", "paper_value",
                                                      "rel_deviation")}
    order = np.full((nf, npar), -1, dtype=np.int64)
    for k, fit_rows_k in enumerate(rows):
        for pos, r in enumerate(fit_rows_k):
            j = col[str(r["parameter"])]
            order[k, j] = pos
            for v in grids:
                grids[v][k, j] = np.nan if r[v] == "" else float(r[v])
    return names, grids, order


def _fit_coords(pairs: Sequence[Pair], names: Sequence[str]) -> dict[str, Any]:
    """The per-parameter and per-fit coordinates of :func:`fits_dataset`."""
    items = [_items(c) for c, _ in pairs]
    fitv = [f for _, f in pairs]

    def numeric(item: str, extra_key: str) -> np.ndarray:
        out = []
        for it, f in zip(items, fitv):
            v = it.get(item.lower(), f.extra.get(extra_key))
            out.append(float(v) if isinstance(v, (int, float)) and not isinstance(v, bool)
                       else np.nan)
        return np.array(out, float)

    def text(item: str, extra_key: str) -> np.ndarray:
        return np.array([str(it.get(item.lower(), f.extra.get(extra_key, "")) or "")
                         for it, f in zip(items, fitv)], dtype=str)

    coords: dict[str, Any] = {
        "parameter": ("parameter", np.array(names, dtype=str),
                      {"long_name": "fitted parameter (granflow.analysis.laws.PARAMETERS)"}),
        "units": ("parameter", np.array([parameter_units(p)[0] for p in names], dtype=str),
                  {"long_name": "UDUNITS units of value, std and paper_value of this "
                                "parameter"}),
        "unit_meaning": ("parameter", np.array([parameter_units(p)[1] for p in names],
                                               dtype=str),
                         {"long_name": "what a dimensionless value is measured in"}),
        "law": ("fit", np.array([str(f.extra.get("key", "")) for f in fitv], dtype=str),
                {"long_name": "law fitted (granflow.analysis.laws key)"}),
        "condition": ("fit", np.array([str(c) for c, _ in pairs], dtype=str),
                      {"long_name": "conditions of the fit (display text)"}),
        "scene": ("fit", np.array([str(f.extra.get("scene", "")) for f in fitv], dtype=str),
                  {"long_name": "scene of a per-scene fit ('' for a fit over scenes)"}),
        "unsteady": ("fit", np.array([int(bool(it.get("unsteady", False))) for it in items],
                                     dtype=np.int8),
                     {"long_name": "1 if the fit's scene was not steady", "units": "1"}),
    }
    for item, name, units, ln in NUMERIC_COORDS:
        coords[name] = ("fit", numeric(item, name), {"units": units, "long_name": ln})
    for item, name in TEXT_COORDS:
        coords[name] = ("fit", text(item, name), {"long_name": f"condition item {item}"})
    return coords


def _fit_variables(pairs: Sequence[Pair], grids: Mapping[str, np.ndarray], order: np.ndarray
                   ) -> dict[str, Any]:
    """The (fit, parameter) and per-fit variables of :func:`fits_dataset` (the variables over
    the realizations are :func:`_seed_variables`)."""
    fitv = [f for _, f in pairs]
    per = _PER_PARAMETER
    data = {
        "value": (("fit", "parameter"), grids["value"],
                  {"long_name": "fitted value (NaN when the fit failed)", "comment": per}),
        "std": (("fit", "parameter"), grids["std"],
                {"long_name": "one-sigma uncertainty from the covariance", "comment": per}),
        "paper_value": (("fit", "parameter"), grids["paper_value"],
                        {"long_name": "value the paper reports (granflow.core.paper_values)",
                         "comment": per}),
        "rel_deviation": (("fit", "parameter"), grids["rel_deviation"],
                          {"long_name": "(value - paper_value) / paper_value", "units": "1"}),
        "order": (("fit", "parameter"), order,
                  {"long_name": "place of the parameter in the fit's rows of fits.csv, -1 if "
                                "not the fit's"}),
        "fit_name": ("fit", np.array([f.name for f in fitv], dtype=str),
                     {"long_name": "name of the fit"}),
        "converged": ("fit", np.array([int(f.converged) for f in fitv], dtype=np.int8),
                      {"long_name": "1 if converged", "units": "1"}),
        "status": ("fit", np.array([applicable.status(f.converged, f.message)
                                    for f in fitv], dtype=str),
                   {"long_name": "ok, failed: <reason>, or not applicable to this grid: "
                                 "<why> (the study's grid cannot feed the law; not a "
                                 "failure)"}),
        "applicable": ("fit", np.array([int(not applicable.is_not_applicable(f.message))
                                        for f in fitv], dtype=np.int8),
                       {"long_name": "1 if the study's grid can feed the fit's law",
                        "units": "1"}),
        "message": ("fit", np.array([f.message for f in fitv], dtype=str),
                    {"long_name": "reason of a failure"}),
        "n_points": ("fit", np.array([int(f.n_points) for f in fitv], dtype=np.int64),
                     {"long_name": "data points used", "units": "1"}),
        "r2": ("fit", np.array([f.r2 if f.converged else np.nan for f in fitv], float),
               {"long_name": "coefficient of determination in the fit's space", "units": "1"}),
        "extra": ("fit", np.array([json.dumps(_jsonable(f.extra), sort_keys=True)
                                   for f in fitv], dtype=str),
                  {"long_name": "law-specific information, JSON"}),
        "condition_items": ("fit", np.array([json.dumps(_jsonable(
            dict(c.items_) if isinstance(c, Condition) else _items(c))) for c, _ in pairs],
            dtype=str), {"long_name": "items of the condition, JSON (numbers as numbers)"}),
    }
    return data


def _liggghts_versions(attrs: Mapping[str, Any] | None) -> set[str]:
    """The LIGGGHTS version(s) of the scenes behind the fits (attribute ``scene_provenance``)."""
    versions = set()
    try:
        for prov in json.loads(dict(attrs or {}).get("scene_provenance", "{}") or "{}").values():
            versions.add(str(prov.get("liggghts_version", "")))
    except (ValueError, AttributeError):
        pass
    return versions - {""}


def _seed_variables(real: Realizations, names: Sequence[str], fitv: Sequence[FitResult],
                    value: np.ndarray, paper_value: np.ndarray, order: np.ndarray
                    ) -> dict[str, Any]:
    """value_per_seed, converged_per_seed, n_realizations, stderr, fit_stderr, verdict and
    the band limits (module docstring)."""
    nf, npar, ns = len(fitv), len(names), len(real.seeds)
    per = np.full((nf, npar, ns), np.nan)
    conv = np.zeros((nf, ns), dtype=np.int8)
    for k, row in enumerate(real.per_fit):
        for s_i, f in enumerate(row):
            if f is None or not f.converged:
                continue
            conv[k, s_i] = 1
            for j, p in enumerate(names):
                if p in f.params:
                    per[k, j, s_i] = f.params[p]
    n_ok = np.sum(np.isfinite(per), axis=-1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        sd = np.nanstd(per, axis=-1, ddof=1)
    stderr = np.where(n_ok >= 2, sd / np.sqrt(np.maximum(n_ok, 1)), np.nan)
    verdict = np.full((nf, npar), "", dtype=object)
    lo, hi = np.full((nf, npar), np.nan), np.full((nf, npar), np.nan)
    for k, f in enumerate(fitv):
        for j, p in enumerate(names):
            if order[k, j] < 0:
                continue
            verdict[k, j] = laws.verdict(p, value[k, j], paper_value[k, j], f.converged,
                                         f.message)
            band = laws.band_of(p)
            if band is not None and math.isfinite(paper_value[k, j]):
                lo[k, j], hi[k, j] = band.limits(float(paper_value[k, j]))
    per_par = "units per parameter: the parameter's units coordinate"
    return {
        "value_per_seed": (("fit", "parameter", "seed"), per,
                           {"long_name": "fitted value of each realization (NaN where its "
                                         "fit failed)", "comment": per_par}),
        "converged_per_seed": (("fit", "seed"), conv,
                               {"long_name": "1 if the realization's fit converged",
                                "units": "1"}),
        "n_realizations": ("fit", conv.sum(axis=1).astype(np.int64),
                           {"long_name": "realizations whose fit converged (value is their "
                                         "mean)", "units": "1"}),
        "stderr": (("fit", "parameter"), stderr,
                   {"long_name": "standard error of value over realizations, std(ddof=1) / "
                                 "sqrt(n); NaN with fewer than 2", "comment": per_par}),
        "band_low": (("fit", "parameter"), lo,
                     {"long_name": "lower end of the band around paper_value "
                                   "(granflow.analysis.laws.Band)", "comment": per_par}),
        "band_high": (("fit", "parameter"), hi,
                      {"long_name": "upper end of the band around paper_value",
                       "comment": per_par}),
        "verdict": (("fit", "parameter"), verdict.astype(str),
                    {"long_name": "in band / out of band / failed: <why> / '' (no paper "
                                  "value)"}),
    }


def xi_points_of(per_seed: Mapping[int, Sequence[Pair]]) -> xr.Dataset:
    """Fig. 10's points: per realization and vibrated scene, ξ/d of Eq. 7 (and with slip)
    and δ/(βd) of Eq. 12 with β of that realization's Eq. 9 at the scene's θ (both
    temperatures), on dimension ``xi_point`` (coordinates ``gamma``, ``seed``, ``theta``,
    ``n_paper``, ``scene``, stored as ``xi_gamma`` ... beside the fits' coordinates of these
    names: read them back with :func:`xi_points`; NaN where the fit failed). ``in_fit``: the
    point's scene enters the power laws (the paper's left-out N excepted)."""
    rows: list[dict[str, Any]] = []
    for seed in sorted(per_seed):
        pairs = per_seed[seed]
        beta = {}
        for cond, f in pairs:
            if f.extra.get("key") == "eq9" and f.converged:
                beta[(round(float(_items(cond).get("theta", math.nan)), 9),
                      f.extra.get("temperature"))] = f.value("beta")
        left: dict[float, set[int]] = {}
        for cond, f in pairs:
            if f.extra.get("key") == "xi_power":
                left[round(float(_items(cond).get("theta", math.nan)), 9)] = set(
                    f.extra.get("n_paper_left_out", []))
        by_scene: dict[str, dict[str, Any]] = {}
        for cond, f in pairs:
            key = f.extra.get("key")
            if key not in ("eq7", "eq7_slip", "eq12"):
                continue
            it = _items(cond)
            r = by_scene.setdefault(str(f.extra.get("scene", "")), {
                "seed": seed, "scene": base_scene(f.extra.get("scene", "")),
                "gamma": float(it.get("gamma", math.nan)),
                "theta": float(it.get("theta", math.nan)),
                "n_paper": float(it.get("n", math.nan)),
                "steady": int(not it.get("unsteady", False))})
            r[key] = f
        for r in by_scene.values():
            th = round(r["theta"], 9)
            r["in_fit"] = int(int(r["n_paper"]) not in left.get(th, set())
                              if math.isfinite(r["n_paper"]) else 1)
            r["beta"] = {t: beta.get((th, t), math.nan) for t in ("total", "incoherent")}
            rows.append(r)

    def val(r: dict[str, Any], key: str, p: str, std: bool = False, scale: float = 1.0
            ) -> float:
        f = r.get(key)
        if f is None or not f.converged:
            return math.nan
        return (f.std(p) if std else f.value(p)) / scale

    def col(fn: Any) -> np.ndarray:
        return np.array([fn(r) for r in rows], float)

    one = {"units": "1"}
    data = {
        "xi_over_d": ("xi_point", col(lambda r: val(r, "eq7", "xi_over_d")),
                      {**one, "long_name": "xi/d of Eq. 7 (Fig. 10)"}),
        "xi_over_d_std": ("xi_point", col(lambda r: val(r, "eq7", "xi_over_d", True)),
                          {**one, "long_name": "one-sigma error of xi/d"}),
        "xi_slip_over_d": ("xi_point", col(lambda r: val(r, "eq7_slip", "xi_slip_over_d")),
                           {**one, "long_name": "xi/d of Eq. 7 with slip"}),
        "delta_over_beta_d": ("xi_point", col(lambda r: val(
            r, "eq12", "delta_over_d", scale=r["beta"]["total"])),
            {**one, "long_name": "delta/(beta d): Eq. 12's delta/d over beta of Eq. 9 "
                                 "(total T, Fig. 10)"}),
        "delta_over_beta_d_std": ("xi_point", col(lambda r: val(
            r, "eq12", "delta_over_d", True, scale=r["beta"]["total"])),
            {**one, "long_name": "one-sigma error of delta/(beta d) (beta held fixed)"}),
        "delta_over_beta_d_incoherent": ("xi_point", col(lambda r: val(
            r, "eq12", "delta_over_d", scale=r["beta"]["incoherent"])),
            {**one, "long_name": "delta/(beta d) with beta of Eq. 9 on the incoherent T"}),
        "in_fit": ("xi_point", np.array([r["in_fit"] for r in rows], dtype=np.int8),
                   {**one, "long_name": "1 if the scene enters the Fig. 10 power laws"}),
        "steady": ("xi_point", np.array([r["steady"] for r in rows], dtype=np.int8),
                   {**one, "long_name": "1 if the scene was steady"}),
    }
    coords = {
        "gamma": ("xi_point", col(lambda r: r["gamma"]),
                  {**one, "long_name": "relative acceleration Gamma of the point's scene"}),
        "seed": ("xi_point", np.array([r["seed"] for r in rows], dtype=np.int64),
                 {"long_name": "realization (seed) of the point"}),
        "theta": ("xi_point", col(lambda r: r["theta"]),
                  {"units": "degree", "long_name": "tilt angle theta"}),
        "n_paper": ("xi_point", col(lambda r: r["n_paper"]),
                    {**one, "long_name": "number of beads N of the paper's Table 2"}),
        "scene": ("xi_point", np.array([r["scene"] for r in rows], dtype=str),
                  {"long_name": "scene (name without its seed)"}),
    }
    # stored as xi_gamma, xi_seed, ... beside the fit coordinates of the same names
    return xr.Dataset(data, coords={f"{_XI}{c}": v for c, v in coords.items()})


_XI = "xi_"
_XI_COORDS = ("gamma", "seed", "theta", "n_paper", "scene")


def xi_points(ds: xr.Dataset) -> xr.Dataset | None:
    """Fig. 10's points stored in a fits Dataset, coordinates under their plain names
    (``gamma``, ``seed``, ``theta``, ``n_paper``, ``scene``), or None."""
    if "xi_point" not in ds.dims:
        return None
    names = [v for v in ds.variables if "xi_point" in ds[v].dims]
    return ds[names].rename({f"{_XI}{c}": c for c in _XI_COORDS if f"{_XI}{c}" in names})


def froude_of(ds: xr.Dataset) -> xr.Dataset | None:
    """The Eqs. 5-6 table stored in a fits Dataset (names as :func:`froude_table`), or None."""
    dim = _FROUDE + "scene"
    if dim not in ds.dims:
        return None
    names = [v for v in ds.variables if dim in ds[v].dims]
    return ds[names].rename({v: v[len(_FROUDE):] for v in names})


def theta_c_of(ds: xr.Dataset) -> FitResult | None:
    """The fit that gives θc, from a fits Dataset (None if the analysis had none)."""
    k = int(ds.attrs.get("theta_c_fit", -1))
    return fit_at(ds, k) if 0 <= k < ds.sizes["fit"] else None


def fit_at(ds: xr.Dataset, k: int) -> FitResult:
    """The FitResult of fit ``k`` of a fits Dataset (covariances are not stored)."""
    row = ds.isel(fit=k)
    order = row["order"].values
    pnames = row["parameter"].values.astype(str)
    names = [str(pnames[j]) for j in np.argsort(order) if order[j] >= 0]
    converged = bool(row["converged"])
    value, std = row["value"], row["std"]
    params = {p: float(value.sel(parameter=p)) if converged else math.nan for p in names}
    stds = {p: float(std.sel(parameter=p)) if converged else math.nan for p in names}
    extra = json.loads(str(row["extra"].values))
    extra = {key: (math.nan if v is None else v) for key, v in extra.items()}
    return FitResult(name=str(row["fit_name"].values), params=params, stds=stds,
                     converged=converged, message=str(row["message"].values),
                     n_points=int(row["n_points"]), r2=float(row["r2"]), extra=extra)


def _condition_at(ds: xr.Dataset, k: int) -> Condition:
    row = ds.isel(fit=k)
    return Condition.shown_as(str(row["condition"].values),
                              json.loads(str(row["condition_items"].values)))


def fit_pairs(ds: xr.Dataset) -> list[Pair]:
    """The ``(condition, FitResult)`` pairs of a fits Dataset (covariances dropped)."""
    return [(_condition_at(ds, k), fit_at(ds, k)) for k in range(ds.sizes["fit"])]


def select_fits(ds: xr.Dataset, law: str, **match: Any) -> xr.Dataset:
    """The fits of ``law`` whose coordinates (``scene``, ``gamma``, ``temperature`` ...; a
    number compared as a number; a scene name with or without its ``/seed~K``) or, for
    other keys, extras equal ``match``."""
    mask = ds["law"].values == law
    for key, want in match.items():
        if key == "scene":  # a scene of a realization is the same scene of every seed
            want = base_scene(want)
        if key in ds.coords and ds[key].dims == ("fit",):
            have = ds[key].values
            if isinstance(want, (int, float)) and not isinstance(want, bool):
                mask &= np.isclose(have.astype(float), float(want), rtol=1e-9, atol=1e-12)
            else:
                mask &= have.astype(str) == str(want)
        else:
            mask &= np.array([same(json.loads(str(e)).get(key), want)
                              for e in ds["extra"].values], dtype=bool)
    return ds.isel(fit=np.flatnonzero(mask))


def table_rows_of(ds: xr.Dataset) -> list[dict[str, object]]:
    """The rows of ``fits.csv`` (:data:`granflow.analysis.fit_table.COLUMNS`) from a fits
    Dataset: per fit, its parameters in order; empty cells where a value is NaN."""
    def cell(x: Any) -> float | str:
        x = float(x)
        return x if math.isfinite(x) else ""

    rows = []
    for k in range(ds.sizes["fit"]):
        row = ds.isel(fit=k)
        order = row["order"].values
        n_real = int(row["n_realizations"]) if "n_realizations" in row else int(
            row["converged"])
        for j in [j for j in np.argsort(order, kind="stable") if order[j] >= 0]:
            r = row.isel(parameter=j)
            name = str(r["parameter"].values)
            ref = cell(r["paper_value"])
            rows.append({"parameter": name, "condition": str(r["condition"].values),
                         "value": cell(r["value"]), "std": cell(r["std"]),
                         "n_points": int(r["n_points"]), "paper_value": ref,
                         "rel_deviation": cell(r["rel_deviation"]),
                         "status": str(r["status"].values),
                         "stderr_realizations": cell(r["stderr"]) if "stderr" in r else "",
                         "fit_stderr": cell(r["std"]), "n_realizations": n_real,
                         "band": band_text(name, None if ref == "" else ref),
                         "verdict": str(r["verdict"].values) if "verdict" in r else "",
                         "law": str(r["law"].values)})
    return rows


def write_fits(fits_or_pairs: xr.Dataset | Sequence[Pair], csv_path: str, nc_path: str,
               attrs: dict[str, Any] | None = None) -> None:
    """``fits.csv`` (:func:`table_rows_of`) and ``fits.nc``, both from the fits Dataset
    (made by :func:`fits_dataset` when given pairs)."""
    ds = fits_or_pairs if isinstance(fits_or_pairs, xr.Dataset) else \
        fits_dataset(fits_or_pairs, attrs)
    if attrs and isinstance(fits_or_pairs, xr.Dataset):
        ds = ds.assign_attrs(**attrs)
    write_fits_csv(table_rows_of(ds), csv_path)
    write_dataset(ds, nc_path)


def load_fits(path: str) -> xr.Dataset:
    """Read ``fits.nc`` back (loaded): the Dataset of :func:`fits_dataset`."""
    with xr.open_dataset(path) as ds:
        return text_labels(ds.load())
