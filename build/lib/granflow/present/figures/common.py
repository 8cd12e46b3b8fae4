"""What the figures of both regimes read from the datasets: scenes, realizations and fits.

* ``sweep``: the :mod:`granflow.reduce.collect` dataset; :func:`ensemble` averages its
  realizations (scenes that differ only by seed) into one scene per physical point.
* ``fits``: the fits Dataset of :func:`granflow.analysis.sweep_fits.analysis_dataset`;
  :func:`_one` selects a fit by law and coordinates, :func:`_paper_fit` gives the paper's
  values of a law as a fit.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.analysis import laws  # noqa: E402
from granflow.analysis.fit_store import (  # noqa: E402
    fit_at,
    fits_dataset,
    select_fits,
)
from granflow.analysis.fitting import FitResult  # noqa: E402
from granflow.analysis.laws import FLOWING_V_OVER_SQRT_GD  # noqa: E402
from granflow.core import paper_values as paper  # noqa: E402
from granflow.present.figures.style import (  # noqa: E402
    _HUES,
    MARKERS,
)
from granflow.reduce.collect import PHI_BULK_MARGIN_D  # noqa: E402
from granflow.reduce.scaling import velocity_scale  # noqa: E402

Pairs = Sequence[tuple[str, FitResult]]
Fits = xr.Dataset


# ------------------------------------------------------------------------------ scenes
#: the coordinates that make a physical point of the sweep: its scenes differ only by seed
POINT_COORDS = ("theta", "N", "gamma", "lambda_over_d", "regime", "row")
_SEED_PART = re.compile(r"/?seed~[^/]*$")


def _point_name(scene: str) -> str:
    """A scene's name without its last ``seed~K`` component (the name of its point)."""
    return _SEED_PART.sub("", scene) or scene


def ensemble(sweep: xr.Dataset | None) -> xr.Dataset | None:
    """The sweep with one scene per physical point (:data:`POINT_COORDS`): its realizations
    (scenes differing only by the ``seed`` coordinate) averaged.

    Every numeric variable on ``scene`` is the mean over the point's seeds, and
    ``<var>_stderr`` its standard error over them (std / sqrt(n), NaN with one seed);
    ``steady`` is 1 only if every seed's run was steady; ``n_seeds`` counts them and
    ``members`` lists the scenes ("; "). A point's scene is named without the
    ``seed~K`` part. A sweep without a ``seed`` coordinate is returned as it is; so is one
    already averaged.
    """
    if sweep is None or "seed" not in sweep.coords or sweep.attrs.get("granflow_ensemble"):
        return sweep
    keys = [k for k in POINT_COORDS if k in sweep.coords]
    groups: dict[tuple, list[str]] = {}
    for s in _scenes(sweep):
        sc = sweep.sel(scene=s)
        groups.setdefault(tuple(str(sc[k].values) for k in keys), []).append(s)
    scene_coords = [c for c in sweep.coords if sweep[c].dims == ("scene",) and c != "scene"]
    parts, names, cvals = [], [], {c: [] for c in scene_coords if c != "seed"}
    for members in groups.values():
        sub = sweep.sel(scene=members)
        first = sweep.sel(scene=members[0])
        num = [v for v in sub.data_vars if "scene" in sub[v].dims and sub[v].dtype.kind in "fiub"]
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            mean = sub[num].mean("scene", skipna=True, keep_attrs=True)
            n = sub[num].count("scene")
            se = (sub[num].std("scene", ddof=1, skipna=True) / np.sqrt(n)).where(n >= 2)
        g = mean.merge(se.rename({v: f"{v}_stderr" for v in num}))
        g = g.drop_vars([c for c in g.coords if g[c].ndim == 0])
        for v in sub.data_vars:
            if v not in num and "scene" in sub[v].dims:
                g[v] = (first[v].dims, first[v].values, first[v].attrs)
        if "steady" in sub:
            g["steady"] = ((), int(sub["steady"].min()), sub["steady"].attrs)
        g["n_seeds"] = ((), len(members), {"units": "1", "long_name": "realizations (seeds)"})
        g["members"] = ((), "; ".join(members), {"long_name": "the scenes of this point"})
        parts.append(g)
        name = _point_name(members[0])
        names.append(name if name not in names else members[0])
        for c in cvals:
            cvals[c].append(first[c].values.item())
    out = xr.concat(parts, dim="scene", coords="minimal", compat="override",
                    join="outer")
    out = out.assign_coords(scene=("scene", names),
                            **{c: ("scene", v, sweep[c].attrs) for c, v in cvals.items()})
    out.attrs = {**sweep.attrs, "granflow_ensemble": 1}
    return out


