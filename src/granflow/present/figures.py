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

import math
import os
import textwrap
from fractions import Fraction
from pathlib import Path
from typing import Any, Callable, Sequence

import matplotlib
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
from granflow.core import paper_values as paper  # noqa: E402
from granflow.core.atomic import replacing  # noqa: E402
from granflow.reduce.scaling import (  # noqa: E402
    shear_rate_scale,
    stress_scale,
    temperature_scale,
    velocity_scale,
)

__all__ = ["FIGURES", "make_all", "fig03", "fig04", "fig05", "fig06", "fig07", "fig08",
           "fig09", "fig10", "fig11", "fig12", "fig13", "NO_DATA", "NO_EXPERIMENT"]

WIDTH_IN = 3.5
NO_DATA = "no data for this panel at this fidelity"
NO_EXPERIMENT = "experimental points of Gaudel et al. (2016) not available"
MARKERS = "osD^vP*Xh<>p"
RC = {"font.size": 7, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 5.5,
      "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0,
      "lines.markersize": 3.5, "legend.frameon": False, "savefig.dpi": 300,
      }
FORMATS = ("png", "pdf")
Pairs = Sequence[tuple[str, FitResult]]
Fits = xr.Dataset


# ------------------------------------------------------------------------------ helpers
def _n_scenes(sweep: xr.Dataset | None) -> int:
    return 0 if sweep is None else int(sweep.sizes.get("scene", 0))


def _idx(sweep: xr.Dataset | None, regime: str | None = None, **match: Any) -> list[int]:
    out = []
    for i in range(_n_scenes(sweep)):
        if regime is not None and str(sweep["regime"].values[i]) != regime:
            continue
        if all(math.isclose(float(sweep[k].values[i]), float(v), rel_tol=1e-9, abs_tol=1e-12)
               for k, v in match.items()):
            out.append(i)
    return out


def _steady(sweep: xr.Dataset, i: int) -> bool:
    return bool(int(sweep["steady"].values[i]))


def _label(sweep: xr.Dataset, i: int, keys: Sequence[str] = ("theta", "N", "gamma")) -> str:
    parts = []
    for k in keys:
        if k == "theta":
            parts.append(f"θ={float(sweep['theta'].values[i]):g}°")
        elif k == "N":
            parts.append(f"N={int(sweep['n_paper'].values[i])}")
        elif k == "gamma":
            parts.append(f"Γ={float(sweep['gamma'].values[i]):g}")
        elif k == "dl":
            parts.append(f"d/λ=1/{float(sweep['lambda_over_d'].values[i]):g}")
    text = ", ".join(parts)
    return text + ("" if _steady(sweep, i) else " (not steady)")


def _style(sweep: xr.Dataset, i: int, k: int, color: Any = None) -> dict[str, Any]:
    """Marker/line style of scene i (k-th curve); hollow and dashed if not steady."""
    c = color if color is not None else f"C{k % 10}"
    st = _steady(sweep, i)
    return {"color": c, "marker": MARKERS[k % len(MARKERS)],
            "markerfacecolor": c if st else "none", "markeredgecolor": c,
            "linestyle": "-" if st else "--"}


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
    if len(why) > 48:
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
                         title: str | None = None) -> None:
    """``ax``'s legend under the whole figure (a legend inside a profile panel covers the
    profiles; under a 2 x 2 grid's top panel it would cover the panel below)."""
    handles, labels = ax.get_legend_handles_labels()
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


def _fraction(x: float) -> str:
    """2/3 for 0.6667 (a paper exponent as the paper writes it)."""
    f = Fraction(x).limit_denominator(12)
    return f"{f.numerator}/{f.denominator}" if f.denominator != 1 else f"{f.numerator}"


def _as_dataset(fits: Fits | Pairs | None) -> Fits:
    """The fits Dataset (pairs are turned into one, without the stored tables)."""
    return fits if isinstance(fits, xr.Dataset) else fits_dataset(list(fits or []))


def _one(fits: Fits, key: str, **match: Any) -> FitResult | None:
    """The first fit of law ``key`` matching ``match`` (coordinates or extras), or None."""
    got = select_fits(fits, key, **match)
    return fit_at(got, 0) if got.sizes["fit"] else None


def _d(sweep: xr.Dataset) -> float:
    return float(sweep.attrs["d"])


def _rho(sweep: xr.Dataset) -> float:
    r = float(sweep.attrs.get("density", math.nan))
    return r if math.isfinite(r) else 2500.0


def _zprof(sweep: xr.Dataset, i: int, y: np.ndarray, above: bool = True
           ) -> tuple[np.ndarray, np.ndarray]:
    """(z/d, y) of scene i with finite y, 0 < z <= h when ``above``."""
    z = sweep["z_over_d"].values
    h = float(sweep["h_over_d"].values[i])
    keep = np.isfinite(y)
    if above:
        keep &= (z > 0) & (z <= h + 0.5)
    return z[keep], y[keep]


def _shear(sweep: xr.Dataset, i: int) -> np.ndarray:
    """σ_xz of scene i: positive down-slope by the dataset contract (σ_zx/σ_zz = tan θ when
    steady), so it is plotted as it is."""
    return sweep["sigma_xz"].values[i].astype(float)


