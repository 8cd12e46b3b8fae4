"""The paper's Figs. 3-13 from the sweep dataset, the h_stop dataset and the fits.

One function per figure, ``fig03`` ... ``fig13``, each with the signature
``figNN(sweep, hstop, fits, outdir, formats=("png", "pdf")) -> list[Path]``, writing
``outdir/figNN.png`` and ``outdir/figNN.pdf``; :func:`make_all` runs them all, :data:`FIGURES` lists them with their
group (gravity- or vibration-driven regime, the report categories).

* ``sweep``: :mod:`granflow.reduce.collect` dataset or None; ``hstop``: the h_stop dataset or None;
  ``fits``: the fits Dataset of :func:`granflow.analysis.sweep_fits.analysis_dataset` (or
  :func:`granflow.analysis.fit_store.load_fits`); figures select from it (law, scene,
  Γ, temperature ... coordinates) and read what the analysis stored beside the fits (the
  Eqs. 5-6 table, the θc fit) instead of recomputing it. Plain ``(condition, FitResult)``
  pairs are turned into that Dataset (without the stored tables).
* Legends of the fits are the law registry's (:meth:`granflow.analysis.laws.Law.legend`);
  a registered law that none of the paper's figures draws gets a figure of its own
  (:func:`law_figure`, named by its ``figure``).
* The paper's numbers (φ_max, Eq. 9's 1.33 (T/gd)^(2/3), the N, Γ and θ its panels show)
  come from :mod:`granflow.core.paper_values`.
* Axes as in the paper (z/d, v/√(gd), σ/(ρgd), T/(gd), γ̇√(d/g), h_stop/d against tan θ ...),
  3.5 in wide (one journal column), 7-8 pt fonts.
* Fit to print: a legend inside a panel goes where it touches no line, point, note or inset
  (:func:`_legend_clear`), a long one under its axes; a guide line (σ ∝ γ̇^n) is drawn only
  over the data's range (:func:`_guide_x`), so it does not stretch the axes.
* A fitted curve is drawn only where its fit converged; a failed fit writes "fit failed" and
  its reason on the panel. Runs that were not steady are drawn with hollow markers and dashed
  lines and labelled "not steady". A panel without data says so instead of failing.
* Selections where the paper names one N (Fig. 4a-b: N = 112500; Fig. 13: N = 62500 at
  Γ = 2.13) fall back to the nearest available scene, and the panel says which it shows.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import textwrap
import warnings
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib
import matplotlib.lines
from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from granflow.analysis import laws  # noqa: E402
from granflow.analysis.fit_store import (  # noqa: E402
    fit_at,
    fits_dataset,
    froude_of,
    select_fits,
    theta_c_of,
)
from granflow.analysis.fits import FitResult  # noqa: E402
from granflow.analysis.sweep_fits import FLOWING_V_OVER_SQRT_GD  # noqa: E402
from granflow.core import paper_values as paper  # noqa: E402
from granflow.core.atomic import replacing  # noqa: E402
from granflow.reduce.collect import PHI_BULK_MARGIN_D  # noqa: E402
from granflow.reduce.scaling import (  # noqa: E402
    shear_rate_scale,
    stress_scale,
    temperature_scale,
    velocity_scale,
)

__all__ = ["FIGURES", "make_all", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08",
           "fig09", "fig10", "fig11", "fig12", "fig13", "NO_DATA", "NO_EXPERIMENT",
           "NOT_FED", "NEEDS", "ensemble", "hstop_points", "xi_points", "figures_fed_by",
           "grid_datasets", "not_fed_figure"]

WIDTH_IN = 3.5
NO_DATA = "no data for this panel at this fidelity"
NO_EXPERIMENT = "experimental points of Gaudel et al. (2016) not available"
NOT_FED = "not drawn, this study's grid does not feed it"
MARKERS = "osD^vP*Xh<>p"
RC = {"font.size": 7, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 5.5,
      "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0,
      "lines.markersize": 3.5, "legend.frameon": False, "savefig.dpi": 300,
      }
FORMATS = ("png", "pdf")
#: how a curve of the paper's own values is drawn: a broad pale line, seen under a fit
#: that follows it (Fig. 11's paper curve, dotted, predates it)
PAPER_LINE = {"lw": 2.5, "alpha": 0.35, "zorder": 1}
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


#: colour families of the angles when a figure shows several (shade: N)
_HUES = ("Blues", "Oranges", "Greens", "Purples", "Reds", "Greys")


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


def _proxies(ax: plt.Axes, entries: Sequence[tuple[dict[str, Any], str]]) -> None:
    """Legend entries without data (empty lines with the given style)."""
    for kw, text in entries:
        ax.plot([], [], label=text, **kw)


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


def _point_style(steady: bool, color: str, marker: str = "o") -> dict[str, Any]:
    return {"color": color, "marker": marker, "linestyle": "none",
            "markerfacecolor": color if steady else "none", "markeredgecolor": color}


def _nodata(ax: plt.Axes, text: str = NO_DATA) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=6,
            color="0.35", wrap=True)


def _note(ax: plt.Axes, text: str, y: float = 0.02, x: float = 0.02, ha: str = "left",
          color: str = "0.3", va: str = "bottom") -> None:
    ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=5, color=color)


def _failed_note(ax: plt.Axes, label: str, fit: FitResult | None, y: float = 0.92,
                 x: float = 0.02, ha: str = "left", wrap_at: int | None = None) -> int:
    """A fit that failed, in red (``wrap_at``: break lines at that many characters, for a
    note that must stay clear of an inset); returns its number of lines."""
    why = "no fit" if fit is None else (fit.message or "no reason given")
    if why.startswith("excluded: scene not steady"):
        ax.text(x, y, f"{label}: not fitted (not steady)", transform=ax.transAxes, ha=ha,
                va="top", fontsize=5, color="0.4")
        return 1
    if len(why) > 48 and not wrap_at:  # a wrapped note keeps the whole reason
        why = why[:45] + "..."
    text = f"{label}: fit failed ({why})"
    if wrap_at:
        text = "\n".join(textwrap.wrap(text, wrap_at))
    ax.text(x, y, text, transform=ax.transAxes, ha=ha, va="top", fontsize=5,
            color="firebrick")
    return text.count("\n") + 1


def _short_log_labels(axis: Any) -> Any:
    """Minor tick labels of a log axis, plain numbers at 2, 3 and 5 (x 10^k), shown only
    when the axis spans less than two decades (then it has at most one labelled major tick;
    Fig. 10's Gamma axis from 2.1 to 6.4 had none)."""

    def fmt(v: float, pos: Any = None) -> str:
        lo, hi = sorted(axis.get_view_interval())
        if lo <= 0 or hi / lo >= 100 or v <= 0:
            return ""
        lead = round(v / 10 ** math.floor(math.log10(v) + 1e-9), 6)
        # within one decade there is room for 4 and 6 as well (Fig. 10's Gamma = 2.1, 4.3, 6.4)
        shown = (2.0, 3.0, 4.0, 5.0, 6.0) if hi / lo < 10 else (2.0, 3.0, 5.0)
        return f"{v:g}" if lead in shown else ""

    return FuncFormatter(fmt)


def _plain_log_major(axis: Any) -> Any:
    """Major tick labels of a log axis as plain numbers ("10" beside the minor "5") where the
    axis spans less than two decades, else the usual 10^k."""

    sci = LogFormatterSciNotation()
    sci.set_axis(axis)

    def fmt(v: float, pos: Any = None) -> str:
        lo, hi = sorted(axis.get_view_interval())
        return f"{v:g}" if 0 < lo and hi / lo < 100 else sci(v, pos)

    return FuncFormatter(fmt)


def _log(ax: plt.Axes, x: bool = True, y: bool = True) -> None:
    """Logarithmic axes: minor tick labels only where the axis is short (no crowding)."""
    if x:
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(_short_log_labels(ax.xaxis))
        ax.xaxis.set_major_formatter(_plain_log_major(ax.xaxis))
    if y:
        ax.set_yscale("log")
        ax.yaxis.set_minor_formatter(_short_log_labels(ax.yaxis))
        ax.yaxis.set_major_formatter(_plain_log_major(ax.yaxis))


def _panel_tag(ax: plt.Axes, tag: str) -> None:
    ax.text(-0.02, 1.02, f"({tag})", transform=ax.transAxes, ha="right", va="bottom",
            fontsize=8, fontweight="bold")


def _figure(nrows: int = 1, ncols: int = 1, height: float = 2.6, **kw: Any):
    with plt.rc_context(RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=(WIDTH_IN, height), squeeze=False,
                                 **kw)
    return fig, axes


def _legend_below(ax: plt.Axes, ncol: int = 1) -> None:
    """Legend under the axes (outside the data), the figure grows downwards."""
    _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=ncol)


def _legend(ax: plt.Axes, **kw: Any) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=5.5, handlelength=1.6, **kw)


def _touches(ax: plt.Axes, box: Bbox) -> bool:
    """Whether the display-space ``box`` meets what ``ax`` draws: a line (its segments), a
    marker (grown by its radius), a text or an inset."""
    for line in ax.get_lines():
        xy = np.asarray(line.get_xydata(), float).reshape(-1, 2)
        pts = line.get_transform().transform(xy) if len(xy) else xy
        pts = pts[np.isfinite(pts).all(axis=1)]
        if not len(pts):
            continue
        if line.get_marker() not in (None, "", " ", "none", "None"):
            r = line.get_markersize() * ax.figure.dpi / 72.0 / 2.0
            g = box.padded(r)
            if np.any((pts[:, 0] >= g.x0) & (pts[:, 0] <= g.x1) & (pts[:, 1] >= g.y0)
                      & (pts[:, 1] <= g.y1)):
                return True
        if line.get_linestyle() not in ("None", "none", "", " ") and len(pts) > 1:
            if MplPath(pts).intersects_bbox(box, filled=False):
                return True
    renderer = ax.figure.canvas.get_renderer()
    others = [t for t in ax.texts if t.get_visible() and t.get_text()] + list(ax.child_axes)
    return any(o.get_window_extent(renderer).overlaps(box) for o in others)