def _scenes(sweep: xr.Dataset | None) -> list[str]:
    """The scene labels of a sweep (none for None)."""
    if sweep is None or "scene" not in sweep.dims:
        return []
    return [str(s) for s in sweep["scene"].values]


def _n_scenes(sweep: xr.Dataset | None) -> int:
    return len(_scenes(sweep))


def _num(sweep: xr.Dataset, s: str, key: str) -> float:
    """The number ``key`` of scene ``s``."""
    return float(sweep[key].sel(scene=s))


def _arr(sweep: xr.Dataset, s: str, key: str) -> np.ndarray:
    """The profile ``key`` of scene ``s`` (float array on the sweep's z or phase x z)."""
    return np.asarray(sweep[key].sel(scene=s).values, float)


def _idx(sweep: xr.Dataset | None, regime: str | None = None, **match: Any) -> list[str]:
    """The labels of the scenes of ``regime`` whose coordinates equal ``match``."""
    out = []
    for s in _scenes(sweep):
        sc = sweep.sel(scene=s)
        if regime is not None and str(sc["regime"].values) != regime:
            continue
        if all(math.isclose(float(sc[k]), float(v), rel_tol=1e-9, abs_tol=1e-12)
               for k, v in match.items()):
            out.append(s)
    return out


def _steady(sweep: xr.Dataset, s: str) -> bool:
    return bool(int(sweep["steady"].sel(scene=s)))


def _members(sweep: xr.Dataset, s: str) -> list[str]:
    """The scenes behind label ``s`` (its seeds; ``s`` itself in a sweep of one seed)."""
    if "members" in sweep:
        return [m for m in str(sweep["members"].sel(scene=s).values).split("; ") if m]
    return [s]


def _n_seeds(sweep: xr.Dataset | None) -> int:
    """The largest number of realizations of one point (1 without a seed axis)."""
    if sweep is None or "n_seeds" not in sweep or not _n_scenes(sweep):
        return 1
    return int(sweep["n_seeds"].max())


def _spread_note(sweep: xr.Dataset | None) -> str | None:
    """What the bands and bars mean when there are several realizations, else None."""
    k = _n_seeds(sweep)
    return f"bands and bars: ± standard error over {k} seeds" if k > 1 else None


def _label(sweep: xr.Dataset, s: str, keys: Sequence[str] = ("theta", "N", "gamma")) -> str:
    parts = []
    for k in keys:
        if k == "theta":
            parts.append(f"θ={_num(sweep, s, 'theta'):g}°")
        elif k == "N":
            parts.append(f"N={int(_num(sweep, s, 'n_paper'))}")
        elif k == "gamma":
            parts.append(f"Γ={_num(sweep, s, 'gamma'):g}")
        elif k == "dl":
            parts.append(f"d/λ=1/{_num(sweep, s, 'lambda_over_d'):g}")
    text = ", ".join(parts)
    return text + ("" if _steady(sweep, s) else " (not steady)")


def _style(sweep: xr.Dataset, s: str, k: int, color: Any = None) -> dict[str, Any]:
    """Marker/line style of scene s (k-th curve); hollow and dashed if not steady."""
    c = color if color is not None else f"C{k % 10}"
    st = _steady(sweep, s)
    return {"color": c, "marker": MARKERS[k % len(MARKERS)],
            "markerfacecolor": c if st else "none", "markeredgecolor": c,
            "linestyle": "-" if st else "--"}