def _ratio(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        r = a / b
    return np.where(np.isfinite(r), r, np.nan)


def _largest_n(sweep: xr.Dataset, idx: Sequence[int]) -> list[int]:
    if not idx:
        return []
    nmax = max(int(sweep["n_paper"].values[i]) for i in idx)
    return [i for i in idx if int(sweep["n_paper"].values[i]) == nmax]


def _hstop_kinds(hstop: xr.Dataset) -> np.ndarray:
    return np.asarray([str(k) for k in hstop["kind"].values])


def _has_cases(hstop: xr.Dataset | None) -> bool:
    return hstop is not None and "case" in hstop.dims and hstop.sizes["case"] > 0


def _plot_hstop(ax: plt.Axes, x: np.ndarray, h: np.ndarray, kinds: np.ndarray, color: str,
                marker: str, label: str) -> None:
    """Values filled; bounds open markers with an arrow towards where h_stop lies."""
    val = kinds == "value"
    ax.plot(x[val], h[val], linestyle="none", marker=marker, color=color, label=label)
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
    """h_stop/d against tan θ at Γ = 0 and 0.21 with the Eq. 1 fits; inset h_stop/d
    against θ/θ1."""
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\tan\theta$")
    ax.set_ylabel(r"$h_{stop}/d$")
    ins = _inset(ax, [0.56, 0.5, 0.4, 0.45], r"$\theta/\theta_1$", r"$h_{stop}/d$", 6)
    if not _has_cases(hstop):
        _nodata(ax)
        _nodata(ins, "no data")
    else:
        kinds = _hstop_kinds(hstop)
        gam = hstop["gamma"].values.astype(float)
        lam = hstop["lambda_over_d"].values.astype(float)
        theta = hstop["theta"].values.astype(float)
        h = hstop["h_stop_over_d"].values.astype(float)
        wanted = [g for g in paper.FIG3_GAMMAS if np.any(np.isclose(gam, g))]
        others = sorted({round(g, 6) for g in gam} - set(paper.FIG3_GAMMAS))
        groups = wanted if wanted else others[:2]
        for k, g in enumerate(groups):
            sel = np.isclose(gam, g) & np.isclose(lam, paper.LAMBDA_OVER_D)
            if not sel.any():
                sel = np.isclose(gam, g)
            c, m = f"C{k}", "os"[k % 2]
            x = np.tan(np.radians(theta[sel]))
            _plot_hstop(ax, x, h[sel], kinds[sel], c, m, f"Γ = {g:g}")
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
                # in the legend (its own column), clear of the data and the inset
                why = "no fit" if fit is None else (fit.message or "no reason given")
                why = why if len(why) <= 48 else why[:45] + "..."

                ax.plot([], [], " ", label="\n".join(textwrap.wrap(
                    f"Eq. 1, Γ = {g:g}: fit failed ({why})", 34)))
        if not ins.lines:
            _nodata(ins, "θ1 unavailable:\nEq. 1 fit failed")
        ax.set_ylim(bottom=0)
        # one column per Gamma (points, bounds, Eq. 1): the legend as wide as the axes
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=len(groups))
        if ax.get_legend() is not None:
            for t in ax.get_legend().get_texts():
                if "fit failed" in t.get_text():
                    t.set_color("firebrick")
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig03", formats)


# ------------------------------------------------------------------------------ Fig. 4 / 8
def _stress_panels(axs, sweep, idx, keys, tan_lines: Sequence[float]) -> None:
    ax_a, ax_b = axs
    ax_a.set_xlabel(r"$\sigma_{zz}/\sigma_{xx}$")
    ax_b.set_xlabel(r"$\sigma_{zx}/\sigma_{zz}$")
    for ax in axs:
        ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax_a)
        _nodata(ax_b)
        return
    for k, i in enumerate(idx):
        st = _style(sweep, i, k)
        za, ra = _zprof(sweep, i, _ratio(sweep["sigma_zz"].values[i],
                                         sweep["sigma_xx"].values[i]))
        zb, rb = _zprof(sweep, i, _ratio(_shear(sweep, i), sweep["sigma_zz"].values[i]))
        ax_a.plot(ra, za, label=_label(sweep, i, keys), **st)
        ax_b.plot(rb, zb, **st)
    ax_a.axvline(1.0, ls="--", color="k", lw=0.7)
    for t in tan_lines:
        ax_b.axvline(math.tan(math.radians(t)), ls=":", color="0.4", lw=0.7)
    ax_a.set_xlim(0, 2)
    ax_b.set_xlim(0, 1)


