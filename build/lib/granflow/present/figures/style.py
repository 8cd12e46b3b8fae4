"""The look of every figure: print settings, colours, notes, legends, log axes, the writer.

* :data:`RC` (3.5 in wide, 7-8 pt fonts) is the paper figures' matplotlib style;
  :data:`PHASE_RC` and :data:`LADDER_RC` are its variants for Fig. 1 and the ladder.
* A panel without data says so (:func:`_nodata`), a failed fit writes "fit failed" and its
  reason in red (:func:`_failed_note`), other remarks are small grey notes (:func:`_note`).
* A legend inside a panel goes where it touches no line, point, note or inset
  (:func:`_legend_clear`); a guide line is drawn only over the data's range (:func:`_guide_x`).
* :func:`save_figure` writes every figure file, atomically.
"""

from __future__ import annotations

import math
import os
import textwrap
from fractions import Fraction
from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from matplotlib.ticker import FuncFormatter, LogFormatterSciNotation  # noqa: E402
from matplotlib.transforms import Bbox  # noqa: E402

from granflow.analysis.fitting import FitResult  # noqa: E402
from granflow.core.atomic import replacing  # noqa: E402

WIDTH_IN = 3.5
NO_DATA = "no data for this panel at this fidelity"
NO_EXPERIMENT = "experimental points of Gaudel et al. (2016) not available"
NOT_FED = "not drawn, this study's grid does not feed it"
MARKERS = "osD^vP*Xh<>p"
RC = {"font.size": 7, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 5.5,
      "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.0,
      "lines.markersize": 3.5, "legend.frameon": False, "savefig.dpi": 300,
      }
#: Fig. 1 measured: the paper figures' style with larger markers
PHASE_RC = {**RC, "lines.markersize": 4}
#: the ladder's grid of small panels: smaller labels, matplotlib's default lines and framed
#: legends, 200 dpi
LADDER_RC = {**RC, "axes.titlesize": 6.5, "axes.labelsize": 7, "xtick.labelsize": 6,
             "ytick.labelsize": 6, "legend.fontsize": 6, "lines.linewidth": 1.5,
             "lines.markersize": 6.0, "legend.frameon": True, "savefig.dpi": 200}
FORMATS = ("png", "pdf")
#: how a curve of the paper's own values is drawn: a broad pale line, seen under a fit
#: that follows it (Fig. 11's paper curve, dotted, predates it)
PAPER_LINE = {"lw": 2.5, "alpha": 0.35, "zorder": 1}


#: Fig. 1's colours: one per pile height, and the shades of its regions
PHASE_COLORS = ("C0", "C3", "C2", "C4")
PHASE_SHADE = {"jammed": "0.85", "vibration-driven": "#cfe3f5", "gravity-driven": "#fde2c4"}
#: Fig. 2's colours: bed spheres dark, flowing beads light
BED_COLOR, BEAD_COLOR = "#2b2b2b", "#d9c48c"


#: colour families of the angles when a figure shows several (shade: N)
_HUES = ("Blues", "Oranges", "Greens", "Purples", "Reds", "Greys")


def _proxies(ax: plt.Axes, entries: Sequence[tuple[dict[str, Any], str]]) -> None:
    """Legend entries without data (empty lines with the given style)."""
    for kw, text in entries:
        ax.plot([], [], label=text, **kw)


def _point_style(steady: bool, color: str, marker: str = "o") -> dict[str, Any]:
    return {"color": color, "marker": marker, "linestyle": "none",
            "markerfacecolor": color if steady else "none", "markeredgecolor": color}


def _nodata(ax: plt.Axes, text: str = NO_DATA) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", fontsize=6,
            color="0.35", wrap=True)


def _note(ax: plt.Axes, text: str, y: float = 0.02, x: float = 0.02, ha: str = "left",
          color: str = "0.3", va: str = "bottom") -> None:
    ax.text(x, y, text, transform=ax.transAxes, ha=ha, va=va, fontsize=5, color=color)