def _styles(sweep: xr.Dataset, labels: Sequence[str]
            ) -> tuple[dict[str, dict[str, Any]], list[tuple[dict[str, Any], str]]]:
    """A style per scene that tells every series apart: the colour by (θ, N) (one colour
    family per θ, darker for larger N; the ten category colours by N when there is one θ),
    the marker by Γ; hollow markers and dashed lines for a run not steady. Returns the
    styles and the legend's entries (one per colour, one per marker, "not steady"), as
    ``(plot keywords, label)``, for :func:`_proxies`."""
    thetas = sorted({_num(sweep, s, "theta") for s in labels})
    ns = sorted({int(_num(sweep, s, "n_paper")) for s in labels})
    gammas = sorted({_num(sweep, s, "gamma") for s in labels})
    colour: dict[tuple[float, int], Any] = {}
    entries: list[tuple[dict[str, Any], str]] = []
    for a, th in enumerate(thetas):
        here = sorted({int(_num(sweep, s, "n_paper")) for s in labels
                       if _num(sweep, s, "theta") == th})
        for b, n in enumerate(here):
            if len(thetas) == 1:
                c = f"C{ns.index(n) % 10}"
            else:
                shade = 0.75 if len(here) == 1 else 0.45 + 0.5 * b / (len(here) - 1)
                c = matplotlib.colormaps[_HUES[a % len(_HUES)]](shade)
            colour[(th, n)] = c
            text = (f"θ={th:g}°, " if len(thetas) > 1 else "") + f"N={n}"
            entries.append(({"color": c, "linestyle": "-", "marker": "none"}, text))
    for k, g in enumerate(gammas):
        entries.append(({"color": "0.3", "linestyle": "none", "marker": MARKERS[k]},
                        f"Γ={g:g}"))
    out = {}
    for s in labels:
        c = colour[(_num(sweep, s, "theta"), int(_num(sweep, s, "n_paper")))]
        st = _steady(sweep, s)
        out[s] = {"color": c, "marker": MARKERS[gammas.index(_num(sweep, s, "gamma"))],
                  "markerfacecolor": c if st else "none", "markeredgecolor": c,
                  "linestyle": "-" if st else "--"}
    if not all(_steady(sweep, s) for s in labels):
        entries.append(({"color": "0.3", "linestyle": "--", "marker": "o",
                         "markerfacecolor": "none"}, "not steady (hollow, dashed)"))
    return out, entries


def _band(ax: plt.Axes, sweep: xr.Dataset, s: str, key: str, z: np.ndarray,
          scale: float = 1.0, color: Any = "0.5", keep: np.ndarray | None = None) -> None:
    """The profile ``key``'s band ± its standard error over seeds (none with one seed)."""
    if f"{key}_stderr" not in sweep:
        return
    zz = sweep["z_over_d"].values
    m, e = _arr(sweep, s, key) / scale, _arr(sweep, s, f"{key}_stderr") / scale
    ok = np.isfinite(m) & np.isfinite(e) & (keep if keep is not None else np.isin(zz, z))
    if ok.any():
        ax.fill_betweenx(zz[ok], (m - e)[ok], (m + e)[ok], color=color, alpha=0.25, lw=0)


def _as_dataset(fits: Fits | Pairs | None) -> Fits:
    """The fits Dataset (pairs are turned into one, without the stored tables)."""
    return fits if isinstance(fits, xr.Dataset) else fits_dataset(list(fits or []))


def _one(fits: Fits, key: str, **match: Any) -> FitResult | None:
    """The first fit of law ``key`` matching ``match`` (coordinates or extras), or None.
    Where the fits carry realizations (``stderr`` of more than one seed), its ``std`` is
    the standard error over them (what its legend then prints)."""
    if "law" not in fits:  # fits without fits (Fig. 10's points alone)
        return None
    got = select_fits(fits, key, **match)
    if not got.sizes["fit"]:
        return None
    f = fit_at(got, 0)
    if "stderr" in got and f.converged:
        row = got.isel(fit=0)
        n = int(row["n_realizations"]) if "n_realizations" in row else 2
        se = {p: float(row["stderr"].sel(parameter=p)) for p in f.params}
        if n >= 2 and any(math.isfinite(v) for v in se.values()):
            f = dataclasses.replace(f, stds={p: se[p] if math.isfinite(se[p]) else f.stds[p]
                                             for p in f.params})
    return f


def _scene_fit(fits: Fits, key: str, sweep: xr.Dataset, s: str, **match: Any
               ) -> FitResult | None:
    """The fit of law ``key`` of scene ``s``: the point's (named without its seed), or else
    that of one of its seeds' scenes."""
    for name in dict.fromkeys([s, *_members(sweep, s)]):
        f = _one(fits, key, scene=name, **match)
        if f is not None:
            return f
    return None


