"""Figures a referee would accept: no text lies over data, over another panel or over
another text; axes are named by physical quantities, not code names; a log axis has more
than one labelled tick; no text sticks out of the figure; a PNG is at least
style.MIN_WIDTH_PX wide.

Checked on every figure the smoke run makes (its grid and the README's own sweep, with
synthetic datasets on those grids, steady and not), on the full synthetic grid (every
figure; also once per seed, as the default run), a sparse one and one whose fits all
failed, on Fig. 2 from a synthetic snapshot and on the ladder's figure. Nothing is
simulated: each figure is drawn, then measured with matplotlib's own bounding boxes
(``fig.canvas.draw()``, ``artist.get_window_extent()``).
"""

from __future__ import annotations

import functools
import itertools
import re
import struct

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
import xarray as xr
from helpers import ROOT, synthetic_hstop, synthetic_sweep
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text
from matplotlib.transforms import Bbox
from test_applicable import grid_hstop, grid_sweep
from test_figures import with_xi_points
from test_ladder import _ladder
from test_own_sweep import recipe

from granflow.analysis import sweep_fits as analysis
from granflow.engine import dump
from granflow.model import config as gconfig
from granflow.model import sweep as gsweep
from granflow.present.figures import ladder, particles, registry, style

#: an axis label that is a variable's name in the code (theta1_deg, c_surface), not a
#: physical quantity
CODE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)+$")


# ---------------------------------------------------------------------- the measurements
def _axes_of(ax) -> list:
    return [getattr(ax, n) for n in ("xaxis", "yaxis", "zaxis") if hasattr(ax, n)]


def _drawn_tick_labels(axis) -> list[Text]:
    """The tick labels ``axis`` draws: of its ticks inside the view, with a text."""
    if axis.axes.name == "3d":  # Axis3D places its labels while drawing: take them as drawn
        n = len(axis.get_majorticklocs())
        ticks = axis.majorTicks[:n]
    else:
        ticks = axis._update_ticks()  # the ticks Axis.draw draws (inside the view)
    return [lab for t in ticks for lab in (t.label1, t.label2)
            if lab.get_visible() and lab.get_text().strip()]


def every_axes(fig) -> list:
    """The figure's panels, each followed by its insets."""
    return [a for top in fig.axes for a in (top, *top.child_axes)]


def items(fig, renderer) -> list[tuple[str, Bbox, object]]:
    """(what, display box, owning axes or None) of every text the figure draws: each legend
    as one box, each drawn tick label, axis label, title, note, annotation and figure
    text."""
    axes = every_axes(fig)
    owner = {}
    for a in axes:  # a panel's texts, then its insets' (findobj on a panel finds both)
        owner.update({id(t): a for t in a.findobj(Text)})
    legends = [lg for lg in [*fig.legends, *(a.get_legend() for a in axes)]
               if lg is not None and lg.get_visible()]
    skip = {id(t) for lg in legends for t in lg.findobj(Text)}
    out = [(f"legend [{lg.texts[0].get_text() if lg.texts else ''} ...]",
            lg.get_window_extent(renderer), lg.axes) for lg in legends]
    for a in axes:
        for axis in _axes_of(a):
            skip |= {id(t) for t in axis.findobj(Text)}
            if not (a.get_visible() and a.axison):
                continue
            drawn = _drawn_tick_labels(axis) + [axis.label, axis.get_offset_text()]
            out += [(t.get_text(), t.get_window_extent(renderer), a) for t in drawn
                    if t.get_visible() and t.get_text().strip()]
    for t in fig.findobj(Text):
        if id(t) in skip or not t.get_visible() or not t.get_text().strip():
            continue
        a = owner.get(id(t))
        if a is not None and not a.get_visible():
            continue
        out.append((t.get_text(), t.get_window_extent(renderer), a))
    return out


def _hit(a: Bbox, b: Bbox, px: float = 1.0) -> Bbox | None:
    """The overlap of two boxes when it is more than ``px`` each way, else None."""
    box = Bbox.intersection(a, b)
    return box if box is not None and box.width > px and box.height > px else None