def _legend_clear(ax: plt.Axes, locs: Sequence[str] = ("upper right", "upper left",
                                                       "lower left", "lower right"),
                  grow: str = "top", tries: int = 8, **kw: Any) -> None:
    """``ax``'s legend inside the axes where it touches no data: the first of ``locs``
    whose box (with 1 pt to spare) meets no line, marker, text or inset (:func:`_touches`);
    if every one does, the y axis grows by 15 % (of its decades on a log axis) at the
    ``grow`` end ("top" or "bottom") and they are tried again. A legend wider or taller than
    the axes fits nowhere (it covers the tick labels; make its labels shorter): it goes to
    ``locs[0]``, the axis kept. Call it once the layout is final (after ``tight_layout``):
    the legend's size in data units depends on it."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    fig = ax.figure
    for _ in range(tries):
        fig.canvas.draw()  # final limits and transforms
        for loc in locs:
            leg = ax.legend(fontsize=5.5, handlelength=1.6, loc=loc, **kw)
            box = leg.get_window_extent(fig.canvas.get_renderer()).padded(fig.dpi / 72.0)
            if box.width > ax.bbox.width or box.height > ax.bbox.height:
                ax.legend(fontsize=5.5, handlelength=1.6, loc=locs[0], **kw)
                return  # growing the axis would not help
            if not _touches(ax, box):
                return
        lo, hi = ax.get_ylim()
        if ax.get_yscale() == "log":
            f = (hi / lo) ** 0.15
            lo, hi = (lo, hi * f) if grow == "top" else (lo / f, hi)
        else:
            f = 0.15 * (hi - lo)
            lo, hi = (lo, hi + f) if grow == "top" else (lo - f, hi)
        ax.set_ylim(lo, hi)
    ax.legend(fontsize=5.5, handlelength=1.6, loc=locs[0], **kw)


def _guide_x(xs: Sequence[float], ys: Sequence[float], power: float,
             n: int = 20) -> tuple[np.ndarray, np.ndarray] | None:
    """The guide line y0 (x/x0)^power through the data's geometric mean (x0, y0), drawn
    only where it stays inside the data's x and y ranges (drawn over the whole x range
    of a wide flow curve, a slope 2 spanned ~10 decades of y and squashed the data);
    ``(x, y)`` or None when that range is empty."""
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    x0, y0 = float(np.exp(np.mean(np.log(x)))), float(np.exp(np.mean(np.log(y))))
    at_y = sorted(x0 * (np.array([y.min(), y.max()]) / y0) ** (1.0 / power))
    lo, hi = max(float(x.min()), at_y[0]), min(float(x.max()), at_y[1])
    if not lo < hi:
        return None
    g = np.geomspace(lo, hi, n)
    return g, y0 * (g / x0) ** power


def _legend_under_figure(fig: plt.Figure, ax: plt.Axes, ncol: int = 3,
                         title: str | None = None, also: Sequence[plt.Axes] = ()) -> None:
    """``ax``'s legend under the whole figure (a legend inside a profile panel covers the
    profiles; under a 2 x 2 grid's top panel it would cover the panel below), followed by
    the entries of the axes ``also`` (a small panel's that fit nowhere inside it)."""
    handles, labels = ax.get_legend_handles_labels()
    for other in also:
        h, lab = other.get_legend_handles_labels()
        handles, labels = handles + h, labels + lab
    if handles:
        leg = fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                         ncol=ncol, fontsize=5.5, handlelength=1.6, frameon=False,
                         title=title, title_fontsize=5.5)
        if title:
            leg.get_title().set_color("0.3")