def _paper_fit(key: str, **condition: Any) -> FitResult | None:
    """The paper's values of law ``key``'s parameters under ``condition`` as a converged
    FitResult (for its curve and its legend), or None when the paper gives not all."""
    cond = paper.Condition(condition)
    params = {}
    for p in laws.law(key).parameters:
        pv = paper.lookup(p, cond)
        if pv is None:
            return None
        params[p] = pv.value
    return FitResult(name=f"paper {key}", params=params,
                     stds={p: math.nan for p in params}, converged=True)


def _paper_value(parameter: str, **condition: Any) -> float | None:
    pv = paper.lookup(parameter, paper.Condition(condition))
    return None if pv is None else pv.value


def _d(sweep: xr.Dataset) -> float:
    return float(sweep.attrs["d"])


def _rho(sweep: xr.Dataset) -> float:
    r = float(sweep.attrs.get("density", math.nan))
    return r if math.isfinite(r) else 2500.0


def _zkeep(sweep: xr.Dataset, s: str, y: np.ndarray, above: bool = True) -> np.ndarray:
    """The bins of scene s with finite y, 0 < z <= h + d/2 when ``above``."""
    z = sweep["z_over_d"].values
    keep = np.isfinite(y)
    if above:
        keep &= (z > 0) & (z <= _num(sweep, s, "h_over_d") + 0.5)
    return keep


def _zprof(sweep: xr.Dataset, s: str, y: np.ndarray, above: bool = True
           ) -> tuple[np.ndarray, np.ndarray]:
    """(z/d, y) of scene s with finite y, 0 < z <= h when ``above``."""
    keep = _zkeep(sweep, s, y, above)
    return np.asarray(sweep["z_over_d"], float)[keep], y[keep]


def _shear(sweep: xr.Dataset, s: str) -> np.ndarray:
    """σ_xz of scene s: positive down-slope by the dataset contract (σ_zx/σ_zz = tan θ when
    steady), so it is plotted as it is."""
    return _arr(sweep, s, "sigma_xz")


def _ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        r = a / b
    return np.where(np.isfinite(r), r, np.nan)


def _largest_n(sweep: xr.Dataset, idx: Sequence[str]) -> list[str]:
    if not idx:
        return []
    nmax = max(int(_num(sweep, s, "n_paper")) for s in idx)
    return [s for s in idx if int(_num(sweep, s, "n_paper")) == nmax]


def _arrested(sweep: xr.Dataset, s: str) -> bool:
    """Whether scene s does not flow: v_mean/√(gd) below the analysis's flowing threshold
    (its flow curve lies decades left of the flowing ones)."""
    v = _num(sweep, s, "v_mean") / velocity_scale(_d(sweep)) if "v_mean" in sweep else math.nan
    return math.isfinite(v) and v < FLOWING_V_OVER_SQRT_GD


def _bulk_spread(sweep: xr.Dataset, s: str) -> float:
    """The bar of a bulk φ point: its standard error over seeds, or with one seed the
    standard deviation of φ(z) over the bulk bins it averages (PHI_BULK_MARGIN_D d < z <
    h − PHI_BULK_MARGIN_D d); NaN when neither is known."""
    if "phi_bulk_stderr" in sweep:
        se = _num(sweep, s, "phi_bulk_stderr")
        if math.isfinite(se):
            return se
    z, h = sweep["z_over_d"].values, _num(sweep, s, "h_over_d")
    phi = _arr(sweep, s, "phi")
    bulk = (z > PHI_BULK_MARGIN_D) & (z < h - PHI_BULK_MARGIN_D) & np.isfinite(phi)
    return float(np.std(phi[bulk], ddof=1)) if bulk.sum() >= 2 else math.nan


def _bulk_bar_note(sweep: xr.Dataset) -> str:
    return ("bars: s.e. over seeds" if _n_seeds(sweep) > 1 else
            "bars: s.d. of φ(z), bulk bins")


def _has_cases(hstop: xr.Dataset | None) -> bool:
    return hstop is not None and "case" in hstop.dims and hstop.sizes["case"] > 0