#: the figure attribute holding its caption (:func:`caption_note`)
_CAPTION = "_granflow_caption"


def caption_note(fig: plt.Figure, text: str) -> None:
    """Add ``text`` as a line of the figure's caption: one text under everything the figure
    draws (placed by :func:`save_figure`), never across its panels."""
    cap = getattr(fig, _CAPTION, None)
    if cap is None:
        cap = fig.text(0.0, 0.0, "", ha="left", va="top", fontsize=5, color="0.25")
        setattr(fig, _CAPTION, cap)
    lines = [ln for ln in cap.get_text().split("\n") if ln]
    if text not in lines:
        cap.set_text("\n".join([*lines, text]))


def _failed_note(ax: plt.Axes, label: str, fit: FitResult | None, y: float = 0.92,
                 x: float = 0.02, ha: str = "left", wrap_at: int | None = None) -> int:
    """A fit that failed, with its whole reason, in the figure's caption
    (:func:`caption_note`), not on the panel (``y``, ``x``, ``ha`` and ``wrap_at`` are
    kept for the callers' layout: nothing is drawn there); returns the lines it took on
    the panel, 0."""
    why = "no fit" if fit is None else (fit.message or "no reason given")
    if why.startswith("excluded: scene not steady"):
        caption_note(ax.figure, f"{label}: not fitted (not steady)")
        return 0
    caption_note(ax.figure, f"{label}: fit failed ({why})")
    return 0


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


def save_figure(fig: plt.Figure, outdir: str | os.PathLike, name: str,
                formats: Sequence[str] = FORMATS, rc: dict[str, Any] | None = None,
                tight: bool = True) -> list[Path]:
    """Write ``fig`` as ``outdir/<name>.<ext>`` for each of ``formats``, then close it.

    Each file is replaced atomically. ``rc`` (default :data:`RC`) holds the print
    settings (``savefig.dpi``); ``tight`` crops the page to what the figure draws.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    _place_caption(fig)
    with plt.rc_context(RC if rc is None else rc):
        for ext in formats:
            p = outdir / f"{name}.{ext}"
            with replacing(p) as tmp:
                fig.savefig(tmp, format=ext, bbox_inches="tight" if tight else None)
            paths.append(p)
    plt.close(fig)
    return paths


def _place_caption(fig: plt.Figure) -> None:
    """Put the caption (:func:`caption_note`) under everything else the figure draws, its
    lines wrapped to the figure's width."""
    cap = getattr(fig, _CAPTION, None)
    if cap is None or not cap.get_text():
        return
    cap.set_visible(False)
    if not hasattr(fig.canvas, "get_renderer"):  # a closed figure: draw it with Agg
        FigureCanvasAgg(fig)
    box = fig.get_tightbbox(fig.canvas.get_renderer())  # inches, without the caption
    cap.set_visible(True)
    width = max(box.width, fig.get_figwidth() * 0.6)
    chars = max(40, int(width * 72 / (0.52 * cap.get_fontsize())))
    lines = [w for ln in cap.get_text().split("\n") for w in textwrap.wrap(ln, chars)]
    cap.set_text("\n".join(lines))
    cap.set_position((box.x0 / fig.get_figwidth(), (box.y0 - 0.05) / fig.get_figheight()))


def _fraction(x: float) -> str:
    """2/3 for 0.6667 (a paper exponent as the paper writes it)."""
    f = Fraction(x).limit_denominator(12)
    return f"{f.numerator}/{f.denominator}" if f.denominator != 1 else f"{f.numerator}"


def _inset(ax: plt.Axes, bounds: Sequence[float], xlabel: str, ylabel: str,
           fontsize: float) -> plt.Axes:
    """An inset of ``ax`` at ``bounds`` (axes fraction) with small labels and ticks."""
    ins = ax.inset_axes(list(bounds))
    ins.set_xlabel(xlabel, fontsize=fontsize, labelpad=1)
    ins.set_ylabel(ylabel, fontsize=fontsize, labelpad=1)
    ins.tick_params(labelsize=5)
    return ins
