"""Every dataset granflow writes, opened selectable by value: :func:`open_dataset`.

netCDF stores no multi-index, so a dataset read back has its records on a bare dimension
(``case``, ``fit``, ``chain`` ...) and ``sel(theta=28, gamma=0)`` raises. :func:`open_dataset`
reads one into memory and indexes each record dimension by its physical coordinates (a
pandas MultiIndex), whichever file it is (told by its dimensions, not its name):

* ``sweep.nc``: ``scene`` by theta, N, gamma, lambda_over_d, seed
  (:func:`granflow.reduce.collect.index_scenes`; the names stay as ``scene_name``);
* ``hstop.nc``: ``case`` by theta, gamma, lambda_over_d, seed (and protocol when the cases
  were searched by more than one);
* ``fits.nc``: ``fit`` by law, theta, n_paper, gamma, lambda_over_d, temperature,
  hstop_eff, height and scene (NaN or "" where a fit has none), ``xi_point`` by xi_theta, xi_gamma,
  xi_n_paper, xi_seed;
* ``phase.nc``: ``chain`` by theta, h_over_d, protocol, seed; ``point`` by point_theta,
  point_h_over_d, point_protocol;
* ``ladder.nc``: ``law`` by parameter and the condition's theta, n_paper, gamma,
  lambda_over_d (numbers parsed from the ``condition`` text, NaN where it has none),
  temperature, hstop_eff and ``variant`` (its other items, e.g. ``eq1=censored``; "" where
  none); the labels stay as ``law_name``; ``rung`` and ``seed`` are indexed already.

A dataset it does not know (a scene's ``profiles.nc``) is returned as read. The indexes are
for reading: ``ds.reset_index(list(ds.indexes))`` before writing one back to netCDF.
"""

from __future__ import annotations

import math
import os
from typing import Sequence

import numpy as np
import xarray as xr

from granflow.core.paper_values import parse_condition
from granflow.core.provenance import text_labels
from granflow.reduce import collect

__all__ = ["open_dataset", "index_dataset", "RECORD_INDEXES"]

#: record dimension -> the coordinates (in this order) that index it, where present
RECORD_INDEXES: dict[str, tuple[str, ...]] = {
    "case": ("theta", "gamma", "lambda_over_d", "seed"),
    "fit": ("law", "theta", "n_paper", "gamma", "lambda_over_d", "temperature", "hstop_eff",
            "height", "scene"),
    "xi_point": ("xi_theta", "xi_gamma", "xi_n_paper", "xi_seed"),
    "chain": ("theta", "h_over_d", "protocol", "seed"),
    "point": ("point_theta", "point_h_over_d", "point_protocol"),
}
#: ladder.nc's condition items made numeric coordinates of its ``law`` dimension
_LADDER_ITEMS = (("theta", "theta"), ("n", "n_paper"), ("gamma", "gamma"),
                 ("lambda_over_d", "lambda_over_d"))


def _on(ds: xr.Dataset, dim: str, names: Sequence[str]) -> list[str]:
    """The ``names`` that are 1-d variables of ``ds`` on ``dim``."""
    return [n for n in names if n in ds.variables and ds[n].dims == (dim,)]


def _with_coords(ds: xr.Dataset, dim: str, names: Sequence[str]) -> xr.Dataset:
    """``ds`` with the 1-d variables ``names`` on ``dim`` made coordinates."""
    data = [n for n in _on(ds, dim, names) if n not in ds.coords]
    return ds.set_coords(data) if data else ds


def _hstop_keys(ds: xr.Dataset) -> list[str]:
    keys = _on(ds, "case", RECORD_INDEXES["case"])
    if "protocol" in _on(ds, "case", ("protocol",)) and \
            np.unique(ds["protocol"].values.astype(str)).size > 1:
        keys.append("protocol")
    return keys


def _ladder_coords(ds: xr.Dataset) -> xr.Dataset:
    """ladder.nc's ``law`` with the condition's numbers and T as coordinates, the labels as
    ``law_name``."""
    items = [parse_condition(str(c)) for c in ds["condition"].values]

    def number(v: object) -> float:
        try:
            x = float(str(v))
        except ValueError:
            return math.nan
        return x

    coords = {name: ("law", np.array([number(it.get(key, "nan")) for it in items]))
              for key, name in _LADDER_ITEMS}
    coords["temperature"] = ("law", np.array([str(it.get("t", "")) for it in items]))
    coords["hstop_eff"] = ("law", np.array([str(it.get("hstop_eff", "")) for it in items]))
    known = {k for k, _ in _LADDER_ITEMS} | {"t", "hstop_eff"}
    coords["variant"] = ("law", np.array([", ".join(f"{k}={v}" for k, v in it.items()
                                                    if k not in known) for it in items]))
    coords["law_name"] = ("law", ds["law"].values.astype(str))
    return ds.assign_coords(coords).drop_vars("law")


def index_dataset(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with every record dimension it has indexed by its physical coordinates (the
    module docstring); dimensions already indexed, or without such coordinates, as they
    are."""
    scene = ds.indexes.get("scene")
    if "scene" in ds.variables and (scene is None or scene.nlevels == 1) and \
            _on(ds, "scene", collect.INDEX_COORDS) == list(collect.INDEX_COORDS):
        ds = collect.index_scenes(ds)
    if "rung" in ds.dims and "law" in ds.dims and "condition" in ds.variables:
        ds = _ladder_coords(ds)
        keys = ["parameter", *(n for _, n in _LADDER_ITEMS), "temperature", "hstop_eff",
                "variant"]
        ds = ds.set_index(law=_on(ds, "law", keys))
    for dim, names in RECORD_INDEXES.items():
        if dim not in ds.dims or dim in ds.indexes:
            continue
        keys = _hstop_keys(ds) if dim == "case" else _on(ds, dim, names)
        if keys:
            ds = _with_coords(ds, dim, keys).set_index({dim: keys})
    return ds


def open_dataset(path: str | os.PathLike) -> xr.Dataset:
    """One of granflow's datasets read into memory, selectable by value.

    Parameters
    ----------
    path : str or path-like
        ``sweep.nc``, ``hstop.nc``, ``fits.nc``, ``phase.nc``, ``ladder.nc`` (or any
        netCDF file: one granflow does not index is returned as read).

    Returns
    -------
    xarray.Dataset
        Its record dimensions indexed by their physical coordinates
        (:func:`index_dataset`): ``open_dataset("results/hstop/hstop.nc").sel(theta=28,
        gamma=0)``, ``open_dataset("results/fits/fits.nc").sel(law="eq1", gamma=0)``.
    """
    with xr.open_dataset(path, decode_times=False) as ds:  # simulated seconds stay seconds
        ds = text_labels(ds.load())
    return index_dataset(ds)