def clashes(fig) -> list[str]:
    """Every text (:func:`items`) lying over the data area of a panel other than its own
    (an inset's texts may lie in its parent), over a data mark of a panel (a point, line
    or error bar: ``style._marks``), or over another text."""
    FigureCanvasAgg(fig)
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    panels = [a for a in every_axes(fig) if a.get_visible() and a.axison]
    parent = {id(c): a for a in fig.axes for c in a.child_axes}
    found = items(fig, r)
    out = []
    for what, box, owner in found:
        for k, a in enumerate(panels):
            hit = _hit(box, a.get_window_extent(r), px=2.0)
            if hit is None:
                continue
            if a is not owner and a is not parent.get(id(owner)):
                out.append(f"{what!r} over panel {k}")
            elif a.name != "3d" and style._marks_in(a, hit.padded(-1.0)):
                # (a 3D panel's data are drawn projected: its texts are checked as texts)
                out.append(f"{what!r} over the data of panel {k}")
    for (w1, b1, _), (w2, b2, _) in itertools.combinations(found, 2):
        if _hit(b1, b2):
            out.append(f"{w1!r} over {w2!r}")
    return out


def has_data(ax) -> bool:
    pts, _, lines = style._marks(ax)
    return bool(len(pts) or lines)


def label_problems(fig) -> list[str]:
    """Panels with data whose axis is unnamed or named by a code name; log axes with fewer
    than two labelled ticks; a text sticking out of the figure's width by more than 10 %
    (a one-line legend title made Fig. 4 half as wide again, its panels squeezed)."""
    fig.canvas.draw()
    out = []
    page = fig.get_tightbbox(fig.canvas.get_renderer()).width
    if page > 1.1 * fig.get_figwidth():
        out.append(f"page {page:.2f} in wide, the figure {fig.get_figwidth():.2f} in")
    for k, a in enumerate(a for a in every_axes(fig) if a.get_visible() and a.axison):
        if a.name == "3d" or not has_data(a):
            continue
        shared = [s for s in a.get_shared_y_axes().get_siblings(a) if s is not a]
        for which, text in (("x", a.get_xlabel()), ("y", a.get_ylabel())):
            if which == "y" and not text.strip() and any(s.get_ylabel() for s in shared):
                continue  # sharey: the row's first panel names it
            if not text.strip() or CODE_NAME.match(text.strip()):
                out.append(f"panel {k}: {which} label {text!r}")
        for axis, scale in ((a.xaxis, a.get_xscale()), (a.yaxis, a.get_yscale())):
            if scale == "log" and len(_drawn_tick_labels(axis)) < 2:
                out.append(f"panel {k}: log axis with ticks "
                           f"{[t.get_text() for t in _drawn_tick_labels(axis)]}")
    return out


@pytest.fixture
def kept(monkeypatch) -> dict:
    """Each figure drawn, kept after saving (its artists stay measurable), at a test
    resolution."""
    monkeypatch.setitem(style.RC, "savefig.dpi", 40)
    monkeypatch.setattr(style, "MIN_WIDTH_PX", 0)
    figs: dict = {}
    real = style.save_figure

    def spy(fig, outdir, name, formats=("png", "pdf"), **kw):
        figs[name] = fig
        return real(fig, outdir, name, formats, **kw)

    monkeypatch.setattr(style, "save_figure", spy)
    return figs