def fig04(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """(a) σzz/σxx(z), (b) σzx/σzz(z) for the largest N at each θ; (c) φ(z) at θ = 28° for
    each N (lines Γ = 0, markers Γ = 0.21); (d) bulk φ against θ with the Eq. 2 fit."""
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    nv = [i for i in grav if float(sweep["gamma"].values[i]) == 0.0] or grav
    sel = []
    for th in sorted({float(sweep["theta"].values[i]) for i in nv}):
        sel += _largest_n(sweep, [i for i in nv if float(sweep["theta"].values[i]) == th])[:1]
    _stress_panels((a, b), sweep, sel, ("theta", "N"),
                   sorted({float(sweep["theta"].values[i]) for i in sel}))
    note_a = (f"(a), (b): the paper shows N = {paper.FIG4_N}; the largest N run at each θ is "
              "shown" if sel and any(int(sweep["n_paper"].values[i]) != paper.FIG4_N
                                     for i in sel) else None)
    # (c)
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    at28 = [i for i in grav if float(sweep["theta"].values[i]) == paper.FIG4C_THETA]
    at28 = [i for i in at28 if float(sweep["gamma"].values[i]) in paper.FIG4C_GAMMAS]
    if not at28:
        _nodata(c)
    ns = sorted({int(sweep["n_paper"].values[i]) for i in at28})
    for i in at28:
        k = ns.index(int(sweep["n_paper"].values[i]))
        st = _style(sweep, i, k)
        z, p = _zprof(sweep, i, sweep["phi"].values[i])
        if float(sweep["gamma"].values[i]) == 0.0:
            st["marker"] = "none"
        else:
            st["linestyle"] = "none"
        c.plot(p, z, label=_label(sweep, i, ("N", "gamma")), **st)
    if at28:
        c.set_xlim(0.3, 0.7)
    # (d)
    dd.set_xlabel(r"$\theta$ (°)")
    dd.set_ylabel(r"$\phi$")
    pts = [i for i in grav if np.isfinite(sweep["phi_bulk"].values[i])]
    if not pts:
        _nodata(dd)
    for i in pts:
        dd.plot(float(sweep["theta"].values[i]), float(sweep["phi_bulk"].values[i]),
                **_point_style(_steady(sweep, i), "C0"))
    if pts and not all(_steady(sweep, i) for i in pts):
        dd.plot([], [], **_point_style(False, "C0"), label="not steady")
    f2 = _one(fits, "eq2")
    if f2 is not None and f2.converged:
        tc = float(f2.extra.get("theta_c_deg", math.nan))
        th = np.linspace(min(tc, *(float(sweep["theta"].values[i]) for i in pts))
                         if pts else tc, 30.0, 50)
        # on two lines: on one the legend was as wide as the panel
        dd.plot(th, paper.PHI_MAX - f2.value("c3D") * (th - tc), "-", color="k", lw=0.8,
                label=laws.law("eq2").legend(f2).replace(" = ", " =\n", 1))
    else:
        _failed_note(dd, "Eq. 2", f2)
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
        if ax in (b, c):
            _legend(ax, loc="best")
    fig.tight_layout(pad=0.4)
    # (d): "best" put the Eq. 2 legend across its own falling line; the corners that line
    # leaves free first, and never over a point or the line
    _legend_clear(dd, ("upper right", "lower left", "upper left", "lower right"))
    _legend_under_figure(fig, a, ncol=2, title=note_a)
    if note_a and not a.get_legend_handles_labels()[0]:
        _note(a, note_a, y=0.98, va="top")
    return _save(fig, outdir, "fig04", formats)


def fig08(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """θ = 20°: (a) σzz/σxx(z), (b) σzx/σzz(z) with tan 20°, (c) φ(z) for every N and Γ;
    (d) bulk φ against Γ for each N."""
    fig, axes = _figure(2, 2, height=4.6)
    (a, b), (c, dd) = axes
    vib = _idx(sweep, "vibration")
    _stress_panels((a, b), sweep, vib, ("N", "gamma"),
                   sorted({float(sweep["theta"].values[i]) for i in vib}) or [20.0])
    c.set_xlabel(r"$\phi$")
    c.set_ylabel(r"$z/d$")
    if not vib:
        _nodata(c)
    for k, i in enumerate(vib):
        z, p = _zprof(sweep, i, sweep["phi"].values[i])
        c.plot(p, z, **_style(sweep, i, k))
    if vib:
        c.set_xlim(0.3, 0.7)
    dd.set_xlabel(r"$\Gamma$")
    dd.set_ylabel(r"$\langle\phi\rangle$")
    ns = sorted({int(sweep["n_paper"].values[i]) for i in vib})
    pts = [i for i in vib if np.isfinite(sweep["phi_bulk"].values[i])]
    if not pts:
        _nodata(dd)
    for n in ns:
        k = ns.index(n)
        for i in [j for j in pts if int(sweep["n_paper"].values[j]) == n]:
            dd.plot(float(sweep["gamma"].values[i]), float(sweep["phi_bulk"].values[i]),
                    **_point_style(_steady(sweep, i), f"C{k}", MARKERS[k]))
        dd.plot([], [], **_point_style(True, f"C{k}", MARKERS[k]), label=f"N={n}")
    if pts and not all(_steady(sweep, i) for i in pts):
        dd.plot([], [], **_point_style(False, "0.4"), label="not steady")
    dd.axhline(paper.PHI_MAX, ls="--", color="k", lw=0.7,
               label=rf"$\phi_{{max}}$ = {paper.PHI_MAX:g}")
    fb = _one(fits, "phi_bulk")
    if fb is not None and not fb.converged:
        _failed_note(dd, "<φ>", fb, y=0.15)
    for ax, t in zip((a, b, c, dd), "abcd"):
        _panel_tag(ax, t)
    _legend(dd, loc="center right")
    fig.tight_layout(pad=0.4)
    _legend_under_figure(fig, a, ncol=3)
    return _save(fig, outdir, "fig08", formats)


# ------------------------------------------------------------------------------ Fig. 5 / 9
#: characters a line of a failed-fit note in a full-width panel (5 pt): it stays in the axes
_NOTE_CHARS = 80


def _velocity_panel(ax, sweep, idx, fits, key_fit: str) -> None:
    d = _d(sweep) if _n_scenes(sweep) else 1.0
    vs = velocity_scale(d)
    ax.set_xlabel(r"$v/\sqrt{gd}$")
    ax.set_ylabel(r"$z/d$")
    if not idx:
        _nodata(ax)
        return
    y = 0.97
    for k, i in enumerate(idx):
        st = _style(sweep, i, k)
        z, v = _zprof(sweep, i, sweep["vx"].values[i] / vs)
        ax.plot(v, z, linestyle="none", marker=st["marker"], color=st["color"],
                markerfacecolor=st["markerfacecolor"], ms=2.5, label=_label(sweep, i))
        name = str(sweep["scene"].values[i])
        h = float(sweep["h_over_d"].values[i])
        zz = np.linspace(0, h, 100)
        if key_fit == "eq4":
            bag, lin = _one(fits, "eq4_bagnold", scene=name), _one(fits, "eq4_linear",
                                                                  scene=name)
            better = (bag.extra.get("better") if bag is not None else "none")
            if better == "linear" and lin is not None and lin.converged:
                ax.plot(lin.value("b_linear") * zz + lin.value("v0_linear"), zz, ":",
                        color=st["color"])
            elif bag is not None and bag.converged:
                ax.plot(laws.bagnold_profile(zz, bag.value("a_bagnold"), h), zz,
                        st["linestyle"], color=st["color"])
            else:
                y -= 0.055 * _failed_note(ax, "Eq. 4" + f" ({_label(sweep, i)})", bag, y=y,
                                          wrap_at=_NOTE_CHARS)
        else:
            f7 = _one(fits, "eq7", scene=name)
            if f7 is not None and f7.converged:
                ax.plot(laws.exponential_profile(zz, f7.value("vs_over_sqrt_gd"),
                                                 f7.value("xi_over_d"), h), zz,
                        st["linestyle"], color=st["color"])
            elif float(sweep["gamma"].values[i]) > 0:
                y -= 0.055 * _failed_note(ax, "Eq. 7" + f" ({_label(sweep, i, ('N', 'gamma'))})",
                                          f7, y=y, wrap_at=_NOTE_CHARS)
    if y < 0.97:  # room above the profiles for the notes (they printed over the profiles)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, lo + (hi - lo) / max(y - 0.03, 0.3))


#: where the flow curves' guide legend may go, in order (the curves rise to the right)
_GUIDE_LOCS = ("lower right", "upper left", "lower left", "upper right")


def _shear_panels(ax_s, ax_f, sweep, idx, guide_power: float) -> None:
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
    xs, ys = [], []
    for k, i in enumerate(idx):
        st = _style(sweep, i, k)
        z, s = _zprof(sweep, i, _shear(sweep, i) / ss)
        ax_s.plot(s, z, ms=2.5, **st)
        zz = sweep["z_over_d"].values
        h = float(sweep["h_over_d"].values[i])
        sr = sweep["shear_rate"].values[i] / gs
        sg = _shear(sweep, i) / ss
        keep = (zz > 0) & (zz <= h) & np.isfinite(sr) & np.isfinite(sg) & (sr > 0) & (sg > 0)
        ax_f.plot(sr[keep], sg[keep], linestyle="none", marker=st["marker"], ms=2.5,
                  color=st["color"], markerfacecolor=st["markerfacecolor"])
        xs += list(sr[keep])
        ys += list(sg[keep])
    if xs:
        _log(ax_f)
        guide = _guide_x(xs, ys, guide_power)
        if guide is not None:
            ax_f.plot(*guide, "--", color="k", lw=0.7,
                      label=rf"$\sigma\propto\dot\gamma^{{{guide_power:g}}}$ (guide)")
        # its legend: _legend_clear(ax_f, ...) once the figure's layout is final
    else:
        _nodata(ax_f, "no point with σ > 0 and γ̇ > 0")


def fig05(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """(a) v/√(gd)(z) of the gravity scenes with the Eq. 4 (or linear, where it fits better)
    curves; (b) σxz/(ρgd)(z) and (c) flow curves σ–γ̇ at Γ = 0 with the σ ∝ γ̇² guide."""
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    grav = _idx(sweep, "gravity", lambda_over_d=paper.LAMBDA_OVER_D)
    _velocity_panel(a, sweep, grav, fits, "eq4")
    if grav:
        a.set_title("lines: Eq. 4 Bagnold fits; dotted: linear where it fits better",
                    fontsize=5.5, loc="right", color="0.3")
    nv = [i for i in grav if float(sweep["gamma"].values[i]) == 0.0]
    _shear_panels(b, c, sweep, nv, 2.0)
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(c, _GUIDE_LOCS)
    # under the figure, not under (a): there the scenes' legend covered (a)'s x label and
    # tight_layout squeezed (a) until its failed-fit notes printed over each other
    _legend_under_figure(fig, a, ncol=2)
    return _save(fig, outdir, "fig05", formats)


def fig09(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """θ = 20°: (a) σxz/(ρgd)(z), (b) flow curves with the σ ∝ γ̇^{1/2} guide, (c) v/√(gd)(z)
    with the Eq. 7 fits."""
    fig, axes = _figure(3, 1, height=6.6)
    a, b, c = axes[:, 0]
    vib = _idx(sweep, "vibration")
    _shear_panels(a, b, sweep, vib, 0.5)
    _velocity_panel(c, sweep, vib, fits, "eq7")
    _legend_below(c, ncol=2)
    for ax, t in zip((a, b, c), "abc"):
        _panel_tag(ax, t)
    fig.tight_layout(pad=0.4)
    _legend_clear(b, _GUIDE_LOCS)
    return _save(fig, outdir, "fig09", formats)


# ------------------------------------------------------------------------------ Fig. 6
def fig06(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """h_stop/d against Γ/Γc at θ/θc ≈ 1.05 (Γc from the straight-line fit)."""
    fig, axes = _figure(height=2.5)
    ax = axes[0, 0]
    ax.set_ylabel(r"$h_{stop}/d$")
    f = _one(fits, "gamma_c")
    ok = f is not None and f.converged
    ax.set_xlabel(r"$\Gamma/\Gamma_c$" if ok else r"$\Gamma$ ($\Gamma_c$ unavailable)")
    theta = f.extra.get("theta_deg") if f is not None else None
    if not _has_cases(hstop) or theta is None or not np.isfinite(theta):
        _nodata(ax)
    else:
        sel = np.isclose(hstop["theta"].values.astype(float), float(theta)) & \
            np.isclose(hstop["lambda_over_d"].values.astype(float), paper.LAMBDA_OVER_D)
        kinds = _hstop_kinds(hstop)[sel]
        g = hstop["gamma"].values.astype(float)[sel]
        h = hstop["h_stop_over_d"].values.astype(float)[sel]
        gc = f.value("Gamma_c") if ok else 1.0
        _plot_hstop(ax, g / gc, h, kinds, "C0", "o",
                    f"DEM, θ = {float(theta):g}° (θ/θc = "
                    f"{float(f.extra.get('theta_over_theta_c', math.nan)):.3f})")
        if ok:
            x = np.linspace(0, 1, 20)
            ax.plot(x, f.value("h0_over_d") * (1 - x), "--", color="k", lw=0.8,
                    label=laws.law("gamma_c").legend(f, parameters=["Gamma_c"]))
        ax.set_ylim(bottom=0)
        _legend(ax, loc="upper right")
    if not ok:
        _failed_note(ax, "Γc", f, y=0.85)
    ax.set_title(NO_EXPERIMENT + "; d/λ = 1/3", fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig06", formats)


# ------------------------------------------------------------------------------ Fig. 7
def fig07(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """v_s/√(gh) against h/h_stop^eff with the Eq. 6 fit; inset v/v_s.

    The axis is h/h_stop_NV, the reading of h_stop^eff under which the paper's 0.108 holds
    (``hstop_eff=nv``, docs/observables.md); the legend also gives β̃ with the d/λ factor.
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
        for tok, lab in (("nv", "h_stop_NV"), ("nv_x_d_over_lambda", "h_stop_NV d/λ")):
            fb = _one(fits, "eq6_beta", hstop_eff=tok)
            if fb is not None and fb.converged:
                ax.plot([], [], " ", label=f"β̃ = {fb.value('beta_tilde'):.3f} ± "
                        f"{fb.std('beta_tilde'):.3f} on h/{lab}")
        fr = _one(fits, "eq6_ratio")
        if fr is not None and fr.converged:
            ins.axhline(fr.value("v_over_vs"), ls="--", color="k", lw=0.6)
        # under the axes: inside, its 7 lines lay over the Eq. 6 line and the points
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    ax.set_title(NO_EXPERIMENT, fontsize=5.5, loc="left", color="0.3")
    return _save(fig, outdir, "fig07", formats)


# ------------------------------------------------------------------------------ Fig. 10
def fig10(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """ξ/d (Eq. 7, blue) and δ/(βd) (Eq. 12 with β of Eq. 9, red) against Γ, with the power
    law fits and the 1/Γ guide."""
    fig, axes = _figure(height=2.6)
    ax = axes[0, 0]
    ax.set_xlabel(r"$\Gamma$")
    ax.set_ylabel(r"$\xi/d$, $\delta/\beta d$")
    vib = [i for i in _idx(sweep, "vibration") if float(sweep["gamma"].values[i]) > 0]
    f9 = _one(fits, "eq9", temperature="total")
    beta = f9.value("beta") if f9 is not None and f9.converged else math.nan
    ns = sorted({int(sweep["n_paper"].values[i]) for i in vib})
    gs, vals = [], []
    for i in vib:
        name = str(sweep["scene"].values[i])
        g = float(sweep["gamma"].values[i])
        k = ns.index(int(sweep["n_paper"].values[i]))
        f7, f12 = _one(fits, "eq7", scene=name), _one(fits, "eq12", scene=name)
        if f7 is not None and f7.converged:
            ax.errorbar(g, f7.value("xi_over_d"), yerr=f7.std("xi_over_d"), ms=3.5,
                        **_point_style(_steady(sweep, i), "tab:blue", MARKERS[k]))
            gs.append(g)
            vals.append(f7.value("xi_over_d"))
        if f12 is not None and f12.converged and math.isfinite(beta):
            ax.errorbar(g * 1.02, f12.value("delta_over_d") / beta,
                        yerr=f12.std("delta_over_d") / beta, ms=3.5,
                        **_point_style(_steady(sweep, i), "tab:red", MARKERS[k]))
    for k, n in enumerate(ns):
        ax.plot([], [], **_point_style(True, "0.3", MARKERS[k]), label=f"N={n}")
    if vals:
        ax.plot([], [], **_point_style(True, "tab:blue"), label=r"$\xi/d$ (Eq. 7)")
        if math.isfinite(beta):
            ax.plot([], [], **_point_style(True, "tab:red"), label=r"$\delta/\beta d$ (Eq. 12)")
        if not all(_steady(sweep, i) for i in vib):
            ax.plot([], [], **_point_style(False, "0.3"), label="not steady")
        _log(ax)
        g = np.geomspace(min(gs) * 0.8, max(gs) * 1.2, 20)
        a0 = float(np.exp(np.mean(np.log(np.array(vals) * np.array(gs)))))
        ax.plot(g, a0 / g, "--", color="k", lw=0.7, label=r"$\propto 1/\Gamma$ (guide)")
        for key, col in (("xi_power", "tab:blue"), ("delta_power", "tab:red")):
            fp = _one(fits, key, **({"temperature": "total"} if key == "delta_power" else {}))
            if fp is not None and fp.converged:
                ax.plot(g, fp.value("xi_prefactor") * g ** fp.value("xi_exponent"), "-",
                        color=col, lw=0.7, label=laws.law(key).legend(fp))
            else:
                _failed_note(ax, "ξ/d power law" if key == "xi_power" else "δ/(βd) power law",
                             fp, y=0.12 if key == "xi_power" else 0.06)
        _legend(ax, loc="upper right")
    else:
        _nodata(ax, NO_DATA + "\n(no converged Eq. 7 fit)" if vib else NO_DATA)
    if not math.isfinite(beta):
        _failed_note(ax, "Eq. 9 β (for δ/βd)", f9, y=0.2)
    return _save(fig, outdir, "fig10", formats)


# ------------------------------------------------------------------------------ Fig. 11
def fig11(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """γ̇√(d/g) against T/(gd) on the bulk bins of the vibrated scenes, with the Eq. 9 fits
    for the total T (markers) and the incoherent T (+), and the paper's 1.33 (T/gd)^{2/3}."""
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/gd$")
    ax.set_ylabel(r"$\dot\gamma\sqrt{d/g}$")
    vib = [i for i in _idx(sweep, "vibration") if float(sweep["gamma"].values[i]) > 0]
    xs = []
    if vib:
        d = _d(sweep)
        ts, gs = temperature_scale(d), shear_rate_scale(d)
        z = sweep["z_over_d"].values
        for k, i in enumerate(vib):
            h = float(sweep["h_over_d"].values[i])
            s = sweep["shear_rate"].values[i] / gs
            # the bulk bins Eq. 9 is fitted on
            bed, top = laws.law("eq9").z_margins_d
            band = (z >= bed) & (z <= h - top)
            st = _style(sweep, i, k)
            T = sweep["T"].values[i] / ts
            keep = band & np.isfinite(T) & np.isfinite(s) & (T > 0) & (s > 0)
            ax.plot(T[keep], s[keep], linestyle="none", marker=st["marker"], ms=2.5,
                    color=st["color"], markerfacecolor=st["markerfacecolor"],
                    label=_label(sweep, i, ("N", "gamma")))
            xs += list(T[keep])
            if "T_incoherent" in sweep:
                Ti = sweep["T_incoherent"].values[i] / ts
                ki = band & np.isfinite(Ti) & np.isfinite(s) & (Ti > 0) & (s > 0)
                ax.plot(Ti[ki], s[ki], linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                xs += list(Ti[ki])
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
def fig12(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """T/T_max against z/d for the vibrated scenes with the Eq. 10 fits: the total T
    (markers, lines) and the incoherent T (+, dotted)."""
    fig, axes = _figure(height=2.8)
    ax = axes[0, 0]
    ax.set_xlabel(r"$T/T_{max}$")
    ax.set_ylabel(r"$z/d$")
    vib = [i for i in _idx(sweep, "vibration") if float(sweep["gamma"].values[i]) > 0]
    drawn = False
    y = 0.97
    for k, i in enumerate(vib):
        z, T = _zprof(sweep, i, sweep["T"].values[i])
        if not (T > 0).any():
            continue
        T = T / np.nanmax(T)
        st = _style(sweep, i, k)
        ax.plot(T, z, linestyle="none", marker=st["marker"], ms=2.5, color=st["color"],
                markerfacecolor=st["markerfacecolor"], label=_label(sweep, i, ("N", "gamma")))
        drawn = True
        if "T_incoherent" in sweep:
            zi, Ti = _zprof(sweep, i, sweep["T_incoherent"].values[i])
            if (Ti > 0).any():
                ax.plot(Ti / np.nanmax(Ti), zi, linestyle="none", marker="+", ms=2.5,
                        color=st["color"])
                fi = _one(fits, "eq10", scene=str(sweep["scene"].values[i]),
                          temperature="incoherent")
                if fi is not None and fi.converged:
                    lo, hi = fi.extra.get("z_window", [0, float(sweep["h_over_d"].values[i])])
                    zz = np.linspace(float(lo), float(hi), 50)
                    ax.plot(fi.value("T0_over_Tmax") * np.exp(-zz / fi.value("ell_over_d")),
                            zz, ":", color=st["color"])
        f10 = _one(fits, "eq10", scene=str(sweep["scene"].values[i]), temperature="total")
        if f10 is not None and f10.converged:
            lo, hi = f10.extra.get("z_window", [0, float(sweep["h_over_d"].values[i])])
            zz = np.linspace(float(lo), float(hi), 50)
            ax.plot(f10.value("T0_over_Tmax") * np.exp(-zz / f10.value("ell_over_d")), zz,
                    st["linestyle"], color=st["color"])
        else:
            _failed_note(ax, f"Eq. 10 ({_label(sweep, i, ('N', 'gamma'))})", f10, y=y,
                         x=0.98, ha="right")
            y -= 0.06
    if drawn:
        _log(ax, y=False)
        _legend_below(ax, ncol=3)
    else:
        _nodata(ax)
    return _save(fig, outdir, "fig12", formats)


# ------------------------------------------------------------------------------ Fig. 13
def fig13(sweep, hstop, fits, outdir, formats=FORMATS) -> list[Path]:
    """v_y/√(gd)(z) (a) at the phases of one period and (b) superposed, with the Eq. 12
    envelope ±γ exp(−κ z/d), for N = 62500 and Γ = 2.13 (or the nearest vibrated scene)."""
    fig, axes = _figure(1, 2, height=2.6, sharey=True)
    a, b = axes[0]
    for ax in (a, b):
        ax.set_xlabel(r"$v_y/\sqrt{gd}$")
    a.set_ylabel(r"$z/d$")
    vib = [i for i in _idx(sweep, "vibration") if float(sweep["gamma"].values[i]) > 0]
    vib = [i for i in vib if np.isfinite(sweep["vy_phase"].values[i]).any()]
    if not vib:
        _nodata(a)
        _nodata(b)
        return _save(fig, outdir, "fig13", formats)
    i = min(vib, key=lambda j: (abs(math.log(int(sweep["n_paper"].values[j]) / paper.FIG13_N)),
                                abs(float(sweep["gamma"].values[j]) - paper.FIG13_GAMMA)))
    d = _d(sweep)
    vs = velocity_scale(d)
    z = sweep["z_over_d"].values
    h = float(sweep["h_over_d"].values[i])
    keep = (z > 0) & (z <= h)
    vyp = sweep["vy_phase"].isel(scene=i)
    st = _steady(sweep, i)
    ls = "-" if st else "--"
    phases = sweep["phase"].values
    omega_T = 2 * math.pi
    for k, ph in enumerate(phases):
        v = vyp.values[k] / vs
        if not np.isfinite(v[keep]).any():
            continue
        frac = ph / omega_T
        a.plot(v[keep], z[keep], ls, marker=MARKERS[k % len(MARKERS)], ms=2.5, color=f"C{k}",
               markerfacecolor=f"C{k}" if st else "none", label=f"t = {frac:.2f} T")
        b.plot(v[keep], z[keep], linestyle="none", marker="o", ms=2, color="0.4",
               markerfacecolor="0.4" if st else "none")
    a.axvline(0, color="0.6", lw=0.5)
    f12 = _one(fits, "eq12", scene=str(sweep["scene"].values[i]))
    if f12 is not None and f12.converged:
        zz = np.linspace(0, h, 100)
        env = f12.value("gamma_vy") * np.exp(-f12.value("kappa") * zz)
        b.plot(env, zz, "-", color="k", lw=0.9, label=laws.law("eq12").legend(f12))
        b.plot(-env, zz, "-", color="k", lw=0.9)
    else:
        _failed_note(b, "Eq. 12", f12, y=0.97)
    title = _label(sweep, i, ("theta", "N", "gamma"))
    fig.suptitle(title, fontsize=7, y=1.0)
    for ax, t in zip((a, b), "ab"):
        _panel_tag(ax, t)
        # under the panel: the profiles reach the top corners
        _legend(ax, loc="upper center", bbox_to_anchor=(0.5, -0.3), ncol=2)
    fig.tight_layout(pad=0.4)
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
        f, cond = fit_at(got, k), str(got["condition"].values[k])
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


def make_all(sweep: xr.Dataset | None, hstop: xr.Dataset | None, fits: Fits | Pairs | None,
             outdir: str | os.PathLike, names: Sequence[str] | None = None,
             formats: Sequence[str] = FORMATS) -> list[Path]:
    """Every figure (or those in ``names``) in ``formats``, the paper's and those of the
    registered laws (:func:`figures_of_laws`); returns the written paths."""
    fits = _as_dataset(fits)
    extra = figures_of_laws()
    paths: list[Path] = []
    for name in names or [*FIGURES, *extra]:
        with plt.rc_context(RC):
            if name in FIGURES:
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
    error, the paper's value as a dashed line; a failed fit is marked, never drawn as a bar.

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
            ax.errorbar([k], [float(r["value"])], yerr=[float(r["std"] or 0.0)], fmt="o",
                        ms=3, color=f"C{k}", capsize=2)
        paper = next((float(r["paper_value"]) for r in group if r["paper_value"] != ""), None)
        if paper is not None:
            ax.axhline(paper, ls="--", lw=0.8, color="k", label="paper")
        ax.set_xticks(range(len(variants)), variants, rotation=60, fontsize=5, ha="right")
        ax.set_title(f"{param}\n{cond}", fontsize=5.5)
    return _save(fig, Path(path).parent, Path(path).stem, formats=("png",))[0]


#: each figure's caption: what the paper's figure shows, and what this run's figure shows
#: (the report's captions, workflow/report/figure.rst, are made from it: caption_rst)
CAPTIONS: dict[str, tuple[str, str]] = {
    "fig02": ("Typical snapshots, filled and empty box, 3D and bottom views, on the 20d x 100d "
              "base; rough bed dark (diameter lambda), flowing beads light; d/lambda = 1/3, "
              "H/d ~ 25 (N = 62500).",
              "The last kept atom snapshot of one scene of this run on the preset's base "
              "(granflow fig02 SCENE): (a) filled box, (b) the bed alone, (c) seen from below."),
    "fig03": ("h_stop/d against tan(theta) at Gamma = 0 and 0.21 with the Eq. 1 fits (dashed); "
              "inset h_stop/d against theta/theta_1 with the experiments of Gaudel et al. "
              "(2016).",
              "The h_stop chains of this run (open markers: bounds, the bisection did not "
              "close) and their Eq. 1 fits; the experimental points are not available."),
    "fig04": ("Gravity regime, N = 112500: sigma_zz/sigma_xx and sigma_xz/sigma_zz against "
              "z/d for several theta; phi(z) at 28 deg for several N; phi against theta with "
              "the Eq. 2 fit.",
              "The same profiles of this run's steady gravity scenes (N on the preset's base, "
              "the paper's N in the labels) and its Eq. 2 fit."),
    "fig05": ("Gravity regime: velocity profiles with Bagnold fits (Eq. 4, a linear fit for "
              "N = 12500), sigma_xz profiles and the flow curves sigma against the shear rate.",
              "This run's gravity scenes with their Eq. 4 fits; unsteady scenes drawn open "
              "and labelled."),
    "fig06": ("h_stop/d against Gamma/Gamma_c at theta/theta_c = 1.05, DEM (Gamma_c = 0.28) "
              "and experiments (Gamma_c = 1.48).",
              "This run's h_stop chains at the theta nearest 1.05 theta_c and the fitted "
              "Gamma_c; no experimental points."),
    "fig07": ("Froude number v_s/sqrt(gh) against h/h_stop^eff with the Eq. 6 fit; inset "
              "v/v_s.",
              "This run's steady flowing scenes against both h_stop^eff definitions, with "
              "both beta_tilde fits."),
    "fig08": ("Vibration regime, theta = 20 deg: stress ratios and phi profiles for several "
              "N and Gamma; bulk phi against Gamma.",
              "The same profiles of this run's vibrated scenes."),
    "fig09": ("Vibration regime, theta = 20 deg: sigma_xz profiles, flow curves (guide "
              "sigma ~ shear rate^1/2) and velocity profiles with Eq. 7 exponential fits.",
              "This run's vibrated scenes with their Eq. 7 fits."),
    "fig10": ("xi/d (Eq. 7, blue) and delta/(beta d) (Eq. 12, red) against Gamma at 20 deg, "
              "with the 1/Gamma guide.",
              "This run's fits of xi/d and delta/(beta d) with the fitted power laws and "
              "the 1/Gamma guide."),
    "fig11": ("Local shear rate sqrt(d/g) against T/(gd) at 20 deg; the power law "
              "1.33 (T/gd)^(2/3) (Eq. 9).",
              "This run's bulk bins with the Eq. 9 fits on both temperatures (total and "
              "about the phase-resolved mean)."),
    "fig12": ("T/T_max against z/d at 20 deg for several N and Gamma with the Eq. 10 fits.",
              "This run's vibrated scenes with their Eq. 10 fits (a scene not steady is not "
              "fitted)."),
    "fig13": ("v_y/sqrt(gd) against z/d at 20 deg, N = 62500, Gamma = 2.13: (a) at four "
              "times of one period, (b) superposed, with the exponential envelope of Eq. 12.",
              "The phase-resolved v_y of this run's scene nearest to that one, with its "
              "Eq. 12 envelope."),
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