def _save(fig: plt.Figure, outdir: str | os.PathLike, name: str,
          formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    with plt.rc_context(RC):
        for ext in formats:
            p = outdir / f"{name}.{ext}"
            with replacing(p) as tmp:
                fig.savefig(tmp, format=ext, bbox_inches="tight")
            paths.append(p)
    plt.close(fig)
    return paths


#: the writer of every figure file (atomic, at the figures' print settings), for the
#: present layer's other figures (Fig. 1 measured, the ladder)
save_figure = _save


def _fraction(x: float) -> str:
    """2/3 for 0.6667 (a paper exponent as the paper writes it)."""
    f = Fraction(x).limit_denominator(12)
    return f"{f.numerator}/{f.denominator}" if f.denominator != 1 else f"{f.numerator}"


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


def hstop_points(hstop: xr.Dataset | None) -> dict[str, np.ndarray]:
    """The h_stop points a figure draws: ``theta``, ``gamma``, ``lambda_over_d``, ``h``
    (h_stop/d), ``err`` and ``kind`` per point. The "value" cases of one (θ, Γ, λ/d) are
    one point, the mean over their seeds (the ``seed`` coordinate of the case dimension)
    with its standard error (NaN with one seed); every bound stays a point of its own."""
    keys = ("theta", "gamma", "lambda_over_d", "h", "err", "kind")
    if not _has_cases(hstop):
        return {k: np.array([], dtype=str if k == "kind" else float) for k in keys}
    th = hstop["theta"].values.astype(float)
    g = hstop["gamma"].values.astype(float)
    lam = hstop["lambda_over_d"].values.astype(float)
    h = hstop["h_stop_over_d"].values.astype(float)
    kind = np.asarray([str(k) for k in hstop["kind"].values])
    if "seed" not in hstop.coords:
        return dict(zip(keys, (th, g, lam, h, np.full(h.shape, np.nan), kind)))
    rows: list[tuple] = []
    val = kind == "value"
    done: set[tuple] = set()
    for t, gg, ll in zip(th[val], g[val], lam[val]):
        key = (round(t, 9), round(gg, 9), round(ll, 9))
        if key in done:
            continue
        done.add(key)
        m = val & np.isclose(th, t) & np.isclose(g, gg) & np.isclose(lam, ll)
        hs = h[m]
        err = float(np.std(hs, ddof=1) / math.sqrt(hs.size)) if hs.size > 1 else math.nan
        rows.append((t, gg, ll, float(hs.mean()), err, "value"))
    rows += [(t, gg, ll, hh, math.nan, k) for t, gg, ll, hh, k
             in zip(th[~val], g[~val], lam[~val], h[~val], kind[~val])]
    cols = list(zip(*rows)) if rows else [[] for _ in keys]
    return {k: np.asarray(c, dtype=str if k == "kind" else float) for k, c in zip(keys, cols)}


def _plot_hstop(ax: plt.Axes, x: np.ndarray, h: np.ndarray, kinds: np.ndarray, color: str,
                marker: str, label: str, err: np.ndarray | None = None) -> None:
    """Values filled (with their standard error over seeds as a bar, where known); bounds
    open markers with an arrow towards where h_stop lies."""
    val = kinds == "value"
    ax.plot(x[val], h[val], linestyle="none", marker=marker, color=color, label=label)
    if err is not None:
        bar = val & np.isfinite(err)
        if bar.any():
            ax.errorbar(x[bar], h[bar], yerr=err[bar], fmt="none", ecolor=color, elinewidth=0.7,
                        capsize=1.5)
    for kind, sign in (("upper_bound", -1), ("lower_bound", +1)):
        sel = kinds == kind
        if not sel.any():
            continue
        ax.plot(x[sel], h[sel], linestyle="none", marker=marker, markerfacecolor="none",
                color=color, label=f"{label}: {kind.replace('_', ' ')}")
        for xi, hi in zip(x[sel], h[sel]):
            ax.annotate("", xy=(xi, hi * (1.35 if sign > 0 else 0.7)), xytext=(xi, hi),
                        arrowprops={"arrowstyle": "->", "color": color, "lw": 0.7})


def _inset(ax: plt.Axes, bounds: Sequence[float], xlabel: str, ylabel: str,
           fontsize: float) -> plt.Axes:
    """An inset of ``ax`` at ``bounds`` (axes fraction) with small labels and ticks."""
    ins = ax.inset_axes(list(bounds))
    ins.set_xlabel(xlabel, fontsize=fontsize, labelpad=1)
    ins.set_ylabel(ylabel, fontsize=fontsize, labelpad=1)
    ins.tick_params(labelsize=5)
    return ins


# ------------------------------------------------------------------------------ Fig. 3
def fig03(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """h_stop/d against tan θ at Γ = 0 and 0.21 with the Eq. 1 fits and the paper's Eq. 1
    curves; inset h_stop/d against θ/θ1."""
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\tan\theta$")
    ax.set_ylabel(r"$h_{stop}/d$")
    ins = _inset(ax, [0.56, 0.5, 0.4, 0.45], r"$\theta/\theta_1$", r"$h_{stop}/d$", 6)
    pts = hstop_points(hstop)
    if not pts["h"].size:
        _nodata(ax)
        _nodata(ins, "no data")
    else:
        kinds, gam, lam, theta, h = (pts[k] for k in ("kind", "gamma", "lambda_over_d",
                                                      "theta", "h"))
        wanted = [g for g in paper.FIG3_GAMMAS if np.any(np.isclose(gam, g))]
        others = sorted({round(g, 6) for g in gam} - set(paper.FIG3_GAMMAS))
        groups = wanted if wanted else others[:2]
        hmax = float(np.nanmax(h))
        starts = []
        for k, g in enumerate(groups):
            starts.append(len(ax.get_legend_handles_labels()[0]))
            sel = np.isclose(gam, g) & np.isclose(lam, paper.LAMBDA_OVER_D)
            if not sel.any():
                sel = np.isclose(gam, g)
            c, m = f"C{k}", "os"[k % 2]
            x = np.tan(np.radians(theta[sel]))
            _plot_hstop(ax, x, h[sel], kinds[sel], c, m, f"Γ = {g:g}", pts["err"][sel])
            fit = _one(fits, "eq1", gamma=g, lambda_over_d=paper.LAMBDA_OVER_D) or \
                _one(fits, "eq1", gamma=g)
            if fit is not None and fit.converged:
                t1, t2, L = (fit.value(p) for p in ("theta1_deg", "theta2_deg", "L"))
                tt = np.linspace(t1 + 0.05, max(theta[sel].max(), t1 + 0.1) + 1.0, 200)
                ax.plot(np.tan(np.radians(tt)), laws.flow_rule_hstop(tt, t1, t2, L), "--",
                        color=c, lw=0.9, label=laws.law("eq1").legend(
                            fit, tag=f"Γ = {g:g}", std=False).replace(", θ2", ",\nθ2"))
                v = kinds[sel] == "value"
                ins.plot(theta[sel][v] / t1, h[sel][v], m, color=c, ms=2.5)
            else:
                # in the legend (its own column), clear of the data and the inset; the whole
                # reason, wrapped (cut at 45 characters it read "h_stop...)")
                why = "no fit" if fit is None else (fit.message or "no reason given")
                ax.plot([], [], " ", label="\n".join(textwrap.wrap(
                    f"Eq. 1, Γ = {g:g}: fit failed ({why})", 34)))
            # the paper's Eq. 1 at this Γ, over the angles of the data (where h_stop stays
            # within twice the data's): a broad pale line, seen under a fit that follows it
            pf = _paper_fit("eq1", gamma=g)
            if pf is not None:
                t1, t2, L = (pf.value(p) for p in ("theta1_deg", "theta2_deg", "L"))
                tt = np.linspace(max(theta[sel].min(), t1 + 0.05), theta[sel].max(), 200)
                hp = laws.flow_rule_hstop(tt, t1, t2, L)
                inside = np.isfinite(hp) & (hp <= 2 * hmax)
                ax.plot(np.tan(np.radians(tt[inside])), hp[inside], "-", color=c, **PAPER_LINE,
                        label=laws.law("eq1").legend(pf, tag=f"paper, Γ = {g:g}", std=False)
                        .replace(", θ2", ",\nθ2"))
        if not ins.lines:
            _nodata(ins, "θ1 unavailable:\nEq. 1 fit failed")
        ax.set_ylim(bottom=0)
        # one column per Gamma (points, bounds, Eq. 1, paper), padded to the same length so
        # that a column is one Gamma: the legend as wide as the axes
        hs, ls = ax.get_legend_handles_labels()
        cols = [list(zip(hs, ls))[i0:i1] for i0, i1 in zip(starts, [*starts[1:], len(hs)])]
        blank = (matplotlib.lines.Line2D([], [], linestyle="none", marker="none"), "")
        rows = max((len(c) for c in cols), default=0)
        cells = [cell for c in cols for cell in c + [blank] * (rows - len(c))]
        if cells:
            ax.legend(*zip(*cells), fontsize=5.5, handlelength=1.6, loc="upper center",
                      bbox_to_anchor=(0.5, -0.2), ncol=len(groups))
        if ax.get_legend() is not None:
            for t in ax.get_legend().get_texts():
                if "fit failed" in t.get_text():
                    t.set_color("firebrick")
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig03", formats)


# ------------------------------------------------------------------------------ Fig. 4 / 8
def _stress_panels(axs, sweep, idx, styles, tan_lines: Sequence[float]) -> None:
    """(a) σzz/σxx(z) with the isotropic 1, (b) σzx/σzz(z) with tan θ of each angle (dotted);
    the scenes' entries go in (a)'s legend, the reference lines' in (b)'s."""
    ax_a, ax_b = axs
    ax_a.set_xlabel(r"$\sigma_{zz}/\sigma_{xx}$")
    ax_b.set_xlabel(r"$\sigma_{zx}/\sigma_{zz}$")
    for ax in axs:
        ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax_a)
        _nodata(ax_b)
        return
    for s in idx:
        st = styles[s]
        za, ra = _zprof(sweep, s, _ratio(_arr(sweep, s, "sigma_zz"), _arr(sweep, s, "sigma_xx")))
        zb, rb = _zprof(sweep, s, _ratio(_shear(sweep, s), _arr(sweep, s, "sigma_zz")))
        ax_a.plot(ra, za, **st)
        ax_b.plot(rb, zb, **st)
    ax_a.axvline(1.0, ls="--", color="k", lw=0.7)
    for k, t in enumerate(tan_lines):
        ax_b.axvline(math.tan(math.radians(t)), ls=":", color="0.4", lw=0.7,
                     label=r"$\tan\theta$ (steady flow)" if k == 0 else None)
    ax_b.plot([], [], ls="--", color="k", lw=0.7, label=r"(a): $\sigma_{zz}=\sigma_{xx}$")
    ax_a.set_xlim(0, 2)
    ax_b.set_xlim(0, 1)


def _phi_points(ax, sweep, pts, x_key: str, color: Any, marker: str = "o") -> None:
    """Bulk φ of the scenes ``pts`` against ``x_key`` with their bars (:func:`_bulk_spread`)."""
    for s in pts:
        e = _bulk_spread(sweep, s)
        ax.errorbar(_num(sweep, s, x_key), _num(sweep, s, "phi_bulk"),
                    yerr=e if math.isfinite(e) else None, ms=3.5, elinewidth=0.6, capsize=1.5,
                    **_point_style(_steady(sweep, s), color, marker))


def fig04(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """(a) σzz/σxx(z), (b) σzx/σzz(z) for the largest N at each θ; (c) φ(z) at θ = 28° for
    each N (lines Γ = 0, markers Γ = 0.21); (d) bulk φ against θ with the Eq. 2 fit and
    the paper's Eq. 2."""
    sweep = ensemble(sweep)
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    nv = [s for s in grav if _num(sweep, s, "gamma") == 0.0] or grav
    sel = []
    for th in sorted({_num(sweep, s, "theta") for s in nv}):
        sel += _largest_n(sweep, [s for s in nv if _num(sweep, s, "theta") == th])[:1]
    st_ab = {s: _style(sweep, s, k) for k, s in enumerate(sel)}
    _stress_panels((a, b), sweep, sel, st_ab, sorted({_num(sweep, s, "theta") for s in sel}))
    for s in sel:
        a.plot([], [], label=_label(sweep, s, ("theta", "N")), **st_ab[s])
    note_a = (f"(a), (b): the paper shows N = {paper.FIG4_N}; the largest N run at each θ is "
              "shown" if sel and any(int(_num(sweep, s, "n_paper")) != paper.FIG4_N
                                     for s in sel) else None)
    # (c)
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    at28 = [s for s in grav if _num(sweep, s, "theta") == paper.FIG4C_THETA]
    at28 = [s for s in at28 if _num(sweep, s, "gamma") in paper.FIG4C_GAMMAS]
    if not at28:
        _nodata(c)
    ns = sorted({int(_num(sweep, s, "n_paper")) for s in at28})
    for s in at28:
        k = ns.index(int(_num(sweep, s, "n_paper")))
        st = _style(sweep, s, k)
        phi = _arr(sweep, s, "phi")
        z, p = _zprof(sweep, s, phi)
        if _num(sweep, s, "gamma") == 0.0:
            st["marker"] = "none"
        else:
            st["linestyle"] = "none"
        c.plot(p, z, label=_label(sweep, s, ("N", "gamma")), **st)
        _band(c, sweep, s, "phi", z, color=st["color"], keep=_zkeep(sweep, s, phi))
    if at28:
        c.set_xlim(0.3, 0.7)
    # (d)
    dd.set_xlabel(r"$\theta$ (°)")
    dd.set_ylabel(r"$\phi$")
    pts = [s for s in grav if np.isfinite(_num(sweep, s, "phi_bulk"))]
    if not pts:
        _nodata(dd)
    _phi_points(dd, sweep, pts, "theta", "C0")
    if pts:
        dd.plot([], [], **_point_style(True, "C0"), label="(d) DEM")
        dd.plot([], [], "|", color="C0", label="(d) " + _bulk_bar_note(sweep))
    if pts and not all(_steady(sweep, s) for s in pts):
        dd.plot([], [], **_point_style(False, "C0"), label="(d) not steady")
    f2 = _one(fits, "eq2")
    thetas = [_num(sweep, s, "theta") for s in pts]
    if f2 is not None and f2.converged:
        tc = float(f2.extra.get("theta_c_deg", math.nan))
        th = np.linspace(min(tc, *thetas) if pts else tc, max([30.0, *thetas]), 50)
        # on two lines: on one the legend was as wide as the panel
        dd.plot(th, paper.PHI_MAX - f2.value("c3D") * (th - tc), "-", color="k", lw=0.8,
                label="(d) " + laws.law("eq2").legend(f2))
    else:
        _failed_note(dd, "Eq. 2", f2)
    p2, tc_paper = _paper_fit("eq2"), _paper_value("theta1_deg", gamma=0.0)
    if p2 is not None and tc_paper is not None and pts:
        th = np.linspace(tc_paper, max([30.0, *thetas]), 50)
        dd.plot(th, paper.PHI_MAX - p2.value("c3D") * (th - tc_paper), "-", color="0.3",
                **PAPER_LINE, label=f"(d) paper: c3D = {p2.value('c3D'):g}, θc = {tc_paper:g}°")
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
        if ax in (b, c):
            _legend(ax, loc="best")
    fig.tight_layout(pad=0.4)
    # (d)'s entries (points, bars, Eq. 2 and the paper's) under the figure too: inside the
    # panel they covered its points wherever they went
    _legend_under_figure(fig, a, ncol=2, title=" ".join(
        t for t in (note_a, _spread_note(sweep)) if t) or None, also=(dd,))
    if note_a and not a.get_legend_handles_labels()[0]:
        _note(a, note_a, y=0.98, va="top")
    return _save(fig, outdir, "fig04", formats)


def fig08(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """θ = 20°: (a) σzz/σxx(z), (b) σzx/σzz(z) with tan 20°, (c) φ(z) for every N and Γ;
    (d) bulk φ against Γ for each N, with bars, φ_max and the paper's <φ>."""
    sweep = ensemble(sweep)
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    vib = _idx(sweep, "vibration")
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    _stress_panels((a, b), sweep, vib, styles,
                   sorted({_num(sweep, s, "theta") for s in vib}) or [20.0])
    _proxies(a, entries)
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    if not vib:
        _nodata(c)
    for s in vib:
        phi = _arr(sweep, s, "phi")
        z, p = _zprof(sweep, s, phi)
        c.plot(p, z, **styles[s])
        _band(c, sweep, s, "phi", z, color=styles[s]["color"], keep=_zkeep(sweep, s, phi))
    if vib:
        c.set_xlim(0.3, 0.7)
    dd.set_xlabel(r"$\Gamma$")
    dd.set_ylabel(r"$\langle\phi\rangle$")
    pts = [s for s in vib if np.isfinite(_num(sweep, s, "phi_bulk"))]
    if not pts:
        _nodata(dd)
    for s in pts:  # the colours of the profiles (N), told in the legend under the figure
        _phi_points(dd, sweep, [s], "gamma", styles[s]["color"])
    if pts:
        dd.plot([], [], "|", color="0.3", label="(d) " + _bulk_bar_note(sweep))
    dd.axhline(paper.PHI_MAX, ls="--", color="k", lw=0.7,
               label=rf"(d) $\phi_{{max}}$ = {paper.PHI_MAX:g}")
    thetas = sorted({_num(sweep, s, "theta") for s in pts})
    pb = _paper_value("phi_bulk", theta=thetas[0]) if len(thetas) == 1 else None
    if pb is not None:
        dd.axhline(pb, ls="-", color="0.3", **PAPER_LINE, label=f"(d) paper: <φ> = {pb:g}")
    fb = _one(fits, "phi_bulk")
    if fb is not None and not fb.converged:
        _failed_note(dd, "<φ>", fb, y=0.15)
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
    _legend(b, loc="lower right")
    fig.tight_layout(pad=0.4)
    _legend_under_figure(fig, a, ncol=3, title=_spread_note(sweep), also=(dd,))
    return _save(fig, outdir, "fig08", formats)


# ------------------------------------------------------------------------------ Fig. 5 / 9
#: characters a line of a failed-fit note in a full-width panel (5 pt): it stays in the axes
_NOTE_CHARS = 80


def _velocity_panel(ax, sweep, idx, fits, key_fit: str, styles) -> None:
    """v/√(gd)(z) of the scenes ``idx`` (markers, their band over seeds) with their Eq. 4
    (Bagnold, or linear where it fits better: dotted) or Eq. 7 fits (lines); the kinds of
    line get legend entries."""
    d = _d(sweep) if _n_scenes(sweep) else 1.0
    vs = velocity_scale(d)
    ax.set_xlabel(r"$v/\sqrt{gd}$")
    ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax)
        return
    y = 0.97
    kinds: set[str] = set()
    for s in idx:
        st = styles[s]
        vx = _arr(sweep, s, "vx") / vs
        z, v = _zprof(sweep, s, vx)
        ax.plot(v, z, linestyle="none", marker=st["marker"], color=st["color"],
                markerfacecolor=st["markerfacecolor"], ms=2.5)
        _band(ax, sweep, s, "vx", z, scale=vs, color=st["color"], keep=_zkeep(sweep, s, vx))
        h = _num(sweep, s, "h_over_d")
        zz = np.linspace(0, h, 100)
        if key_fit == "eq4":
            bag = _scene_fit(fits, "eq4_bagnold", sweep, s)
            lin = _scene_fit(fits, "eq4_linear", sweep, s)
            better = (bag.extra.get("better") if bag is not None else "none")
            if better == "linear" and lin is not None and lin.converged:
                ax.plot(lin.value("b_linear") * zz + lin.value("v0_linear"), zz, ":",
                        color=st["color"])
                kinds.add("linear")
            elif bag is not None and bag.converged:
                ax.plot(laws.bagnold_profile(zz, bag.value("a_bagnold"), h), zz,
                        st["linestyle"], color=st["color"])
                kinds.add("eq4")
            else:
                y -= 0.055 * _failed_note(ax, "Eq. 4" + f" ({_label(sweep, s)})", bag, y=y,
                                          wrap_at=_NOTE_CHARS)
        else:
            f7 = _scene_fit(fits, "eq7", sweep, s)
            if f7 is not None and f7.converged:
                ax.plot(laws.exponential_profile(zz, f7.value("vs_over_sqrt_gd"),
                                                 f7.value("xi_over_d"), h), zz,
                        st["linestyle"], color=st["color"])
                kinds.add("eq7")
            elif _num(sweep, s, "gamma") > 0:
                y -= 0.055 * _failed_note(ax, "Eq. 7" + f" ({_label(sweep, s, ('N', 'gamma'))})",
                                          f7, y=y, wrap_at=_NOTE_CHARS)
    for kind, text, ls in (("eq4", "line: Eq. 4 (Bagnold) fit", "-"),
                           ("linear", "dotted: linear fit (fits better)", ":"),
                           ("eq7", "line: Eq. 7 fit", "-")):
        if kind in kinds:
            ax.plot([], [], ls, color="0.3", label=text)
    if y < 0.97:  # room above the profiles for the notes (they printed over the profiles)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, lo + (hi - lo) / max(y - 0.03, 0.3))


#: where the flow curves' guide legend may go, in order (the curves rise to the right)
_GUIDE_LOCS = ("lower right", "upper left", "lower left", "upper right")


def _shear_panels(ax_s, ax_f, sweep, idx, guide_power: float, styles) -> None:
    """σ/(ρgd)(z) (with its band over seeds) and the flow curves σ–γ̇ of the scenes ``idx``
    with the σ ∝ γ̇^n guide. A scene that does not flow (:func:`_arrested`) is left out of
    the flow curves, and named on the panel: its shear rate, decades below the flowing
    scenes', stretched the log axis over 6 decades."""
    ax_s.set_xlabel(r"$\sigma/\rho g d$")
    ax_s.set_ylabel(r"$z/d$")
    ax_f.set_xlabel(r"$\dot\gamma\sqrt{d/g}$")
    ax_f.set_ylabel(r"$\sigma/\rho g d$")
    if not idx:
        _nodata(ax_s)
        _nodata(ax_f)
        return
    d = _d(sweep)
    ss, gs = stress_scale(d, _rho(sweep)), shear_rate_scale(d)
    xs, ys, still = [], [], []
    zz = sweep["z_over_d"].values
    for s in idx:
        st = styles[s]
        sg = _shear(sweep, s) / ss
        z, sp = _zprof(sweep, s, sg)
        ax_s.plot(sp, z, ms=2.5, **st)
        _band(ax_s, sweep, s, "sigma_xz", z, scale=ss, color=st["color"],
              keep=_zkeep(sweep, s, sg))
        if _arrested(sweep, s):
            still.append(s)
            continue
        h = _num(sweep, s, "h_over_d")
        sr = _arr(sweep, s, "shear_rate") / gs
        keep = (zz > 0) & (zz <= h) & np.isfinite(sr) & np.isfinite(sg) & (sr > 0) & (sg > 0)
        ax_f.plot(sr[keep], sg[keep], linestyle="none", marker=st["marker"], ms=2.5,
                  color=st["color"], markerfacecolor=st["markerfacecolor"])
        xs += list(sr[keep])
        ys += list(sg[keep])
    if still:
        names = "; ".join(_label(sweep, s) for s in still)
        _note(ax_f, "\n".join(textwrap.wrap(
            f"not flowing (v < {FLOWING_V_OVER_SQRT_GD:g}√(gd)), not drawn: {names}", 60)),
            y=0.98, va="top")
    if xs:
        _log(ax_f)
        guide = _guide_x(xs, ys, guide_power)
        if guide is not None:
            ax_f.plot(*guide, "--", color="k", lw=0.7,
                      label=rf"$\sigma\propto\dot\gamma^{{{guide_power:g}}}$ (guide)")
        # its legend: _legend_clear(ax_f, ...) once the figure's layout is final
    elif not still:
        _nodata(ax_f, "no point with σ > 0 and γ̇ > 0")


def fig05(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """(a) v/√(gd)(z) of the gravity scenes with the Eq. 4 (or linear, where it fits better)
    curves; (b) σxz/(ρgd)(z) and (c) flow curves σ–γ̇ at Γ = 0 with the σ ∝ γ̇² guide.
    Colour: θ and N; marker: Γ (:func:`_styles`)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    styles, entries = _styles(sweep, grav) if grav else ({}, [])
    _proxies(a, entries)
    _velocity_panel(a, sweep, grav, fits, "eq4", styles)
    nv = [s for s in grav if _num(sweep, s, "gamma") == 0.0]
    _shear_panels(b, c, sweep, nv, 2.0, styles)
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(c, _GUIDE_LOCS)
    # under the figure, not under (a): there the scenes' legend covered (a)'s x label and
    # tight_layout squeezed (a) until its failed-fit notes printed over each other
    _legend_under_figure(fig, a, ncol=3, title=_spread_note(sweep))
    return _save(fig, outdir, "fig05", formats)


def fig09(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """θ = 20°: (a) σxz/(ρgd)(z), (b) flow curves with the σ ∝ γ̇^{1/2} guide, (c)
    v/√(gd)(z) with the Eq. 7 fits. Colour: N; marker: Γ."""
    sweep = ensemble(sweep)
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    vib = _idx(sweep, "vibration")
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    _shear_panels(a, b, sweep, vib, 0.5, styles)
    _proxies(c, entries)
    _velocity_panel(c, sweep, vib, fits, "eq7", styles)
    _legend_below(c, ncol=3)
    if c.get_legend() is not None and _spread_note(sweep):
        c.get_legend().set_title(_spread_note(sweep), prop={"size": 5.5})
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(b, _GUIDE_LOCS)
    return _save(fig, outdir, "fig09", formats)


# ------------------------------------------------------------------------------ Fig. 6
def fig06(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """h_stop/d against Γ/Γc at θ/θc ≈ 1.05 (Γc from the straight-line fit), with the
    paper's Γc: where its line h0 (1 − Γ/Γc) would reach 0 on this axis."""
    fig, axes = _figure(height=2.5)
    ax = axes[0, 0]
    ax.set_ylabel(r"$h_{stop}/d$")
    f = _one(fits, "gamma_c")
    ok = f is not None and f.converged
    ax.set_xlabel(r"$\Gamma/\Gamma_c$" if ok else r"$\Gamma$ ($\Gamma_c$ unavailable)")
    theta = f.extra.get("theta_deg") if f is not None else None
    pts = hstop_points(hstop)
    if not pts["h"].size or theta is None or not np.isfinite(theta):
        _nodata(ax)
    else:
        sel = np.isclose(pts["theta"], float(theta)) & \
            np.isclose(pts["lambda_over_d"], paper.LAMBDA_OVER_D)
        g, h = pts["gamma"][sel], pts["h"][sel]
        gc = f.value("Gamma_c") if ok else 1.0
        _plot_hstop(ax, g / gc, h, pts["kind"][sel], "C0", "o",
                    f"DEM, θ = {float(theta):g}° (θ/θc = "
                    f"{float(f.extra.get('theta_over_theta_c', math.nan)):.3f})",
                    pts["err"][sel])
        h0 = f.value("h0_over_d") if ok else math.nan
        if ok:
            x = np.linspace(0, 1, 20)
            ax.plot(x, h0 * (1 - x), "--", color="k", lw=0.8,
                    label=laws.law("gamma_c").legend(f, parameters=["Gamma_c"]))
        gc_paper = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO})
        if gc_paper is not None:
            xp = gc_paper / gc
            if ok:  # the paper's line through this run's h0
                ax.plot([0, xp], [h0, 0], "-", color="0.3", **PAPER_LINE,
                        label=f"paper: Γc = {gc_paper:g} (DEM), h0 (1 − Γ/Γc)")
            else:
                ax.axvline(xp, ls="-", color="0.3", **PAPER_LINE,
                           label=f"paper: Γc = {gc_paper:g} (DEM)")
        ax.set_ylim(bottom=0)
    if not ok:
        _failed_note(ax, "Γc", f, y=0.85)
    fig.tight_layout(pad=0.4)
    _legend_clear(ax)
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig06", formats)


# ------------------------------------------------------------------------------ Fig. 7
def fig07(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """v_s/√(gh) against h/h_stop^eff with the Eq. 6 fit; inset v/v_s.

    The axis is h/h_stop_NV, the reading of h_stop^eff under which the paper's 0.108 holds
    (``hstop_eff=nv``, docs/explanation/observables.md); the legend also gives β̃ with the d/λ factor.
    Scenes left out of the fits (stopped, or h below h_stop_NV) are grey crosses.
    """

    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$h/h_{stop}^{eff}$, $h_{stop}^{eff} = h_{stop,NV}$")
    ax.set_ylabel(r"$v_s/\sqrt{gh}$")
    # clear of the main y axis (its label printed over that spine)
    ins = _inset(ax, [0.15, 0.57, 0.33, 0.37], r"$h/h_{stop}^{eff}$", r"$v/v_s$", 5)
    nv = theta_c_of(fits)
    ft = froude_of(fits)
    grav = _idx(sweep, "gravity")
    if not grav:
        _nodata(ax)
        _nodata(ins, "no data")
    elif nv is None or not nv.converged:
        _nodata(ax, "h_stop^eff unavailable:\nΓ = 0 flow-rule fit failed")
        _nodata(ins, "no data")
    elif ft is None:
        _nodata(ax, "no Eqs. 5-6 table stored with the fits")
        _nodata(ins, "no data")
    else:
        x = ft["h_over_h_stop_nv"].values
        ys, r = ft["surface_froude"].values, ft["v_over_vs"].values
        st = ft["steady"].values.astype(bool)
        out = ~(ft["flowing"].values.astype(bool) & ft["above_h_stop"].values.astype(bool))
        if out.any():
            ax.plot(x[out], ys[out], "x", color="0.6", ms=3,
                    label="left out: stopped or h ≤ h_stop")
            ins.plot(x[out], r[out], "x", color="0.6", ms=2)
        thetas = sorted(set(ft["theta"].values.astype(float)))
        for k, th in enumerate(thetas):
            for s in (True, False):
                m = np.isclose(ft["theta"].values, th) & (st == s) & ~out
                if m.any():
                    lab = f"θ = {th:g}°" + ("" if s else " (not steady)")
                    ax.plot(x[m], ys[m], label=lab, **_point_style(s, f"C{k}", MARKERS[k]))
                    ins.plot(x[m], r[m], ms=2.5, **_point_style(s, f"C{k}", MARKERS[k]))
        fs = _one(fits, "eq6_surface", hstop_eff="nv")
        if fs is not None and fs.converged and np.isfinite(x).any():
            xx = np.linspace(1, max(np.nanmax(x), 1.5), 20)
            ax.plot(xx, fs.value("c_surface") * (xx - 1), "--", color="k", lw=0.8,
                    label=laws.law("eq6_surface").legend(fs))
        else:
            _failed_note(ax, "Eq. 6", fs, y=0.5)
        c_paper = _paper_value("c_surface", hstop_eff="nv")
        if c_paper is not None and np.isfinite(x).any():
            xx = np.linspace(1, max(np.nanmax(x), 1.5), 20)
            ax.plot(xx, c_paper * (xx - 1), "-", color="0.3", **PAPER_LINE,
                    label=f"paper: {c_paper:g} (h/h_stop_NV − 1)")
        r_paper = _paper_value("v_over_vs")
        if r_paper is not None:
            ins.axhline(r_paper, ls="-", color="0.3", **PAPER_LINE)
        for tok, lab in (("nv", "h_stop_NV"), ("nv_x_d_over_lambda", "h_stop_NV d/λ")):
            fb = _one(fits, "eq6_beta", hstop_eff=tok)
            if fb is not None and fb.converged:
                ax.plot([], [], " ", label=f"β̃ = {fb.value('beta_tilde'):.3f} ± "
                        f"{fb.std('beta_tilde'):.3f} on h/{lab}")
        fr = _one(fits, "eq6_ratio")
        if fr is not None and fr.converged:
            ins.axhline(fr.value("v_over_vs"), ls="--", color="k", lw=0.6)
            ax.plot([], [], "--", color="k", lw=0.6,
                    label=f"inset: <v/v_s> = {fr.value('v_over_vs'):.2f}"
                    + (f" (paper {r_paper:g}, pale)" if r_paper is not None else ""))
        # under the axes: inside, its 7 lines lay over the Eq. 6 line and the points
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    ax.set_title(NO_EXPERIMENT, fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig07", formats)


# ------------------------------------------------------------------------------ Fig. 10
#: the Fig. 10 points as the fits store them (dimension ``xi_point``): what a figure needs
#: and the names it accepts for it (a coordinate on ``xi_point`` cannot be named ``gamma``
#: or ``seed`` when the fits Dataset has those names on its ``fit`` or ``seed`` dimensions)
XI_POINT_FIELDS = ("gamma", "seed", "n_paper", "steady", "xi_over_d", "delta_over_beta_d",
                   "xi_over_d_std", "delta_over_beta_d_std")


def xi_points(fits: Fits | None) -> dict[str, np.ndarray] | None:
    """The ξ/d and δ/(βd) points of Fig. 10 stored in the fits (dimension ``xi_point``,
    variables ``xi_over_d`` and ``delta_over_beta_d``, coordinates ``gamma`` and ``seed``,
    optionally ``n_paper``, ``steady`` and the fits' own ``*_std``; each may also be named
    ``xi_point_<name>`` or ``xi_<name>``), or None when the fits have none."""
    if fits is None or "xi_point" not in fits.dims:
        return None
    on = {str(v) for v in fits.variables if fits[v].dims == ("xi_point",)}
    out: dict[str, np.ndarray] = {}
    for want in XI_POINT_FIELDS:
        for name in (want, f"xi_point_{want}", f"xi_{want}"):
            if name in on:
                out[want] = np.asarray(fits[name].values)
                break
    missing = [k for k in ("gamma", "xi_over_d", "delta_over_beta_d") if k not in out]
    if missing:
        raise ValueError(f"fits: dimension xi_point without {', '.join(missing)} "
                         f"(has {', '.join(sorted(on)) or 'nothing'})")
    return out


def _xi_means(pts: dict[str, np.ndarray], key: str) -> list[tuple[float, int, float, float, bool]]:
    """(Γ, N, mean, bar, steady) per (Γ, N) of the stored points ``key``: the mean over the
    seeds and its standard error; with one seed the fit's own std where stored (else none)."""
    g = pts["gamma"].astype(float)
    n = np.nan_to_num(pts["n_paper"].astype(float), nan=0.0) if "n_paper" in pts else \
        np.zeros(g.shape)
    y = pts[key].astype(float)
    std = pts[f"{key}_std"].astype(float) if f"{key}_std" in pts else np.full(g.shape, np.nan)
    st = pts["steady"].astype(bool) if "steady" in pts else np.ones(g.shape, bool)
    out = []
    for gg, nn in sorted({(float(a), float(b)) for a, b in zip(g, n)}):
        m = np.isclose(g, gg) & (n == nn) & np.isfinite(y)
        if not m.any():
            continue
        k = int(m.sum())
        bar = float(np.std(y[m], ddof=1) / math.sqrt(k)) if k > 1 else float(std[m][0])
        out.append((gg, int(nn), float(y[m].mean()), bar, bool(st[m].all())))
    return out


def fig10(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """ξ/d (Eq. 7, blue) and δ/(βd) (Eq. 12 with β of Eq. 9, red) against Γ, the points the
    fits stored (:func:`xi_points`: mean ± standard error over seeds), with the power law
    fits and the paper's 1/Γ guide (its scale: δ/(βd) = 1/(κβ) at the Fig. 13 Γ, with the
    paper's κ and Eq. 9's β)."""
    fig, axes = _figure(height=2.6)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"$\xi/d$, $\delta/\beta d$")
    pts = xi_points(fits)
    xi = _xi_means(pts, "xi_over_d") if pts else []
    de = _xi_means(pts, "delta_over_beta_d") if pts else []
    ns = sorted({p[1] for p in xi + de})
    for rows, col, dx in ((xi, "tab:blue", 1.0), (de, "tab:red", 1.02)):
        for g, n, y, bar, st in rows:
            ax.errorbar(g * dx, y, yerr=bar if math.isfinite(bar) else None, ms=3.5,
                        **_point_style(st, col, MARKERS[ns.index(n)]))
    if len(ns) > 1 or (ns and ns[0] > 0):
        for k, n in enumerate(ns):
            ax.plot([], [], **_point_style(True, "0.3", MARKERS[k]), label=f"N={n}")
    if xi or de:
        if xi:
            ax.plot([], [], **_point_style(True, "tab:blue"), label=r"$\xi/d$ (Eq. 7)")
        if de:
            ax.plot([], [], **_point_style(True, "tab:red"), label=r"$\delta/\beta d$ (Eq. 12)")
        if not all(p[4] for p in xi + de):
            ax.plot([], [], **_point_style(False, "0.3"), label="not steady")
        seeds = len(set(pts["seed"].tolist())) if "seed" in pts else 1
        if seeds > 1:
            ax.plot([], [], "|", color="0.3", label=f"bars: ± s.e. over {seeds} seeds")
        _log(ax)
        gs = [p[0] for p in xi + de]
        g = np.geomspace(min(gs) * 0.8, max(gs) * 1.2, 20)
        kappa = _paper_value("kappa", theta=20.0, N=paper.FIG13_N, gamma=paper.FIG13_GAMMA)
        if kappa is not None:
            a0 = paper.FIG13_GAMMA / (kappa * paper.EQ9_BETA)
            ax.plot(g, a0 / g, "--", color="k", lw=0.7,
                    label=rf"paper: $\propto 1/\Gamma$, $1/(\kappa\beta)$ at "
                          rf"$\Gamma$ = {paper.FIG13_GAMMA:g} (κ = {kappa:g}, β = "
                          rf"{_fraction(paper.EQ9_BETA)})")
        for key, col in (("xi_power", "tab:blue"), ("delta_power", "tab:red")):
            fp = _one(fits, key, **({"temperature": "total"} if key == "delta_power" else {}))
            if fp is not None and fp.converged:
                ax.plot(g, fp.value("xi_prefactor") * g ** fp.value("xi_exponent"), "-",
                        color=col, lw=0.7, label=laws.law(key).legend(fp))
            else:
                _failed_note(ax, "ξ/d power law" if key == "xi_power" else "δ/(βd) power law",
                             fp, y=0.12 if key == "xi_power" else 0.06)
        f9 = _one(fits, "eq9", temperature="total")
        if not de and (f9 is None or not f9.converged):
            _failed_note(ax, "Eq. 9 β (for δ/βd)", f9, y=0.2)
        # under the axes: inside it covered the points
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    else:
        vib = [s for s in _idx(ensemble(sweep), "vibration")
               if _num(ensemble(sweep), s, "gamma") > 0]
        _nodata(ax, NO_DATA + ("\n(no ξ/d point stored with the fits)" if vib else ""))
    return _save(fig, outdir, "fig10", formats)


# ------------------------------------------------------------------------------ Fig. 11
def fig11(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """γ̇√(d/g) against T/(gd) on the bulk bins of the vibrated scenes, with the Eq. 9 fits
    for the total T (markers) and the incoherent T (+), and the paper's 1.33 (T/gd)^{2/3}."""
    sweep = ensemble(sweep)
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/gd$")
    ax.set_ylabel(r"$\dot\gamma\sqrt{d/g}$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    xs = []
    if vib:
        styles, entries = _styles(sweep, vib)
        d = _d(sweep)
        ts, gs = temperature_scale(d), shear_rate_scale(d)
        z = sweep["z_over_d"].values
        inc = False
        for s in vib:
            h = _num(sweep, s, "h_over_d")
            sr = _arr(sweep, s, "shear_rate") / gs
            # the bulk bins Eq. 9 is fitted on
            bed, top = laws.law("eq9").z_margins_d
            band = (z >= bed) & (z <= h - top)
            st = styles[s]
            T = _arr(sweep, s, "T") / ts
            keep = band & np.isfinite(T) & np.isfinite(sr) & (T > 0) & (sr > 0)
            ax.plot(T[keep], sr[keep], linestyle="none", marker=st["marker"], ms=2.5,
                    color=st["color"], markerfacecolor=st["markerfacecolor"])
            xs += list(T[keep])
            if "T_incoherent" in sweep:
                Ti = _arr(sweep, s, "T_incoherent") / ts
                ki = band & np.isfinite(Ti) & np.isfinite(sr) & (Ti > 0) & (sr > 0)
                ax.plot(Ti[ki], sr[ki], linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                xs += list(Ti[ki])
                inc = inc or bool(ki.any())
        _proxies(ax, entries)
        if inc:
            ax.plot([], [], "+", color="0.3", label="+: incoherent T (same colours)")
    if xs:
        _log(ax)
        x = np.geomspace(min(xs), max(xs), 30)
        ax.plot(x, paper.EQ9_ALPHA * x ** paper.EQ9_BETA, ":", color="0.4", lw=0.8,
                label=rf"paper: ${paper.EQ9_ALPHA:g}\,(T/gd)^{{{_fraction(paper.EQ9_BETA)}}}$")
        for tname, ls, y in (("total", "--", 0.6), ("incoherent", "-.", 0.52)):
            f9 = _one(fits, "eq9", temperature=tname)
            tag = "T" if tname == "total" else "T_inc (+)"
            if f9 is not None and f9.converged:
                ax.plot(x, f9.value("alpha") * x ** f9.value("beta"), ls, color="k", lw=0.9,
                        label=laws.law("eq9").legend(f9, tag=tag))
            else:
                _failed_note(ax, "Eq. 9" if tname == "total" else "Eq. 9 (T_inc)", f9, y=y)
        # under the axes: inside (upper left) it lay over the bins and the fitted lines
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    else:
        _nodata(ax)
    return _save(fig, outdir, "fig11", formats)


# ------------------------------------------------------------------------------ Fig. 12
def _eq10_curve(ax, f10: FitResult, h: float, ls: str, color: Any) -> None:
    lo, hi = f10.extra.get("z_window", [0, h])
    zz = np.linspace(float(lo), float(hi), 50)
    ax.plot(f10.value("T0_over_Tmax") * np.exp(-zz / f10.value("ell_over_d")), zz, ls,
            color=color)


def fig12(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """T/T_max against z/d for the vibrated scenes with the Eq. 10 fits: the total T
    (markers, lines) and the incoherent T (+, dotted)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/T_{max}$")
    ax.set_ylabel(r"$z/d$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    styles, entries = _styles(sweep, vib) if vib else ({}, [])
    drawn, inc, inc_fit, tot_fit = False, False, False, False
    y = 0.97
    for s in vib:
        z, T = _zprof(sweep, s, _arr(sweep, s, "T"))
        if not (T > 0).any():
            continue
        T = T / np.nanmax(T)
        st = styles[s]
        h = _num(sweep, s, "h_over_d")
        ax.plot(T, z, linestyle="none", marker=st["marker"], ms=2.5, color=st["color"],
                markerfacecolor=st["markerfacecolor"])
        drawn = True
        if "T_incoherent" in sweep:
            zi, Ti = _zprof(sweep, s, _arr(sweep, s, "T_incoherent"))
            if (Ti > 0).any():
                ax.plot(Ti / np.nanmax(Ti), zi, linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                inc = True
                fi = _scene_fit(fits, "eq10", sweep, s, temperature="incoherent")
                if fi is not None and fi.converged:
                    _eq10_curve(ax, fi, h, ":", st["color"])
                    inc_fit = True
        f10 = _scene_fit(fits, "eq10", sweep, s, temperature="total")
        if f10 is not None and f10.converged:
            _eq10_curve(ax, f10, h, st["linestyle"], st["color"])
            tot_fit = True
        else:
            _failed_note(ax, f"Eq. 10 ({_label(sweep, s, ('N', 'gamma'))})", f10, y=y,
                         x=0.98, ha="right")
            y -= 0.06
    if drawn:
        _log(ax, y=False)
        _proxies(ax, entries)
        for ok, kw, text in (
                (True, {"marker": "o", "linestyle": "none"}, "markers: total T"),
                (inc, {"marker": "+", "linestyle": "none"}, "+: incoherent T"),
                (tot_fit, {"linestyle": "-"}, "line: Eq. 10 fit, total T"),
                (inc_fit, {"linestyle": ":"}, "dotted: Eq. 10 fit, incoherent T")):
            if ok:
                ax.plot([], [], color="0.3", label=text, **kw)
        _legend_below(ax, ncol=3)
    else:
        _nodata(ax)
    return _save(fig, outdir, "fig12", formats)


# ------------------------------------------------------------------------------ Fig. 13
def fig13(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """v_y/√(gd)(z) (a) at the phases of one period and (b) superposed, with the Eq. 12
    envelope ±γ exp(−κ z/d) and the paper's, for N = 62500 and Γ = 2.13 (or the nearest
    vibrated scene)."""
    sweep = ensemble(sweep)
    fig, axes = _figure(1, 2, height=2.6, sharey=True)
    a, b = axes[0]
    for ax in (a, b):
        ax.set_xlabel(r"$v_y/\sqrt{gd}$")
    a.set_ylabel(r"$z/d$")
    vib = [s for s in _idx(sweep, "vibration") if _num(sweep, s, "gamma") > 0]
    vib = [s for s in vib if np.isfinite(_arr(sweep, s, "vy_phase")).any()]
    if not vib:
        _nodata(a)
        _nodata(b)
        return _save(fig, outdir, "fig13", formats)
    s = min(vib, key=lambda j: (abs(math.log(int(_num(sweep, j, "n_paper")) / paper.FIG13_N)),
                                abs(_num(sweep, j, "gamma") - paper.FIG13_GAMMA)))
    d = _d(sweep)
    vs = velocity_scale(d)
    z = sweep["z_over_d"].values
    h = _num(sweep, s, "h_over_d")
    keep = (z > 0) & (z <= h)
    vyp = sweep["vy_phase"].sel(scene=s)
    st = _steady(sweep, s)
    ls = "-" if st else "--"
    omega_T = 2 * math.pi
    for k, ph in enumerate(sweep["phase"].values):
        v = np.asarray(vyp.sel(phase=ph).values, float) / vs
        if not np.isfinite(v[keep]).any():
            continue
        frac = ph / omega_T
        a.plot(v[keep], z[keep], ls, marker=MARKERS[k % len(MARKERS)], ms=2.5, color=f"C{k}",
               markerfacecolor=f"C{k}" if st else "none", label=f"t = {frac:.2f} T")
        b.plot(v[keep], z[keep], linestyle="none", marker="o", ms=2, color="0.4",
               markerfacecolor="0.4" if st else "none")
    a.axvline(0, color="0.6", lw=0.5)
    b.plot([], [], linestyle="none", marker="o", ms=2, color="0.4", label="v_y at every phase")
    zz = np.linspace(0, h, 100)
    f12 = _scene_fit(fits, "eq12", sweep, s)
    if f12 is not None and f12.converged:
        env = f12.value("gamma_vy") * np.exp(-f12.value("kappa") * zz)
        b.plot(env, zz, "-", color="k", lw=0.9, label="Eq. 12 fit: " + laws.law("eq12").legend(f12))
        b.plot(-env, zz, "-", color="k", lw=0.9)
    else:
        _failed_note(b, "Eq. 12", f12, y=0.97)
    # the paper's envelope (it states γ and κ, not δ/d = 1/κ)
    pv = {k: _paper_value(k, theta=20.0, N=paper.FIG13_N, gamma=paper.FIG13_GAMMA)
          for k in ("gamma_vy", "kappa")}
    if all(v is not None for v in pv.values()):
        p12 = FitResult("paper eq12", pv, {k: math.nan for k in pv}, True)
        env = p12.value("gamma_vy") * np.exp(-p12.value("kappa") * zz)
        pale = {"color": "firebrick", **PAPER_LINE}
        b.plot(env, zz, "-", label="paper: " + laws.law("eq12").legend(p12) + " (Γ = "
               f"{paper.FIG13_GAMMA:g}, N = {paper.FIG13_N})", **pale)
        b.plot(-env, zz, "-", **pale)
    title = _label(sweep, s, ("theta", "N", "gamma"))
    fig.suptitle(title, fontsize=7, y=1.0)
    for ax, t in zip((a, b), "ab"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    # under the figure, (a)'s phases then (b)'s curves: the profiles reach the top corners,
    # and a legend under each panel ran into the other's
    ha, la = a.get_legend_handles_labels()
    hb, lb = b.get_legend_handles_labels()
    fig.legend(ha + hb, la + lb, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=2,
               fontsize=5.5, handlelength=1.6, frameon=False)
    return _save(fig, outdir, "fig13", formats)


# ------------------------------------------------------------------------------ all
FIGURES: dict[str, tuple[str, Callable[..., list[Path]]]] = {
    "fig03": ("gravity-driven regime", fig03), "fig04": ("gravity-driven regime", fig04),
    "fig05": ("gravity-driven regime", fig05), "fig06": ("gravity-driven regime", fig06),
    "fig07": ("gravity-driven regime", fig07), "fig08": ("vibration-driven regime", fig08),
    "fig09": ("vibration-driven regime", fig09), "fig10": ("vibration-driven regime", fig10),
    "fig11": ("vibration-driven regime", fig11), "fig12": ("vibration-driven regime", fig12),
    "fig13": ("vibration-driven regime", fig13),
}


def law_figure(key: str, sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """The figure of a registered law that none of the paper's figures draws: the law's
    curve (its ``model`` over ``x_range``) for each converged fit, labelled with the
    registry's legend and the fit's condition; a failed fit says so. Written as
    ``outdir/<law.figure>.png``."""
    law = laws.law(key)
    fig, axes = _figure(height=2.6)
    ax = axes[0, 0]
    ax.set_title(f"{law.equation}: {law.description}", fontsize=6, loc="left")
    got = select_fits(_as_dataset(fits), key)
    y = 0.97
    x = np.linspace(*law.x_range, 100)
    for k in range(got.sizes["fit"]):
        f, cond = fit_at(got, k), str(got["condition"].isel(fit=k).values)
        if f.converged and law.model is not None:
            ax.plot(x, law.model(x, **f.params), "-", color=f"C{k % 10}",
                    label=f"{law.legend(f)} [{cond}]")
        elif not f.converged:
            _failed_note(ax, f"{law.equation} [{cond}]", f, y=y)
            y -= 0.06
    if not got.sizes["fit"]:
        _nodata(ax, f"no {law.equation} fit")
    _legend_below(ax)
    return _save(fig, outdir, law.figure or key, formats)


def figures_of_laws() -> dict[str, str]:
    """{figure name: law key} of the registered laws drawn by :func:`law_figure`."""
    return {(lw.figure or lw.key): lw.key for lw in laws.extra_laws()
            if (lw.figure or lw.key) not in FIGURES}


#: what each of the paper's figures needs from a study's grid (:func:`figures_fed_by`)
NEEDS: dict[str, str] = {
    "fig03": "h_stop chains",
    "fig04": "gravity-driven scenes",
    "fig05": "gravity-driven scenes at d/λ = 1/3",
    "fig06": "h_stop chains at two Γ or more at one angle (d/λ = 1/3)",
    "fig07": "gravity-driven scenes and h_stop chains at Γ = 0",
    "fig08": "vibration-driven scenes",
    "fig09": "vibration-driven scenes",
    "fig10": "vibrated scenes (Γ > 0) of the vibration-driven regime",
    "fig11": "vibrated scenes (Γ > 0) of the vibration-driven regime",
    "fig12": "vibrated scenes (Γ > 0) of the vibration-driven regime",
    "fig13": "vibrated scenes (Γ > 0) of the vibration-driven regime",
}


def _fed(sweep: xr.Dataset | None, hstop: xr.Dataset | None) -> dict[str, bool]:
    """Whether the grid of ``sweep`` (its scenes' coordinates) and ``hstop`` (its cases')
    feeds each paper figure (:data:`NEEDS`); data values are not looked at."""
    grav_all = _idx(sweep, "gravity")
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    vib = _idx(sweep, "vibration")
    vibg = [s for s in vib if _num(sweep, s, "gamma") > 0]
    cases = _has_cases(hstop)
    th = hstop["theta"].values.astype(float) if cases else np.array([])
    g = hstop["gamma"].values.astype(float) if cases else np.array([])
    lam = hstop["lambda_over_d"].values.astype(float) if cases else np.array([])
    at3 = np.isclose(lam, paper.LAMBDA_OVER_D)
    two_gammas = any(len({round(x, 9) for x in g[at3 & np.isclose(th, t)]}) >= 2
                     for t in set(th[at3].tolist()))
    return {"fig03": cases, "fig04": bool(grav_all), "fig05": bool(grav),
            "fig06": two_gammas, "fig07": bool(grav_all) and bool(np.isclose(g, 0.0).any()),
            "fig08": bool(vib), "fig09": bool(vib), "fig10": bool(vibg), "fig11": bool(vibg),
            "fig12": bool(vibg), "fig13": bool(vibg)}


def figures_fed_by(sweep: xr.Dataset | None, hstop: xr.Dataset | None,
                   fits: Fits | Pairs | None = None) -> list[str]:
    """The figures a study's grid feeds: the paper's figures for which ``sweep`` and
    ``hstop`` hold the scenes and chains one of their panels needs (:data:`NEEDS`, decided
    on the coordinates alone, so the planned grid of :func:`grid_datasets` will do), then
    the registered laws' own figures (:func:`figures_of_laws`; with ``fits``: only those
    whose law has a fit). In :data:`FIGURES`' order."""
    fed = _fed(sweep, hstop)
    out = [name for name in FIGURES if fed[name]]
    extra = figures_of_laws()
    ds = None if fits is None else _as_dataset(fits)
    for name, key in extra.items():
        if ds is None or select_fits(ds, key).sizes["fit"]:
            out.append(name)
    return out


def grid_datasets(points: Sequence[Any], cases: Sequence[Any] = ()
                  ) -> tuple[xr.Dataset | None, xr.Dataset | None]:
    """The planned grid as the (data-less) datasets :func:`figures_fed_by` reads: ``points``
    (:class:`granflow.model.sweep.ScenePoint`-like: ``name``, ``regime``, ``theta``,
    ``n_paper``, ``gamma``, ``lambda_over_d``) as a sweep of scenes with those coordinates,
    ``cases`` (:class:`granflow.model.sweep.HStopCase`-like: ``theta``, ``gamma``,
    ``lambda_over_d``) as an h_stop dataset; None for an empty list. A point or case listed
    more than once (once per seed) counts once."""
    by_name = {str(getattr(p, "name", f"scene{k}")): p for k, p in enumerate(points)}
    points = list(by_name.values())
    cases = list({tuple(float(getattr(c, k)) for k in ("theta", "gamma", "lambda_over_d")): c
                  for c in cases}.values())
    sweep = hstop = None
    if points:
        sweep = xr.Dataset(
            {"steady": ("scene", np.ones(len(points), int))},
            coords={"scene": list(by_name),
                    "regime": ("scene", [str(p.regime) for p in points]),
                    **{k: ("scene", [float(getattr(p, k)) for p in points])
                       for k in ("theta", "n_paper", "gamma", "lambda_over_d")}})
    if cases:
        hstop = xr.Dataset(coords={k: ("case", [float(getattr(c, k)) for c in cases])
                                   for k in ("theta", "gamma", "lambda_over_d")})
    return sweep, hstop


def not_fed_figure(name: str, outdir: str | os.PathLike,
                   formats: Sequence[str] = FORMATS) -> list[Path]:
    """Figure ``name`` as one statement: this study's grid does not feed it (it needs
    :data:`NEEDS`)."""
    fig, axes = _figure(height=1.2)
    ax = axes[0, 0]
    ax.set_axis_off()
    ax.text(0.5, 0.5, "\n".join(textwrap.wrap(
        f"{name}: {NOT_FED}; it needs {NEEDS[name]}.", 60)), transform=ax.transAxes,
        ha="center", va="center", fontsize=7, color="0.3")
    return _save(fig, outdir, name, formats)


def make_all(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits | Pairs | None,
             outdir: str | os.PathLike, names: Sequence[str] | None = None,
             formats: Sequence[str] = FORMATS) -> list[Path]:
    """Every figure (or those in ``names``) in ``formats``, the paper's and those of the
    registered laws (:func:`figures_of_laws`); returns the written paths. A paper figure
    the grid does not feed (:func:`figures_fed_by`) is one statement that says so
    (:func:`not_fed_figure`), not panels of "no data"."""
    fits = _as_dataset(fits)
    sweep = ensemble(sweep)
    extra = figures_of_laws()
    fed = _fed(sweep, hstop)
    paths: list[Path] = []
    for name in names or [*FIGURES, *extra]:
        with plt.rc_context(RC):
            if name in FIGURES and not fed[name]:
                paths += not_fed_figure(name, outdir, formats)
            elif name in FIGURES:
                paths += FIGURES[name][1](sweep, hstop, fits, outdir, formats)
            elif name in extra:
                paths += law_figure(extra[name], sweep, hstop, fits, outdir, formats)
            else:
                raise ValueError(f"unknown figure {name!r}; known: "
                                 f"{', '.join([*FIGURES, *extra])}")
    return paths


# ---------------------------------------------------------------------------------- ablation
def ablation_figure(rows: Sequence[dict[str, Any]], path: str | os.PathLike) -> Path:
    """One panel per law of the ablation table: each variant's value with its standard
    error (over realizations, column ``stderr_realizations``, where there are several; else
    the fit's own ``std``), the paper's value as a dashed line; a failed fit is marked,
    never drawn as a bar.

    ``rows`` are those of :func:`granflow.studies.ablation.variant_rows` (fits.csv rows with a
    ``variant`` column); ``path`` is the PNG written.
    """
    laws: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for row in rows:
        cond = row["condition"]
        for short in ("N=", "lambda_over_d="):  # the panel title: the law, not the scene
            cond = ", ".join(p for p in cond.split(", ") if not p.startswith(short))
        laws.setdefault((row["parameter"], cond), []).append(row)
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    n = max(len(laws), 1)
    ncols = 3
    nrows = math.ceil(n / ncols)
    fig, axes = _figure(nrows, ncols, height=1.9 * nrows)
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if not laws:
        _nodata(axes[0, 0], "no ablation rows")
    for ax, ((param, cond), group) in zip(axes.ravel(), laws.items()):
        by = {r["variant"]: r for r in group}
        for k, vid in enumerate(variants):
            r = by.get(vid)
            if r is None or r["value"] == "":
                ax.text(k, 0.0, "failed" if r is not None else "n/a", rotation=90, fontsize=5,
                        ha="center", va="bottom", transform=ax.get_xaxis_transform())
                continue
            # the spread over realizations where fits.csv has one, else the fit's own error
            err = r.get("stderr_realizations") or r.get("std") or 0.0
            ax.errorbar([k], [float(r["value"])], yerr=[float(err)], fmt="o", ms=3,
                        color=f"C{k}", capsize=2)
        paper = next((float(r["paper_value"]) for r in group if r["paper_value"] != ""), None)
        if paper is not None:
            ax.axhline(paper, ls="--", lw=0.8, color="k", label="paper")
        ax.set_xticks(range(len(variants)), variants, rotation=60, fontsize=5, ha="right")
        ax.set_title(f"{param}\n{cond}", fontsize=5.5)
    return _save(fig, Path(path).parent, Path(path).stem, formats=("png",))[0]


_GC_DEM = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO})
_GC_EXP = _paper_value("Gamma_c", **{"theta/theta_c": paper.THETA_C_RATIO, "experiment": True})
_G3 = " and ".join(f"{g:g}" for g in paper.FIG3_GAMMAS)

#: each figure's caption: what the paper's figure shows, and what this run's figure shows
#: (the report's captions, workflow/report/figure.rst, are made from it: caption_rst)
CAPTIONS: dict[str, tuple[str, str]] = {
    "fig02": ("Typical snapshots, filled and empty box, 3D and bottom views, on the 20d x 100d "
              "base; rough bed dark (diameter lambda), flowing beads light; d/lambda = 1/3, "
              "H/d ~ 25 (N = 62500).",
              "The last kept atom snapshot of one scene of this run on the preset's base "
              "(granflow fig02 SCENE): (a) filled box, (b) the bed alone, (c) seen from below."),
    "fig03": (f"h_stop/d against tan(theta) at Gamma = {_G3} with the Eq. 1 fits (dashed); "
              "inset h_stop/d against theta/theta_1 with the experiments of Gaudel et al. "
              "(2016).",
              "The h_stop chains of this run (open markers: bounds, the bisection did not "
              "close; bars: standard error over seeds) and their Eq. 1 fits, with the paper's "
              "Eq. 1 (pale); the experimental points are not available."),
    "fig04": (f"Gravity regime, N = {paper.FIG4_N}: sigma_zz/sigma_xx and sigma_xz/sigma_zz "
              "against z/d for several theta; phi(z) at 28 deg for several N; phi against theta "
              "with the Eq. 2 fit.",
              "The same profiles of this run's steady gravity scenes (N on the preset's base, "
              "the paper's N in the labels), its Eq. 2 fit and the paper's (pale); bulk phi "
              "bars: s.d. of phi(z) over the bulk bins, or the standard error over seeds."),
    "fig05": ("Gravity regime: velocity profiles with Bagnold fits (Eq. 4, a linear fit for "
              "N = 12500), sigma_xz profiles and the flow curves sigma against the shear rate.",
              "This run's gravity scenes (colour: theta and N; marker: Gamma) with their Eq. 4 "
              "fits; unsteady scenes drawn open; scenes that do not flow are named in (c), "
              "not drawn."),
    "fig06": ("h_stop/d against Gamma/Gamma_c at theta/theta_c = "
              f"{paper.THETA_C_RATIO:g}, DEM (Gamma_c = {_GC_DEM:g}) "
              f"and experiments (Gamma_c = {_GC_EXP:g}).",
              "This run's h_stop chains at the theta nearest 1.05 theta_c and the fitted "
              "Gamma_c, with the paper's (pale); no experimental points."),
    "fig07": ("Froude number v_s/sqrt(gh) against h/h_stop^eff with the Eq. 6 fit; inset "
              "v/v_s.",
              "This run's steady flowing scenes against both h_stop^eff definitions, with "
              "both beta_tilde fits, and the paper's Eq. 6 (pale)."),
    "fig08": ("Vibration regime, theta = 20 deg: stress ratios and phi profiles for several "
              "N and Gamma; bulk phi against Gamma.",
              "The same profiles of this run's vibrated scenes (colour: N; marker: Gamma); "
              "bulk phi with bars, phi_max and the paper's <phi> (pale)."),
    "fig09": ("Vibration regime, theta = 20 deg: sigma_xz profiles, flow curves (guide "
              "sigma ~ shear rate^1/2) and velocity profiles with Eq. 7 exponential fits.",
              "This run's vibrated scenes with their Eq. 7 fits."),
    "fig10": ("xi/d (Eq. 7, blue) and delta/(beta d) (Eq. 12, red) against Gamma at 20 deg, "
              "with the 1/Gamma guide.",
              "The xi/d and delta/(beta d) points of this run's analysis (mean and standard "
              "error over seeds), the fitted power laws and the paper's 1/Gamma guide, "
              f"scaled by its kappa at Gamma = {paper.FIG13_GAMMA:g} and beta = "
              f"{_fraction(paper.EQ9_BETA)}."),
    "fig11": ("Local shear rate sqrt(d/g) against T/(gd) at 20 deg; the power law "
              f"{paper.EQ9_ALPHA:g} (T/gd)^({_fraction(paper.EQ9_BETA)}) (Eq. 9).",
              "This run's bulk bins with the Eq. 9 fits on both temperatures (total and "
              "about the phase-resolved mean)."),
    "fig12": ("T/T_max against z/d at 20 deg for several N and Gamma with the Eq. 10 fits.",
              "This run's vibrated scenes with their Eq. 10 fits (a scene not steady is not "
              "fitted)."),
    "fig13": (f"v_y/sqrt(gd) against z/d at 20 deg, N = {paper.FIG13_N}, Gamma = "
              f"{paper.FIG13_GAMMA:g}: (a) at four "
              "times of one period, (b) superposed, with the exponential envelope of Eq. 12.",
              "The phase-resolved v_y of this run's scene nearest to that one, with its "
              "Eq. 12 envelope and the paper's (pale)."),
}


def caption(name: str) -> str:
    """One line: "Paper: ... This run: ..." for figure ``name`` ('' if unknown)."""
    if name not in CAPTIONS:
        return ""
    paper, run = CAPTIONS[name]
    return f"Paper: {paper} This run: {run}"


def caption_rst() -> str:
    """The report's figure caption (reStructuredText with Jinja on the ``fig`` wildcard)."""
    lines = ["{% set fig = snakemake.wildcards.fig %}"]
    for k, name in enumerate(n for n in CAPTIONS if n != "fig02"):
        lines.append(("{% if" if k == 0 else "{% elif") + f" fig == '{name}' %}}")
        lines.append(f"**{name}.** " + caption(name))
    lines += ["{% else %}", "Figure {{ fig }}.", "{% endif %}"]
    return "\n".join(lines) + "\n"