# ------------------------------------------------------------------- the checks, checked
def test_the_checks_see_text_over_data_a_panel_or_a_text():
    fig, axes = style._figure(1, 2, height=2.0)
    a, b = axes[0]
    for ax in (a, b):
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    a.plot([0, 1], [0, 1], "o-")
    b.plot([0, 1], [1, 0], "s")
    fig.tight_layout()
    assert clashes(fig) == [] and label_problems(fig) == []
    a.text(0.5, 0.5, "on the line", transform=a.transAxes)
    a.text(0.1, 0.1, "a note of (a) running far into the panel beside it, (b)",
           transform=a.transAxes, va="top")
    b.legend(["over (b)'s first point"], loc="upper left")
    got = clashes(fig)
    assert "'on the line' over the data of panel 0" in got
    assert "'a note of (a) running far into the panel beside it, (b)' over panel 1" in got
    assert any(g.startswith("\"legend [over (b)'s first point ...]\" over the data of panel 1")
               for g in got), got
    b.set_ylabel("c_surface")
    b.set_yscale("log")
    b.set_ylim(0.5, 0.9)
    b.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    problems = label_problems(fig)
    assert problems[0].startswith("page ")  # (a)'s long note runs out of the figure
    assert problems[1:] == ["panel 1: y label 'c_surface'", "panel 1: log axis with ticks []"]
    plt.close(fig)
    fig, axes = style._figure()
    axes[0, 0].plot([0, 1], [0, 1], "o", label="x")
    axes[0, 0].set_xlabel("x (m)")
    axes[0, 0].set_ylabel("y (m)")
    fig.tight_layout()
    assert label_problems(fig) == []
    fig.legend(title="a note on one line, wider than the figure " * 2, loc="upper center",
               bbox_to_anchor=(0.5, 0.0))
    assert label_problems(fig)[0].startswith("page ")
    plt.close(fig)


def test_a_short_log_axis_has_several_labelled_ticks():
    """Fig. 5c's shear rate from 0.13 to 0.27 showed one label (0.2): now 0.15, 0.2, 0.25."""
    fig, axes = style._figure()
    ax = axes[0, 0]
    ax.plot([0.13, 0.27], [1.0, 2.0], "o")
    style._log(ax)
    ax.set_xlim(0.13, 0.27)
    fig.canvas.draw()
    assert [t.get_text() for t in _drawn_tick_labels(ax.xaxis)] == ["0.15", "0.2", "0.25"]
    plt.close(fig)


