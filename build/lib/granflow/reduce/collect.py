"""Gather every scene's ``profiles.nc`` into one sweep dataset (``results/sweep/sweep.nc``).

Sweep dataset contract
----------------------
Dimensions ``scene`` (one per profiles.nc), ``z`` (a common height grid), ``phase``.

Coordinates on ``scene``
    ``scene`` (str, the scene's directory name ``theta~24/N~12500/gamma~0/dl~0.333``, with
    its last ``/seed~K`` part when the run directory has one), ``theta`` (deg), ``N`` (the
    config's N, the paper's: Table 2's number of beads on its 20d x 100d base, the N the
    name, every label and fit condition use; ``sel(theta=20, N=62500)`` after
    :func:`index_scenes`), ``n_paper`` (the same numbers, the name the fits Dataset uses),
    ``gamma`` (Γ), ``lambda_over_d`` (λ/d),
    ``seed`` (the realization: the seed of the scene's bed and pack), ``regime``
    (``gravity`` / ``vibration``), ``row`` (the config's grid row id).
Per-scene scalars (on ``scene``)
    ``n_beads``: the flowing beads simulated (the scene's box is smaller than the paper's:
    ``n_beads`` = N × box area / 20d x 100d, rounded);
    ``h`` (m) and ``h_over_d``: free-surface height, the mean of the ``free_surface`` time
    series over the averaging window (``h_source`` = "free_surface"), or, without that series,
    the same definition on the φ profile (:func:`granflow.reduce.profiles.surface_of_phi`:
    where φ falls below half its median over the filled bins; "phi");
    ``h_std`` (m, its standard deviation over the window);
    ``v_s`` (m/s): the velocity at the free surface, v_x(z = h) of the profile (linear
    interpolation between the bin centres with mass; Eq. 7's v_s = v(H), Fig. 7's v_s);
    ``v_mean`` (m/s): depth-averaged velocity over the same layer, the mass-weighted mean of
    the vx profile over the bins with 0 < z <= h, Σ ρ v_x / Σ ρ (beads sunk between the bed
    spheres, z < 0, are not part of the layer of Eq. 4). A Bagnold profile (Eq. 4) gives
    v_mean / v_s = 3/5;
    ``v_s_top2d`` (m/s): the former surface velocity, mean of ``surface_vx`` over the
    averaging window (beads within 2d below the free surface; equal to the whole-pile mean
    for h <= 2d), kept for comparison and for the steady test;
    ``phi_bulk`` (1): mean φ of the bins with 2d < z < h − 2d (away from the bed and the
    dilute surface layer); NaN when that band holds no bin (h < 4d + one bin);
    ``steady`` (1/0, ``attrs["steady"]`` of the profiles.nc), ``steady_reason`` (str),
    ``simulated_time`` (s), ``n_window_samples`` (time-series samples in the window),
    ``bin_width`` (m).
Profiles on ``(scene, z)``
    ``phi, density, vx, vy, vz, T, sigma_xx, sigma_yy, sigma_zz, sigma_xz, shear_rate,
    vy_amplitude, vy_lag`` and ``vy_phase`` on ``(scene, phase, z)``: each scene's profile
    linearly interpolated in z onto the common grid (exact where the scenes share their bin
    centres, which they do at one ``bin_width``); NaN outside a scene's own bins. The grid is
    the union range of all scenes at the finest bin width, anchored on the first scene's bin
    centres. ``z_over_d`` is a coordinate on ``z``. Phases are the union of the scenes'
    phases (rounded to 1e-6 rad); a scene without a phase gets NaN there.
Attributes
    ``d`` (m, common to all scenes; scenes of different d are refused), ``density``
    (units in ``d_units``, ``density_units``: the convention of
    :data:`granflow.core.provenance.ATTRIBUTE_CONVENTION`, laid when written),
    ``granflow_version``, ``n_scenes``, ``sources`` (JSON list of the files read),
    ``scene_provenance`` (JSON: per scene, its seed, LIGGGHTS version, simulated time,
    steady verdict), ``definitions`` (the definitions above, short form).

The averaging window is [first_timestep, last_timestep] × dt of the profiles (the snapshots
the profiles average); time series are not copied into the sweep file.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import xarray as xr

from granflow import __version__
from granflow.core.provenance import READ_TIMES, text_labels, write_dataset
from granflow.model.scene import Box, paper_n
from granflow.reduce.profiles import SURFACE_DEPTH_D, surface_of_phi

__all__ = ["PROFILE_VARS", "PHI_BULK_MARGIN_D", "scene_scalars", "bulk_phi", "collect",
           "collect_files", "write_sweep", "open_sweep"]

#: profile variables stacked on (scene, z)
PROFILE_VARS = ("phi", "density", "vx", "vy", "vz", "T", "T_incoherent", "sigma_xx",
                "sigma_yy", "sigma_zz", "sigma_xz", "shear_rate", "vy_amplitude", "vy_lag")
#: bulk phi is averaged over PHI_BULK_MARGIN_D * d < z < h - PHI_BULK_MARGIN_D * d
PHI_BULK_MARGIN_D = 2.0

_SCALAR_META = {
    "h": ("m", "free-surface height above the bed top (mean over the averaging window)"),
    "h_over_d": ("1", "free-surface height / d"),
    "h_std": ("m", "standard deviation of the free-surface height over the averaging window"),
    "v_s": ("m s-1", "surface velocity: vx(z = h) of the profile"),
    "v_mean": ("m s-1", "depth-averaged velocity: mass-weighted mean of vx over 0 < z <= h"),
    "v_s_top2d": ("m s-1", "mean surface_vx over the averaging window (beads within 2d below "
                           "the free surface)"),
    "phi_bulk": ("1", f"bulk solid fraction: mean phi over {PHI_BULK_MARGIN_D:g} d < z < "
                      f"h - {PHI_BULK_MARGIN_D:g} d"),
    "steady": ("1", "1 if the run reached a steady state (attrs['steady'] of profiles.nc)"),
    "simulated_time": ("s", "simulated time of the run"),
    "n_window_samples": ("1", "time-series samples in the averaging window"),
    "bin_width": ("m", "bin width of the scene's profiles"),
}
_COORD_META = {
    "theta": ("degree", "tilt angle theta"),
    "N": ("1", "number of beads N of the paper's Table 2 (on its 20d x 100d base)"),
    "n_paper": ("1", "the same as N: Table 2's N (the fits Dataset's name)"),
    "gamma": ("1", "relative acceleration Gamma = A (2 pi f)^2 / g"),
    "lambda_over_d": ("1", "bed bead diameter / d (d/lambda = 1/lambda_over_d)"),
    "seed": ("1", "realization: the seed of the scene's bed and initial pack"),
    # text: no units (CF: units belong to numbers)
    "regime": ("", "gravity- or vibration-driven regime (config grid row)"),
    "row": ("", "config grid row id"),
    "scene": ("", "scene directory name"),
    "h_source": ("", "how h was measured: free_surface time series or phi profile"),
    "steady_reason": ("", "steady-state verdict of the run"),
}


def _attr(ds: xr.Dataset, name: str, default: Any = None) -> Any:
    v = ds.attrs.get(name, default)
    if isinstance(v, np.ndarray) and v.size == 1:
        v = v.item()
    return v


def _window(ds: xr.Dataset) -> xr.Dataset | None:
    """The time series over the averaging window (None without time series)."""
    if "time" not in ds.dims:
        return None
    dt = _attr(ds, "dt")
    t0, t1 = _attr(ds, "first_timestep"), _attr(ds, "last_timestep")
    if None in (dt, t0, t1):
        return ds.isel(time=slice(None))
    eps = 1e-6 * float(dt)
    sel = ds.sel(time=slice(float(t0) * float(dt) - eps, float(t1) * float(dt) + eps))
    return sel if sel.sizes["time"] else None


def bulk_phi(z: np.ndarray, phi: np.ndarray, h: float, margin: float) -> float:
    """Bulk solid fraction: the mean φ of the bins with ``margin < z < h - margin``.

    Away from the bed and from the dilute layer under the free surface ``h`` (m); NaN when
    that band holds no bin with a finite φ. The sweep's ``phi_bulk`` uses
    ``margin = PHI_BULK_MARGIN_D d``.
    """
    band = np.isfinite(phi) & (z > margin) & (z < h - margin)
    return float(phi[band].mean()) if band.any() else math.nan


def scene_scalars(ds: xr.Dataset) -> dict[str, Any]:
    """Per-scene scalars of one profiles dataset (see the module docstring for definitions).

    Parameters
    ----------
    ds : xarray.Dataset
        A profiles.nc dataset (README's dataset contract).

    Returns
    -------
    dict
        ``h, h_over_d, h_std, h_source, v_s, v_mean, phi_bulk, steady, steady_reason,
        simulated_time, n_window_samples, bin_width``.
    """
    d = float(_attr(ds, "d"))
    z = ds["z"].values.astype(float)
    bw = float(_attr(ds, "bin_width", np.median(np.diff(z)) if z.size > 1 else d))
    phi = ds["phi"].values.astype(float) if "phi" in ds else np.full(z.shape, np.nan)
    win = _window(ds)
    out: dict[str, Any] = {"bin_width": bw, "n_window_samples": 0}
    h = h_std = math.nan
    source = "phi"
    if win is not None and "free_surface" in win:
        fs = win["free_surface"].values.astype(float)
        fs = fs[np.isfinite(fs)]
        out["n_window_samples"] = int(fs.size)
        if fs.size:
            h, h_std, source = float(fs.mean()), float(fs.std()), "free_surface"
    if not math.isfinite(h):
        h = surface_of_phi(z, phi, bw)
    out.update(h=h, h_over_d=h / d, h_std=h_std, h_source=source)

    rho = ds["density"].values.astype(float) if "density" in ds else phi
    vx = ds["vx"].values.astype(float) if "vx" in ds else np.full(z.shape, np.nan)
    ok = np.isfinite(rho) & np.isfinite(vx) & (rho > 0)
    out.update(surface_and_mean_velocity(z, rho, vx, h))

    vs = math.nan
    if win is not None and "surface_vx" in win:
        s = win["surface_vx"].values.astype(float)
        s = s[np.isfinite(s)]
        vs = float(s.mean()) if s.size else math.nan
    if not math.isfinite(vs) and math.isfinite(h):
        top = ok & (z > h - SURFACE_DEPTH_D * d) & (z <= h)
        vs = float(np.sum(rho[top] * vx[top]) / np.sum(rho[top])) if top.any() else math.nan
    out["v_s_top2d"] = vs

    out["phi_bulk"] = bulk_phi(z, phi, h, PHI_BULK_MARGIN_D * d)
    out["steady"] = int(bool(int(_attr(ds, "steady", 0))))
    out["steady_reason"] = str(_attr(ds, "steady_reason", ""))
    out["simulated_time"] = float(_attr(ds, "simulated_time_s", math.nan))
    return out


def surface_and_mean_velocity(z: np.ndarray, rho: np.ndarray, vx: np.ndarray,
                              h: float) -> dict[str, float]:
    """Surface velocity v_s = v_x(h) and the depth average over the same layer 0 < z <= h.

    Parameters
    ----------
    z : numpy.ndarray
        Bin centres above the bed top (m).
    rho, vx : numpy.ndarray
        Bulk density (any positive weight) and mean v_x of each bin.
    h : float
        Free-surface height above the bed top (m).

    Returns
    -------
    dict
        ``v_s``: vx linearly interpolated at z = h between the bins with mass (the nearest
        such bin's value beyond their range); ``v_mean``: sum rho vx / sum rho over the bins
        with mass and 0 < z <= h. NaN without such bins or without a finite h.
    """
    ok = np.isfinite(rho) & np.isfinite(vx) & (rho > 0)
    if not math.isfinite(h) or not ok.any():
        return {"v_s": math.nan, "v_mean": math.nan}
    layer = ok & (z > 0) & (z <= h)
    v_mean = (float(np.sum(rho[layer] * vx[layer]) / np.sum(rho[layer])) if layer.any()
              else math.nan)
    order = np.argsort(z[ok])
    v_s = float(np.interp(h, z[ok][order], vx[ok][order]))
    return {"v_s": v_s, "v_mean": v_mean}


def _paper_n(ds: xr.Dataset, n: int) -> int:
    """Table 2's N of a scene given without its config point: its ``N`` attribute (the N its
    run's name carries), else from the simulated beads and the base in ``attrs["scene"]``
    (:func:`granflow.model.scene.paper_n`, for files made before); -1 without either."""
    if _attr(ds, "N") is not None:
        return int(_attr(ds, "N"))
    try:
        box = json.loads(_attr(ds, "scene", "{}")).get("box", {})
        base = Box(float(box["lx_over_d"]), float(box["ly_over_d"]))
    except (KeyError, TypeError, ValueError):
        return -1
    return paper_n(n, base)


_SEED = re.compile(r"(?:^|/)seed~(-?\d+)$")


def _seed_of(ds: xr.Dataset, name: str, meta: Mapping[str, Any]) -> int:
    """The scene's seed: its config point's, the name's ``seed~K``, the file's ``seed``
    attribute, else -1 (not recorded)."""
    if meta.get("seed") is not None:
        return int(meta["seed"])
    m = _SEED.search(name)
    if m:
        return int(m.group(1))
    seed = _attr(ds, "seed")
    try:
        return int(seed)
    except (TypeError, ValueError):
        return -1


def _scene_meta(ds: xr.Dataset, name: str, meta: Mapping[str, Any] | None) -> dict[str, Any]:
    meta = dict(meta or {})
    n = int(meta.get("n", _attr(ds, "n_particles", -1)))
    theta = float(meta.get("theta", _attr(ds, "theta_deg", math.nan)))
    gamma = float(meta.get("gamma", _attr(ds, "gamma", math.nan)))
    n_paper = int(meta["n_paper"]) if "n_paper" in meta else _paper_n(ds, n)
    return {
        "scene": name,
        "theta": theta,
        "N": n_paper,
        "n_beads": n,
        "seed": _seed_of(ds, name, meta),
        "n_paper": n_paper,
        "gamma": gamma,
        "lambda_over_d": float(meta.get("lambda_over_d", _attr(ds, "lambda_over_d", math.nan))),
        # without the config's row: gravity-driven above the paper's theta = 20 deg row
        "regime": str(meta.get("regime", "vibration" if theta <= 20.0 else "gravity")),
        "row": str(meta.get("row", "")),
    }


def _common_grid(datasets: Sequence[xr.Dataset]) -> np.ndarray:
    zs = [ds["z"].values.astype(float) for ds in datasets]
    widths = [float(np.median(np.diff(z))) for z in zs if z.size > 1]
    w = min(widths) if widths else float(_attr(datasets[0], "bin_width", 1.0))
    lo, hi = min(z.min() for z in zs), max(z.max() for z in zs)
    anchor = zs[0][0]
    k0 = math.floor((lo - anchor) / w + 1e-6)
    k1 = math.ceil((hi - anchor) / w - 1e-6)
    return anchor + w * np.arange(k0, k1 + 1)


def _interp(z_new: np.ndarray, z: np.ndarray, y: np.ndarray) -> np.ndarray:
    out = np.full(z_new.shape, np.nan)
    ok = np.isfinite(y)
    if ok.sum() == 0:
        return out
    if z.size == 1:
        out[np.isclose(z_new, z[0])] = y[0]
        return out
    vals = np.interp(z_new, z, np.where(ok, y, 0.0))
    valid = np.interp(z_new, z, ok.astype(float))
    inside = (z_new >= z.min() - 1e-9 * abs(z.max())) & (z_new <= z.max() + 1e-12)
    keep = inside & (valid > 1 - 1e-9)
    out[keep] = vals[keep]
    return out


def collect(datasets: Sequence[xr.Dataset], names: Sequence[str] | None = None,
            points: Mapping[str, Mapping[str, Any]] | None = None,
            sources: Sequence[str] | None = None) -> xr.Dataset:
    """Sweep dataset of many profiles datasets (module docstring: the contract).

    Parameters
    ----------
    datasets : sequence of xarray.Dataset
        Profiles datasets (README's dataset contract), one per scene.
    names : sequence of str, optional
        Scene names; default ``attrs["scene_name"]`` of each dataset.
    points : mapping, optional
        Scene name -> ``{"row", "regime", "theta", "n_paper", "n", "gamma",
        "lambda_over_d"}`` (the config's grid point; :class:`granflow.model.sweep.ScenePoint`
        fields). Missing entries come from the dataset's attributes; ``n_paper`` then from
        the base area, ``regime`` from theta (<= 20 deg: vibration).
    sources : sequence of str, optional
        File each dataset came from (provenance).

    Returns
    -------
    xarray.Dataset
    """
    if not datasets:
        raise ValueError("no profiles datasets to collect: the sweep has no scene")
    names = _scene_names(datasets, names)
    d = _bead_diameter(datasets)
    points = points or {}
    metas = [_scene_meta(ds, n, points.get(n, points.get(_SEED.sub("", n))))
             for ds, n in zip(datasets, names)]
    scalars = [scene_scalars(ds) for ds in datasets]

    zgrid = _common_grid(datasets)
    phases = sorted({round(float(p), 6) for ds in datasets
                     for p in (ds["phase"].values if "phase" in ds.dims else [])})
    prof, vyp, units = _on_common_grid(datasets, zgrid, phases)

    coords: dict[str, Any] = {"scene": ("scene", names), "scene_name": ("scene", names),
                              "z": ("z", zgrid),
                              "z_over_d": ("z", zgrid / d), "phase": ("phase", phases)}
    for key in ("theta", "N", "n_paper", "gamma", "lambda_over_d", "seed", "regime", "row"):
        coords[key] = ("scene", [m[key] for m in metas])
    out = xr.Dataset(coords=coords)
    for key, (u, ln) in _COORD_META.items():
        if key in out.coords:
            out[key].attrs.update({"long_name": ln, **({"units": u} if u else {})})
    out["n_beads"] = ("scene", np.array([m["n_beads"] for m in metas], dtype=np.int64),
                      {"units": "1", "long_name": "number of flowing beads simulated (the "
                                                  "scene's box, smaller than the paper's)"})
    out["z"].attrs.update(units="m", long_name="height above the bed top (common grid)")
    out["z_over_d"].attrs.update(units="1", long_name="height above the bed top / d")
    out["phase"].attrs.update(units="rad", long_name="vibration phase omega t mod 2 pi")
    for key, (u, ln) in _SCALAR_META.items():
        out[key] = ("scene", np.array([s[key] for s in scalars],
                                      dtype=int if key in ("steady", "n_window_samples")
                                      else float), {"units": u, "long_name": ln})
    for key in ("h_source", "steady_reason"):
        out[key] = ("scene", np.array([str(s[key]) for s in scalars], dtype=object),
                    {"long_name": _COORD_META[key][1]})
    for v in PROFILE_VARS:
        meta = units.get(v, {"units": "", "long_name": v})
        out[v] = (("scene", "z"), prof[v], dict(meta))
    out["vy_phase"] = (("scene", "phase", "z"), vyp,
                       units.get("vy_phase", {"units": "m s-1",
                                              "long_name": "phase-resolved v_y"}))
    out.attrs.update(_sweep_attrs(datasets, names, scalars, sources, d))
    return out


def _scene_names(datasets: Sequence[xr.Dataset], names: Sequence[str] | None) -> list[str]:
    """The scenes' names (default ``attrs["scene_name"]``), the seed added where the same
    scene comes in several seeds; refused when they are still not unique."""
    names = list(names) if names is not None else [
        str(_attr(ds, "scene_name", f"scene{i}")) for i, ds in enumerate(datasets)]
    if len(set(names)) != len(names):  # the same scene of several seeds: name the seed
        names = [n if _SEED.search(n) or _attr(ds, "seed") is None else
                 f"{n}/seed~{int(_attr(ds, 'seed'))}" for n, ds in zip(names, datasets)]
    if len(set(names)) != len(names):
        raise ValueError(f"scene names are not unique: {names}")
    return names


def _bead_diameter(datasets: Sequence[xr.Dataset]) -> float:
    """The one bead diameter d of all the scenes (refused when they differ)."""
    ds_d = [float(_attr(ds, "d")) for ds in datasets]
    if not np.allclose(ds_d, ds_d[0], rtol=1e-9):
        raise ValueError(f"scenes of different bead diameters d = {sorted(set(ds_d))} cannot "
                         "share one sweep dataset")
    return ds_d[0]


def _on_common_grid(datasets: Sequence[xr.Dataset], zgrid: np.ndarray, phases: Sequence[float]
                    ) -> tuple[dict[str, np.ndarray], np.ndarray, dict[str, dict[str, str]]]:
    """Every scene's profiles (scene, z) and phase-resolved v_y (scene, phase, z) on the
    common z grid, and the units and long names of each variable (the first scene's)."""
    n_s, n_z = len(datasets), zgrid.size
    prof = {v: np.full((n_s, n_z), np.nan) for v in PROFILE_VARS}
    vyp = np.full((n_s, len(phases), n_z), np.nan)
    units: dict[str, dict[str, str]] = {}
    for i, ds in enumerate(datasets):
        z = ds["z"].values.astype(float)
        for v in PROFILE_VARS:
            if v in ds and ds[v].dims == ("z",):
                prof[v][i] = _interp(zgrid, z, ds[v].values.astype(float))
                units.setdefault(v, {"units": ds[v].attrs.get("units", ""),
                                     "long_name": ds[v].attrs.get("long_name", v)})
        if "vy_phase" in ds and phases:
            units.setdefault("vy_phase", {"units": ds["vy_phase"].attrs.get("units", "m s-1"),
                                          "long_name": ds["vy_phase"].attrs.get(
                                              "long_name", "phase-resolved v_y")})
            arr = ds["vy_phase"].transpose("phase", "z").values.astype(float)
            for k, p in enumerate(ds["phase"].values):
                j = phases.index(round(float(p), 6))
                vyp[i, j] = _interp(zgrid, z, arr[k])
    return prof, vyp, units


def _sweep_attrs(datasets: Sequence[xr.Dataset], names: Sequence[str],
                 scalars: Sequence[Mapping[str, Any]], sources: Sequence[str] | None,
                 d: float) -> dict[str, Any]:
    """The sweep dataset's attributes: versions, provenance per scene, the definitions."""
    n_s = len(datasets)
    prov = {n: {"seed": _attr(ds, "seed"), "liggghts_version": _attr(ds, "liggghts_version"),
                "granflow_version": _attr(ds, "granflow_version"),
                "simulated_time_s": _attr(ds, "simulated_time_s"),
                "steady": _attr(ds, "steady"), "steady_reason": _attr(ds, "steady_reason"),
                "config": _attr(ds, "config")}
            for n, ds in zip(names, datasets)}
    return {
        "title": "granflow sweep: per-scene scalars and depth profiles",
        "granflow_version": __version__,
        "liggghts_version": "; ".join(sorted({str(_attr(ds, "liggghts_version", ""))
                                              for ds in datasets} - {""})),
        "index_hint": ("granflow.reduce.collect.open_sweep(path, index=True) indexes the scenes "
                       "by " + ", ".join(INDEX_COORDS) + " and seed: sel(theta=20, N=62500) "
                       "works (N is the paper's)"),
        "d": d,
        "density": float(_attr(datasets[0], "density", math.nan)),
        "n_scenes": n_s,
        "n_steady": int(sum(s["steady"] for s in scalars)),
        "sources": json.dumps(list(sources) if sources is not None else []),
        "scene_provenance": json.dumps(prov, default=str, sort_keys=True),
        "bulk_margin_d": PHI_BULK_MARGIN_D,
        "definitions": ("h: mean free_surface over the averaging window; v_s: vx(z = h) of "
                        "the profile; v_mean: mass-weighted mean of vx(z) over 0 < z <= h; "
                        "v_s_top2d: mean surface_vx over the window; T: Eq. 8 about the time-"
                        "mean velocity; T_incoherent: about the phase-resolved mean; "
                        "phi_bulk: mean phi over "
                        f"{PHI_BULK_MARGIN_D:g}d < z < h - {PHI_BULK_MARGIN_D:g}d; profiles "
                        "linearly interpolated onto the common z grid"),
    }


def _scene_name_from_path(path: Path) -> str:
    """The run's directory from ``theta~`` on: ``theta~/N~/gamma~/dl~``, then any ``p~<digest>``
    and ``seed~K`` parts (the parents of the file)."""
    parts = path.parts
    idx = [i for i, p in enumerate(parts) if p.startswith("theta~")]
    if not idx:
        return str(path.parent)
    return "/".join(parts[idx[-1]:-1])


def collect_files(paths: Iterable[str | Path],
                  points: Mapping[str, Mapping[str, Any]] | None = None) -> xr.Dataset:
    """:func:`collect` on profiles.nc files; scene names from ``attrs["scene_name"]`` or
    the ``theta~/N~/gamma~/dl~`` part of the path."""
    paths = [Path(p) for p in paths]
    datasets, names = [], []
    for p in paths:
        with xr.open_dataset(p, **READ_TIMES) as ds:
            ds = text_labels(ds.load())
        datasets.append(ds)
        name = str(_attr(ds, "scene_name", "")) or _scene_name_from_path(p)
        from_path = _SEED.search(_scene_name_from_path(p))
        if from_path and not _SEED.search(name):  # the run directory names the seed
            name = f"{name}/seed~{from_path.group(1)}"
        names.append(name)
    return collect(datasets, names=names, points=points, sources=[str(p) for p in paths])


def write_sweep(ds: xr.Dataset, path: str | Path) -> Path:
    """Write the sweep dataset atomically (``granflow.core.provenance.write_dataset``)."""

    out = ds.copy()
    for v in list(out.variables):
        if out[v].dtype == object:
            out[v] = out[v].astype(str)
    write_dataset(out, path)
    return Path(path)


#: the numeric coordinates that index the scenes of a sweep (:func:`index_scenes`; ``seed``
#: too where the sweep has it)
INDEX_COORDS = ("theta", "N", "gamma", "lambda_over_d")


def index_scenes(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with dimension ``scene`` indexed by theta, N (the paper's), gamma,
    lambda_over_d and seed.

    netCDF stores no multi-index, so a sweep read back indexes its scenes by name; this
    makes ``sel(theta=24)``, ``sel(theta=20, N=62500)``, ``sel(theta=20, gamma=4.26,
    seed=2)`` work on the numbers. The names stay as coordinate ``scene_name``.
    """
    if "scene_name" not in ds.variables:
        ds = ds.assign_coords(scene_name=("scene", ds["scene"].values.astype(str)))
    keys = list(INDEX_COORDS) + (["seed"] if "seed" in ds.coords else [])
    return ds.drop_vars("scene").set_index(scene=keys)


def open_sweep(path: str | Path, index: bool = False) -> xr.Dataset:
    """Read a sweep dataset into memory; ``index=True``: scenes indexed by the numbers
    (:func:`index_scenes`)."""
    with xr.open_dataset(path) as ds:
        ds = text_labels(ds.load())
    return index_scenes(ds) if index else ds
