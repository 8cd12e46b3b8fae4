"""The fits as a labelled xarray Dataset: built from ``(condition, FitResult)`` pairs,
selected, read back, and written as ``fits.nc`` and ``fits.csv`` (made from the Dataset).

Layout (:func:`fits_dataset`): dimensions ``fit`` (one per FitResult, in the order of the
analysis) and ``parameter`` (every fitted parameter, with ``units`` and ``unit_meaning``
from the law registry :mod:`granflow.analysis.laws`); per fit the coordinates ``law``,
``condition`` (display text) and the condition's numbers ``theta`` (degree), ``n_paper``,
``gamma``, ``lambda_over_d`` (NaN where a fit has none) and texts ``regime``,
``temperature``, ``hstop_eff``, ``scene``. Figures select with :func:`select_fits` (or
``ds.where``/``ds.sel``) and rebuild a FitResult with :func:`fit_at`.
"""

from __future__ import annotations

import json
import math
from typing import Any, Sequence

import numpy as np
import xarray as xr

from granflow import __version__
from granflow.analysis.fit_table import fit_rows, write_fits_csv
from granflow.analysis.fits import FitResult
from granflow.analysis.laws import parameter_units
from granflow.core import paper_values as paper
from granflow.core.paper_values import Condition
from granflow.core.provenance import write_dataset

__all__ = ["fits_dataset", "froude_of", "theta_c_of", "fit_at", "fit_pairs", "select_fits",
           "table_rows_of", "write_fits", "load_fits", "NUMERIC_COORDS", "TEXT_COORDS"]

Pair = tuple[str, FitResult]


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
TEXT_COORDS = (("regime", "regime"), ("T", "temperature"), ("hstop_eff", "hstop_eff"))
_FROUDE = "froude_"


def _items(cond: str) -> dict[str, Any]:
    """A condition's items, keys lower-cased (a plain string is parsed)."""
    if isinstance(cond, Condition):
        return {k.lower(): v for k, v in cond.items_.items()}
    return paper.parse_condition(cond)


def fits_dataset(pairs: Sequence[Pair], attrs: dict[str, Any] | None = None,
                 froude: xr.Dataset | None = None, theta_c_fit_index: int = -1
                 ) -> xr.Dataset:
    """The fits as a labelled Dataset (what ``fits.nc`` holds and ``fits.csv`` is made of).

    Dimensions ``fit`` (one per FitResult, in the order of the analysis) and ``parameter``
    (every fitted parameter; coordinates ``units`` and ``unit_meaning`` from the law
    registry). Per (fit, parameter): ``value``, ``std`` (NaN when the fit failed or the
    parameter is not the fit's), ``paper_value``, ``rel_deviation`` and ``order`` (the
    parameter's place in the fit, -1 if not the fit's). Per fit: coordinates ``law`` (the
    registry key), ``condition`` (display text), the numbers ``theta`` (degree), ``n_paper``,
    ``gamma``, ``lambda_over_d`` (NaN where the condition has none), ``regime``,
    ``temperature``, ``hstop_eff``, ``scene`` (text, "" where none), ``unsteady``;
    variables ``fit_name``, ``converged``, ``status``, ``message``, ``n_points``, ``r2``,
    ``extra`` and ``condition_items`` (JSON). Select with :func:`select_fits`.

    ``froude``: the per-scene table of Eqs. 5-6 (:func:`froude_table`), stored with a
    ``froude_`` prefix on dimension ``froude_scene`` (read back with :func:`froude_of`);
    ``theta_c_fit_index``: which fit gives θc (attribute, -1 for none).
    """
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
    per = "units per parameter: the parameter's units coordinate (degree, or 1 as " \
          "unit_meaning says)"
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
        "status": ("fit", np.array(["ok" if f.converged else
                                    f"failed: {f.message or 'no reason given'}"
                                    for f in fitv], dtype=str),
                   {"long_name": "ok or failed: <reason>"}),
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
    ds = xr.Dataset(data, coords=coords)
    if froude is not None:
        ft = froude.rename({v: _FROUDE + v for v in list(froude.variables)})
        ds = ds.merge(ft)
    extra = dict(attrs or {})
    versions = set()
    try:  # the LIGGGHTS version(s) of the scenes behind the fits
        for prov in json.loads(extra.get("scene_provenance", "{}") or "{}").values():
            versions.add(str(prov.get("liggghts_version", "")))
    except (ValueError, AttributeError):
        pass
    ds.attrs.update({"title": "granflow fits of the paper's laws",
                     "granflow_version": __version__,
                     "liggghts_version": "; ".join(sorted(versions - {""})),
                     "theta_c_fit": int(theta_c_fit_index), **extra})
    return ds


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
    order = ds["order"].values[k]
    names = [str(ds["parameter"].values[j]) for j in np.argsort(order) if order[j] >= 0]
    j = {str(p): i for i, p in enumerate(ds["parameter"].values)}
    converged = bool(ds["converged"].values[k])
    params = {p: float(ds["value"].values[k, j[p]]) if converged else math.nan for p in names}
    stds = {p: float(ds["std"].values[k, j[p]]) if converged else math.nan for p in names}
    extra = json.loads(str(ds["extra"].values[k]))
    extra = {key: (math.nan if v is None else v) for key, v in extra.items()}
    return FitResult(name=str(ds["fit_name"].values[k]), params=params, stds=stds,
                     converged=converged, message=str(ds["message"].values[k]),
                     n_points=int(ds["n_points"].values[k]), r2=float(ds["r2"].values[k]),
                     extra=extra)


def _condition_at(ds: xr.Dataset, k: int) -> Condition:
    return Condition.shown_as(str(ds["condition"].values[k]),
                              json.loads(str(ds["condition_items"].values[k])))


def fit_pairs(ds: xr.Dataset) -> list[Pair]:
    """The ``(condition, FitResult)`` pairs of a fits Dataset (covariances dropped)."""
    return [(_condition_at(ds, k), fit_at(ds, k)) for k in range(ds.sizes["fit"])]


def select_fits(ds: xr.Dataset, law: str, **match: Any) -> xr.Dataset:
    """The fits of ``law`` whose coordinates (``scene``, ``gamma``, ``temperature`` ...; a
    number compared as a number) or, for other keys, extras equal ``match``."""
    mask = ds["law"].values == law
    for key, want in match.items():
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
    def cell(x: float) -> float | str:
        return float(x) if math.isfinite(x) else ""

    rows = []
    pnames = [str(p) for p in ds["parameter"].values]
    for k in range(ds.sizes["fit"]):
        order = ds["order"].values[k]
        for j in [j for j in np.argsort(order, kind="stable") if order[j] >= 0]:
            rows.append({"parameter": pnames[j], "condition": str(ds["condition"].values[k]),
                         "value": cell(ds["value"].values[k, j]),
                         "std": cell(ds["std"].values[k, j]),
                         "n_points": int(ds["n_points"].values[k]),
                         "paper_value": cell(ds["paper_value"].values[k, j]),
                         "rel_deviation": cell(ds["rel_deviation"].values[k, j]),
                         "status": str(ds["status"].values[k])})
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
        return ds.load()