# ----------------------------------------------------------------------- the grids drawn
def grid_inputs(yaml_text: str, steady: bool, tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text(yaml_text)
    cfg = gconfig.load(path)
    points, cases = gsweep.points(cfg), gsweep.hstop_cases(cfg)
    sw, hs = grid_sweep(points, steady=steady), grid_hstop(cases)
    fits = analysis.analysis_dataset(sw, hs, hstop_file=str(tmp_path / "hstop" / "hstop.nc"))
    return sw, hs, fits, registry.figures_fed_by(*registry.grid_datasets(points, cases))


@functools.lru_cache(maxsize=1)
def full_grid():
    """test_figures' full synthetic grid (every figure fed), analysed once."""
    sweep, hstop = synthetic_sweep(unsteady=(0, 9)), synthetic_hstop()
    return sweep, hstop, with_xi_points(analysis.analysis_dataset(sweep, hstop))


def seeded(sweep, seeds=(1, 2, 3)):
    """The sweep run once per seed (as the default run's: bands, bars and their note), each
    seed's velocities a few per cent apart."""
    runs = []
    for k in seeds:
        one = sweep.copy(deep=True)
        one["vx"] = one["vx"] * (1 + 0.02 * k)
        runs.append(one.assign_coords(scene=[f"{s}/seed~{k}" for s in sweep["scene"].values],
                                      seed=("scene", np.full(sweep.sizes["scene"], k))))
    return xr.concat(runs, dim="scene")


def inputs(case: str, tmp_path):
    """(sweep, hstop, fits, figures) of each case."""
    if case == "seeds":
        sweep, hstop, _ = full_grid()
        sweep = seeded(sweep)
        return sweep, hstop, with_xi_points(analysis.analysis_dataset(sweep, hstop)), \
            list(registry.FIGURES)
    if case.startswith("smoke"):
        return grid_inputs("fidelity: smoke\nstudy: smoke\n", case == "smoke-steady", tmp_path)
    if case.startswith("own"):
        return grid_inputs(recipe(ROOT)[0], case == "own-steady", tmp_path)
    sweep, hstop, fits = full_grid()
    if case == "sparse":
        sweep, hstop = sweep.isel(scene=[0, 9]), None
        fits = analysis.analysis_dataset(sweep, None)
    elif case == "failed":
        fits = fits.copy(deep=True)
        fits["converged"][:] = 0
        fits["message"][:] = "forced failure of every fit, a long reason to wrap in a caption"
    return sweep, hstop, fits, list(registry.FIGURES)


CASES = ["smoke", "smoke-steady", "own", "own-steady", "full", "seeds", "sparse", "failed"]


@pytest.mark.parametrize("case", CASES)
def test_no_text_over_data_panels_or_texts(tmp_path, kept, case):
    """Every figure the workflow makes for each grid: no clash, physical axis names,
    readable log axes. The smoke grid's are those of a smoke run."""
    sweep, hstop, fits, names = inputs(case, tmp_path)
    if case == "smoke":
        assert names == ["fig04", "fig05", "fig08", "fig09", "fig11", "fig12", "fig13"]
    registry.make_all(sweep, hstop, fits, tmp_path, names=names, formats=("png",))
    assert sorted(kept) == sorted(names)
    bad = {name: clashes(fig) + label_problems(fig) for name, fig in kept.items()}
    assert {k: v for k, v in bad.items() if v} == {}


def snapshot() -> dump.Snapshot:
    """A scene of Fig. 2's kind: 4 bed spheres (3d) and 600 beads on an 8d x 8d base."""
    rng = np.random.default_rng(2)
    d, n = 0.006, 600
    x = np.r_[[0.012, 0.036, 0.012, 0.036], rng.uniform(0, 8 * d, n)]
    y = np.r_[[0.012, 0.012, 0.036, 0.036], rng.uniform(0, 8 * d, n)]
    z = np.r_[np.full(4, 0.0), rng.uniform(0.01, 0.15, n)]
    cols = {"type": np.r_[np.full(4, 2.0), np.ones(n)], "x": x, "y": y, "z": z,
            "vx": np.zeros(n + 4), "vy": np.zeros(n + 4), "vz": np.zeros(n + 4),
            "radius": np.r_[np.full(4, 1.5 * d), np.full(n, d / 2)]}
    return dump.Snapshot(timestep=14384, box=np.array([[0, 8 * d], [0, 8 * d], [-d, 0.16]]),
                         boundary=("pp", "pp", "fm"), columns=cols)


def test_fig02_and_the_ladder_clear(tmp_path, kept):
    """Fig. 2 (the smoke run's too) and the ladder's figure: no clash, axes named with their
    units (the ladder's y by the parameter's symbol, not theta1_deg), a labelled log axis."""
    particles.fig02(snapshot(), tmp_path / "fig02.png", formats=("png",), dpi=40,
                    title="θ = 20°, N = 62500, Γ = 4.26")
    ladder.ladder_figure(_ladder(), tmp_path / "ladder.png")
    assert sorted(kept) == ["fig02", "ladder"]
    bad = {name: clashes(fig) + label_problems(fig) for name, fig in kept.items()}
    assert {k: v for k, v in bad.items() if v} == {}
    ylabels = [a.get_ylabel() for a in kept["ladder"].axes if a.axison]
    assert ylabels == ["θ1 (°)", "L (length in d)"], ylabels


def png_width(path) -> int:
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n" and raw[12:16] == b"IHDR"
    return struct.unpack(">I", raw[16:20])[0]


def test_every_png_is_wide_enough_for_the_readme(tmp_path, monkeypatch):
    """At a resolution that would make them 140 px wide, the smoke run's figures, Fig. 2 and
    the ladder's are written MIN_WIDTH_PX wide or more (and not much more)."""
    monkeypatch.setitem(style.RC, "savefig.dpi", 40)
    sweep, hstop, fits, names = inputs("smoke", tmp_path)
    paths = registry.make_all(sweep, hstop, fits, tmp_path, names=names, formats=("png",))
    paths += particles.fig02(snapshot(), tmp_path / "fig02.png", formats=("png",), dpi=40)
    paths += ladder.ladder_figure(_ladder(), tmp_path / "ladder.png")
    widths = {p.stem: png_width(p) for p in paths}
    assert len(widths) == len(names) + 2
    assert all(style.MIN_WIDTH_PX <= w <= 1.1 * style.MIN_WIDTH_PX for w in widths.values()), \
        widths
