"""granflow.present.figures: every figure renders to PNG for full, sparse and empty inputs; failed
fits say so, unsteady runs are labelled, a grid that feeds no panel is said once; the paper's
curves, a legend entry for every kind of mark, and the spread over realizations (synthetic
datasets with known answers, Agg at a test resolution). Where texts lie, axis names, log
ticks and PNG widths: tests/test_figure_layout.py."""

from __future__ import annotations

import dataclasses
import math
import types
from pathlib import Path

import matplotlib.colors
import matplotlib.lines
import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import PolyCollection
from helpers import synthetic_hstop, synthetic_profiles, synthetic_sweep, texts_of

from granflow.analysis import sweep_fits as analysis
from granflow.present.figures import common, gravity, registry, style, vibration
from granflow.reduce import collect


def kept(monkeypatch) -> dict:
    """Keep each Figure object drawn (closed after saving, its artists stay readable)."""
    monkeypatch.setitem(style.RC, "savefig.dpi", 50)
    monkeypatch.setattr(style, "MIN_WIDTH_PX", 0)
    figs: dict = {}
    real = style.save_figure

    def spy(fig, outdir, name, formats=("png", "pdf"), **kw):
        fig.canvas.draw()
        figs[name] = fig
        return real(fig, outdir, name, formats, **kw)

    monkeypatch.setattr(style, "save_figure", spy)
    return figs


def xi_contract(gamma, seed, xi, delta, prefix: str = "", **more) -> xr.Dataset:
    """Fig. 10's points as the fits store them (COMMON contract: dimension xi_point,
    coordinates gamma and seed, variables xi_over_d and delta_over_beta_d, units "1")."""
    data = {f"{prefix}xi_over_d": ("xi_point", np.asarray(xi, float), {"units": "1"}),
            f"{prefix}delta_over_beta_d": ("xi_point", np.asarray(delta, float), {"units": "1"})}
    data.update({f"{prefix}{k}": ("xi_point", np.asarray(v)) for k, v in more.items()})
    return xr.Dataset(data, coords={f"{prefix}gamma": ("xi_point", np.asarray(gamma, float)),
                                    f"{prefix}seed": ("xi_point", np.asarray(seed, int))})


def with_xi_points(fits: xr.Dataset) -> xr.Dataset:
    """The synthetic sweep's fits with the Fig. 10 points (xi/d = 28.5/Gamma of the
    synthetic profiles) when the analysis does not store them yet (its names prefixed: the
    fits Dataset has gamma on its fit dimension)."""
    if "xi_point" in fits.dims:
        return fits
    g = np.array([2.13, 4.26, 6.40] * 2)
    n = np.array([62500] * 3 + [112500] * 3)
    return fits.merge(xi_contract(g, np.ones(6, int), 28.5 / g, 28.5 / g, prefix="xi_point_",
                                  n_paper=n))


@pytest.fixture(scope="module")
def full():
    sweep = synthetic_sweep(unsteady=(0, 9))
    hstop = synthetic_hstop()
    return sweep, hstop, with_xi_points(analysis.analysis_dataset(sweep, hstop))


def test_full_inputs_render_every_figure(tmp_path, monkeypatch, full):
    seen = texts_of(monkeypatch)
    sweep, hstop, fits = full
    paths = registry.make_all(sweep, hstop, fits, tmp_path, formats=("png",))
    assert sorted(p.name for p in paths) == [f"fig{n:02d}.png" for n in range(3, 14)]
    for p in paths:
        assert p.stat().st_size > 2000 and p.read_bytes()[:4] == b"\x89PNG"
    joined = {k: " ".join(v) for k, v in seen.items()}
    assert "not steady" in joined["fig05"] and "not steady" in joined["fig09"]
    for name in ("fig03", "fig06", "fig07"):
        assert "not available" in joined[name], name          # Gaudel et al. 2016
    assert "Eq. 1, Γ = 0: θ1 = 20.9" in joined["fig03"]
    assert "fit failed" not in joined["fig11"]
    # both temperatures in Figs. 11 (fits) and both beta_tilde in Fig. 7
    assert "Eq. 9, T:" in joined["fig11"] and "Eq. 9, T_inc (+):" in joined["fig11"]
    assert "on h/h_stop_NV d/λ" in joined["fig07"] and "on h/h_stop_NV " in joined["fig07"]


def test_sparse_and_failed_fits_are_announced(tmp_path, monkeypatch):
    seen = texts_of(monkeypatch)
    a = synthetic_profiles(28.0, 37500, 0.0, steady=False)
    b = synthetic_profiles(20.0, 62500, 4.26, kind="exponential")
    sweep = collect.collect([a, b])
    pairs = analysis.analyse(sweep, None)
    # an Eq. 9 fit that failed: its number must not appear
    pairs = [(c, dataclasses.replace(f, converged=False, message="forced failure",
                                     params={k: float("nan") for k in f.params}))
             if f.extra.get("key") == "eq9" else (c, f) for c, f in pairs]
    registry.make_all(sweep, None, pairs, tmp_path, names=["fig03", "fig05", "fig11"],
                     formats=("png",))
    joined = {k: " ".join(v) for k, v in seen.items()}
    # no h_stop dataset: one statement, not panels of "no data"
    assert " ".join(joined["fig03"].split()) == (
        "fig03: not drawn, this study's grid does not feed it; it needs h_stop chains at 2 "
        "angles or more at one (Γ, d/λ).")
    assert "Eq. 9: fit failed (forced failure)" in joined["fig11"]
    assert "α =" not in joined["fig11"]
    assert "not steady" in joined["fig05"]


def test_empty_inputs_render_every_figure(tmp_path, monkeypatch):
    seen = texts_of(monkeypatch)
    paths = registry.make_all(None, None, analysis.analysis_dataset(None, None), tmp_path,
                             formats=("png",))
    assert len(paths) == 11
    for name, texts in seen.items():
        assert any(style.NOT_FED in t for t in texts), name


def test_unknown_figure_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown figure 'fig99'"):
        registry.make_all(None, None, [], tmp_path, names=["fig99"])


def test_fig10_gamma_axis_and_fig03_layout_readable(tmp_path, monkeypatch):
    """Readable in print: fig10's short log Gamma axis has tick labels; fig03's note
    sits in the title line, its legend has one column per Gamma."""
    figs = {}
    real = style.save_figure

    def keep(fig, outdir, name, formats=("png", "pdf"), **kw):
        fig.canvas.draw()
        figs[name] = {
            "x": [t.get_text() for t in fig.axes[0].get_xticklabels(minor=True)
                  + fig.axes[0].get_xticklabels() if t.get_text()],
            "title": fig.axes[0].get_title(loc="left"),
            "ncol": fig.axes[0].get_legend()._ncols if fig.axes[0].get_legend() else 0}
        return real(fig, outdir, name, formats, **kw)

    monkeypatch.setattr(style, "save_figure", keep)
    monkeypatch.setitem(style.RC, "savefig.dpi", 60)
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    registry.make_all(sweep, hstop, with_xi_points(analysis.analysis_dataset(sweep, hstop)),
                     tmp_path, names=["fig03", "fig10"], formats=("png",))
    assert {"2", "3", "5"} <= set(figs["fig10"]["x"]), figs["fig10"]["x"]
    assert style.NO_EXPERIMENT in figs["fig03"]["title"]
    assert figs["fig03"]["ncol"] == 2


def test_every_figure_has_a_caption_and_the_report_renders_it(root, tmp_path):
    """Each figure's caption says what the paper's figure shows and what this run's shows;
    workflow/report/figure.rst is made from them and renders per figure."""
    import types

    import jinja2

    from granflow.present import report

    names = [f"fig{n:02d}" for n in range(2, 14)]
    for name in names:
        text = registry.caption(name)
        assert text.startswith("Paper: ") and " This run: " in text, name
    rst = (root / "workflow" / "report" / "figure.rst").read_text()
    assert rst == registry.caption_rst()  # regenerate: registry.caption_rst()
    env = jinja2.Environment()
    for name in names[1:]:
        out = env.from_string(rst).render(
            snakemake=types.SimpleNamespace(wildcards={"fig": name}))
        assert out.strip() == f"**{name}.** {registry.caption(name)}"
    png = tmp_path / "fig10.png"
    png.write_bytes(b"\x89PNG fake")
    fits = tmp_path / "fits.csv"
    fits.write_text("parameter,condition,value,std,n_points,paper_value,rel_deviation,status\n")
    page = report.one_page([png], fits, "t")
    assert ("<figcaption><b>fig10</b> Paper: xi/d (Eq. 7, blue) and delta/(beta d) (Eq. 12, "
            "red) against Gamma at 20 deg, with the 1/Gamma guide. This run: ") in page


def test_guide_line_stays_inside_the_data_known_answer():
    """σ ∝ γ̇² through the data's geometric mean (1e-3, 1) drawn only while inside the data's
    y range 1e-2 .. 1e2: x from 1e-4 to 1e-2 (not over the data's 6 decades of x)."""
    x, y = style._guide_x([1e-6, 1.0], [1e-2, 1e2], 2.0, n=3)
    assert x == pytest.approx([1e-4, 1e-3, 1e-2], rel=1e-9)
    assert y == pytest.approx([1e-2, 1.0, 1e2], rel=1e-9)


def test_touches_sees_lines_markers_and_texts():
    import matplotlib.pyplot as plt
    from matplotlib.transforms import Bbox

    fig, ax = plt.subplots(figsize=(2, 2), dpi=100)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.plot([0, 1], [1, 0], "-")                              # a falling line
    fig.canvas.draw()
    box = lambda x0, y0, x1, y1: Bbox(ax.transData.transform([(x0, y0), (x1, y1)]))  # noqa: E731
    assert style._touches(ax, box(0.05, 0.8, 0.3, 0.9))      # upper left: on the line
    assert not style._touches(ax, box(0.7, 0.8, 0.95, 0.95))  # upper right: clear
    ax.plot([0.8], [0.9], "o", ms=4)                           # a point there
    assert style._touches(ax, box(0.7, 0.8, 0.95, 0.95))
    assert not style._touches(ax, box(0.05, 0.02, 0.2, 0.1))
    ax.text(0.1, 0.05, "note")
    assert style._touches(ax, box(0.05, 0.02, 0.2, 0.1))
    plt.close(fig)


def test_law_legends_clear_of_the_data_and_guides_inside_it(tmp_path, monkeypatch):
    """Print check: fig04(d)'s Eq. 2 legend meets neither its line nor a point;
    fig07's and fig11's legends lie under their axes; the flow-curve guides of fig05(c) and
    fig09(b) stay within the data's y range."""
    seen: dict[str, dict] = {}
    real = style.save_figure

    def keep(fig, outdir, name, formats=("png", "pdf"), **kw):
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        info = {}
        if name == "fig04":  # (d)'s legend under the figure, clear of the panel
            ax = fig.axes[3]
            leg = fig.legends[0]
            info["clear"] = not style._touches(ax, leg.get_window_extent(r))
            info["labels"] = [t.get_text() for t in leg.get_texts()]
        elif name in ("fig07", "fig11"):
            ax = fig.axes[0]
            leg = ax.get_legend()
            info["below"] = (leg is not None and leg.get_window_extent(r).y1
                             < ax.get_window_extent(r).y0)
        else:
            ax = fig.axes[2 if name == "fig05" else 1]
            guide = [ln for ln in ax.get_lines() if "(guide)" in ln.get_label()]
            data = [ln.get_ydata() for ln in ax.get_lines() if ln not in guide]
            ys = np.concatenate([np.asarray(d, float) for d in data if len(d)])
            info["guide"] = (float(np.min(guide[0].get_ydata())),
                             float(np.max(guide[0].get_ydata()))) if guide else None
            info["data"] = (float(np.nanmin(ys)), float(np.nanmax(ys)))
        seen[name] = info
        return real(fig, outdir, name, formats, **kw)

    monkeypatch.setattr(style, "save_figure", keep)
    monkeypatch.setitem(style.RC, "savefig.dpi", 60)
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    registry.make_all(sweep, hstop, analysis.analysis_dataset(sweep, hstop), tmp_path,
                     names=["fig04", "fig05", "fig07", "fig09", "fig11"], formats=("png",))
    assert any(t.startswith("(d) Eq. 2: c3D = ") for t in seen["fig04"]["labels"]), seen["fig04"]
    assert seen["fig04"]["clear"]
    assert seen["fig07"]["below"] and seen["fig11"]["below"]
    for name in ("fig05", "fig09"):
        (glo, ghi), (dlo, dhi) = seen[name]["guide"], seen[name]["data"]
        assert dlo * (1 - 1e-9) <= glo < ghi <= dhi * (1 + 1e-9), (name, seen[name])


# ----------------------------------------------------------------- the paper's own curves
def _line(fig, label_start: str) -> matplotlib.lines.Line2D:
    """The one drawn line (with data) whose label starts with ``label_start``."""
    got = [ln for ax in fig.axes for ln in ax.get_lines()
           if ln.get_label().startswith(label_start) and len(ln.get_xdata())]
    assert len(got) == 1, [ln.get_label() for ax in fig.axes for ln in ax.get_lines()]
    return got[0]


def test_paper_curves_and_values_are_drawn(tmp_path, monkeypatch, full):
    """Eq. 1 of the paper in fig03 (θ1 = 20.92°, θ2 = 33.56°, L = 4.73 at Γ = 0), Γc = 0.28
    in fig06, ±0.115 exp(−0.112 z/d) in fig13, and fig10's 1/Γ guide at the paper's scale:
    δ/(βd) = 1/(κβ) = 1/(0.112 × 2/3) at Γ = 2.13: Γ ξ/d = 2.13 × 1.5 / 0.112 = 28.527."""
    figs = kept(monkeypatch)
    sweep, hstop, fits = full
    registry.make_all(sweep, hstop, fits, tmp_path, names=["fig03", "fig06", "fig10", "fig13"],
                     formats=("png",))
    eq1 = _line(figs["fig03"], "Eq. 1, paper, Γ = 0: θ1 = 20.92°")
    t = np.arctan(np.asarray(eq1.get_xdata(), float))
    t1, t2 = math.tan(math.radians(20.92)), math.tan(math.radians(33.56))
    assert np.asarray(eq1.get_ydata()) == pytest.approx(
        4.73 * np.log((t2 - t1) / (np.tan(t) - t1)), rel=1e-9)
    assert _line(figs["fig03"], "Eq. 1, paper, Γ = 0.21: θ1 = 20.47°,\nθ2 = 32.00°, L = 2.19")
    gc = _line(figs["fig06"], "paper: Γc = 0.28 (DEM)")
    fit_gc = common._one(fits, "gamma_c").value("Gamma_c")
    assert gc.get_xdata()[-1] == pytest.approx(0.28 / fit_gc, rel=1e-9)
    assert gc.get_ydata()[-1] == 0.0
    env = _line(figs["fig13"], "paper: ±0.115 exp(−0.112 z/d)")
    z = np.asarray(env.get_ydata(), float)
    assert np.asarray(env.get_xdata()) == pytest.approx(0.115 * np.exp(-0.112 * z), rel=1e-12)
    guide = _line(figs["fig10"], "paper: $\\propto 1/\\Gamma$")
    assert np.asarray(guide.get_xdata()) * np.asarray(guide.get_ydata()) == pytest.approx(
        2.13 * 1.5 / 0.112, rel=1e-12)


#: the modules that draw Figs. 3-13
FIGURE_MODULES = ("ablation", "common", "gravity", "panels", "registry", "style", "vibration")


@pytest.mark.parametrize("module", FIGURE_MODULES)
def test_no_literal_paper_number_and_no_positional_scene_in_the_figures_modules(module):
    """The paper's numbers come from paper_values or the law registry: none of its fitted
    values is typed in the code or the strings of the modules of Figs. 3-13 (docstrings
    aside); scenes are selected by their labels, never by position (``.values[``)."""
    import ast
    import re

    src = (Path(style.__file__).parent / f"{module}.py").read_text()
    assert ".values[" not in src
    tree = ast.parse(src)
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body
            and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    consts = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and id(n) not in docs]
    numbers = {float(c) for c in consts if isinstance(c, (int, float)) and not isinstance(c, bool)}
    text = " ".join(c for c in consts if isinstance(c, str))
    for typed in ("20.92", "33.56", "4.73", "20.47", "2.19", "24.7", "0.009", "0.595", "0.28",
                  "1.48", "0.136", "0.18", "0.108", "0.59", "1.33", "0.112", "0.115"):
        assert float(typed) not in numbers, typed
        assert not re.search(rf"(?<![\d.]){re.escape(typed)}(?!\d)", text), typed


# ------------------------------------------------------------ a legend entry for each mark
def _kinds_without_entry(fig) -> list[tuple]:
    """The kinds of mark drawn (a line style; a marker, filled or hollow; a bar) that no
    legend of the figure has an entry for. A hollow marker is covered by its shape in some
    entry and a hollow entry ("not steady")."""
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    handles = [h for leg in legends for h in leg.legend_handles]

    def marker(h) -> str:
        m = h.get_marker() if hasattr(h, "get_marker") else "None"
        return "bar" if m in ("_", "|") else str(m)

    def hollow(h) -> bool:
        return str(h.get_markerfacecolor()) == "none"

    styles = {h.get_linestyle() for h in handles if hasattr(h, "get_linestyle")}
    marks = {(marker(h), hollow(h)) for h in handles if marker(h) not in ("None", "none", "")}
    missing = []
    for ax in fig.axes:
        for ln in ax.get_lines():
            if not len(ln.get_xdata()):
                continue
            ls, m = ln.get_linestyle(), marker(ln)
            if ls not in ("None", "none", "", " ") and ls not in styles:
                missing.append((ax.get_label(), "line", ls))
            if m in ("None", "none", ""):
                continue
            if m == "bar":
                ok = any(k == "bar" for k, _ in marks)
            elif hollow(ln):
                ok = any(k == m for k, _ in marks) and any(hol for _, hol in marks)
            else:
                ok = (m, False) in marks
            if not ok:
                missing.append((ax.get_label(), "marker", m, hollow(ln)))
    return missing


def test_every_kind_of_mark_has_a_legend_entry(tmp_path, monkeypatch, full):
    """fig04(b)'s dotted tan θ lines and (d)'s filled points, fig09(c)'s fit lines, fig12's
    lines and "+" (and every other mark of Figs. 4, 5, 9, 12) have legend entries."""
    figs = kept(monkeypatch)
    sweep, hstop, fits = full
    registry.make_all(sweep, hstop, fits, tmp_path, names=["fig04", "fig05", "fig09", "fig12"],
                     formats=("png",))
    for name, fig in figs.items():
        assert _kinds_without_entry(fig) == [], name


# --------------------------------------------------------------------- fig05: 18 series
def test_fig05_colour_tells_theta_and_n_and_marker_tells_gamma(tmp_path, monkeypatch):
    """12 gravity scenes, θ 24 and 28° x N 12500 and 37500 x Γ 0, 0.021, 0.043: in fig05(a)
    4 colours, one per (θ, N), and 3 markers, one per Γ (the 10 category colours, one per
    series, came round again before)."""
    figs = kept(monkeypatch)
    grid = [(th, n, g) for th in (24.0, 28.0) for n in (12500, 37500) for g in (0.0, 0.021, 0.043)]
    sweep = collect.collect([synthetic_profiles(th, n, g, seed=k)
                             for k, (th, n, g) in enumerate(grid)])
    registry.make_all(sweep, None, [], tmp_path, names=["fig05"], formats=("png",))
    series = [ln for ln in figs["fig05"].axes[0].get_lines() if len(ln.get_xdata())
              and ln.get_linestyle() == "None"]
    assert len(series) == 12
    colour = [tuple(matplotlib.colors.to_rgba(ln.get_color())) for ln in series]
    assert len(set(colour)) == 4 and len({ln.get_marker() for ln in series}) == 3
    # drawn in the grid's order: the same colour for the same (θ, N), the same marker for Γ
    assert [colour.index(c) for c in colour] == [0, 0, 0, 3, 3, 3, 6, 6, 6, 9, 9, 9]
    assert [ln.get_marker() for ln in series] == ["o", "s", "D"] * 4


def test_fig05c_axis_spans_the_flowing_scenes_only(tmp_path, monkeypatch):
    """A scene that does not flow (v 1e-5 of its flowing value, shear rate ~1e-6) is left out
    of the flow curves and named in the caption; the shear-rate axis starts at the flowing
    scenes' lowest shear rate (over 0.02 here; the arrested one pulled it to ~1e-6)."""
    figs = kept(monkeypatch)
    flowing = synthetic_profiles(28.0, 37500, 0.0)
    still = synthetic_profiles(24.0, 12500, 0.0, seed=3)
    for v in ("vx", "shear_rate", "surface_vx", "mean_vx"):
        still[v] = still[v] * 1e-5
    sweep = collect.collect([flowing, still])
    registry.make_all(sweep, None, analysis.analysis_dataset(sweep, None), tmp_path,
                     names=["fig05"], formats=("png",))
    c = figs["fig05"].axes[2]
    lo, hi = c.get_xlim()
    assert lo > 0.01 and hi < 10, (lo, hi)
    caption = " ".join(" ".join(t.get_text() for t in figs["fig05"].texts).split())
    assert "Flow curves: not flowing" in caption and "θ=24°, N=12500, Γ=0" in caption


# ------------------------------------------------------------------- fig03: failure text
def test_fig03_failure_reason_is_printed_whole(tmp_path, monkeypatch, full):
    """A failed Eq. 1 fit's reason is printed whole (it was cut at 45 characters:
    "h_stop...)")."""
    seen = texts_of(monkeypatch)
    sweep, hstop, fits = full
    why = "too few points: 3 finite point(s) with h_stop > 0 for 3 parameters"
    k = int(np.flatnonzero((fits["law"].values == "eq1")
                           & np.isclose(fits["gamma"].values, 0.21))[0])
    fits = fits.copy(deep=True)
    fits["converged"][k] = 0
    fits["message"][k] = why
    registry.make_all(None, hstop, fits, tmp_path, names=["fig03"], formats=("png",))
    legend_text = " ".join(" ".join(seen["fig03"]).split())
    assert f"Eq. 1, Γ = 0.21: fit failed ({why})" in legend_text


# ----------------------------------------------------------------- fig08(d): error bars
def test_fig08d_points_carry_bars(tmp_path, monkeypatch):
    """With one seed, bulk φ's bar is the s.d. of φ(z) over the bulk bins: φ alternating
    0.59 ± 0.002 over an even number n of bins has s.d. 0.002 √(n/(n − 1))."""
    figs = kept(monkeypatch)
    ds = synthetic_profiles(20.0, 62500, 4.26, kind="exponential", noise=0.0)
    sweep = collect.collect([ds])
    z, h = sweep["z_over_d"].values, float(sweep["h_over_d"].values[0])
    bulk = (z > 2.0) & (z < h - 2.0)
    n = int(bulk.sum())
    sign = np.where(np.arange(z.size) % 2 == 0, 1.0, -1.0)
    sweep["phi"][0] = np.where(bulk, 0.59 + 0.002 * sign, sweep["phi"].values[0])
    registry.make_all(sweep, None, [], tmp_path, names=["fig08"], formats=("png",))
    dd = figs["fig08"].axes[3]
    bars = [c for c in dd.containers if c.has_yerr]
    assert len(bars) == 1
    seg = bars[0].lines[2][0].get_segments()[0]
    half = (seg[1][1] - seg[0][1]) / 2
    expected = 0.002 * math.sqrt(n / (n - 1)) if n % 2 == 0 else None
    assert expected is not None and half == pytest.approx(expected, rel=1e-6)


# ------------------------------------------------------------------------ realizations
def seeded_sweep() -> xr.Dataset:
    """Two seeds of one gravity point: seed 2's velocity is 1.1 times seed 1's."""
    a = synthetic_profiles(28.0, 37500, 0.0, noise=0.0)
    b = a.copy(deep=True)
    b["vx"] = b["vx"] * 1.1
    name = a.attrs["scene_name"]
    sweep = collect.collect([a, b], names=[f"{name}/seed~1", f"{name}/seed~2"])
    return sweep.assign_coords(seed=("scene", [1, 2]))


def test_seeds_are_averaged_with_their_standard_error():
    """mean (1 + 1.1)/2 = 1.05 of seed 1's v, standard error std([1, 1.1]) / √2 = 0.05;
    one point named without its seed; one seed: no standard error at all (NaN)."""
    sweep = seeded_sweep()
    ens = common.ensemble(sweep)
    v1 = sweep["vx"].values[0]
    name = str(sweep["scene"].values[0]).rsplit("/", 1)[0]
    assert [str(s) for s in ens["scene"].values] == [name]
    ok = np.abs(v1) > 0
    assert ens["vx"].values[0][ok] == pytest.approx(1.05 * v1[ok], rel=1e-12)
    assert ens["vx_stderr"].values[0][ok] == pytest.approx(0.05 * np.abs(v1[ok]), rel=1e-9)
    assert int(ens["n_seeds"].values[0]) == 2 and float(ens["theta"].values[0]) == 28.0
    one = common.ensemble(sweep.isel(scene=[0]))
    assert np.isnan(one["vx_stderr"].values).all()


def test_profile_bands_only_with_several_seeds(tmp_path, monkeypatch):
    figs = kept(monkeypatch)
    sweep = seeded_sweep()
    registry.make_all(sweep, None, [], tmp_path, names=["fig05"], formats=("png",))
    bands = [c for c in figs["fig05"].axes[0].collections if isinstance(c, PolyCollection)]
    assert len(bands) == 1
    registry.make_all(sweep.isel(scene=[0]), None, [], tmp_path, names=["fig05"],
                     formats=("png",))
    assert not [c for ax in figs["fig05"].axes for c in ax.collections
                if isinstance(c, PolyCollection)]


def test_hstop_points_over_seeds_known_answer(tmp_path, monkeypatch):
    """h_stop 4 and 6 d at (24°, Γ = 0) from seeds 1 and 2: one point 5 ± 1 (std 1.414 over
    √2); a bound stays its own point; without seeds the cases are the points, no bars."""
    h = xr.Dataset({"h_stop_over_d": ("case", [4.0, 6.0, 2.0, 1.5]),
                    "kind": ("case", ["value", "value", "value", "upper_bound"])},
                   coords={"theta": ("case", [24.0, 24.0, 26.0, 28.0]),
                           "gamma": ("case", [0.0] * 4), "lambda_over_d": ("case", [3.0] * 4),
                           "seed": ("case", [1, 2, 1, 1])})
    p = gravity.hstop_points(h)
    assert list(p["h"]) == pytest.approx([5.0, 2.0, 1.5])
    assert p["err"][0] == pytest.approx(1.0, rel=1e-12) and np.isnan(p["err"][1:]).all()
    assert list(p["kind"]) == ["value", "value", "upper_bound"]
    flat = gravity.hstop_points(h.drop_vars("seed"))
    assert list(flat["h"]) == [4.0, 6.0, 2.0, 1.5] and np.isnan(flat["err"]).all()
    figs = kept(monkeypatch)
    registry.make_all(None, h, [], tmp_path, names=["fig03"], formats=("png",))
    bars = [c for c in figs["fig03"].axes[0].containers if c.has_yerr]
    assert len(bars) == 1
    seg = bars[0].lines[2][0].get_segments()[0]
    assert (seg[0][1], seg[1][1]) == pytest.approx((4.0, 6.0))


def test_fit_legends_print_the_standard_error_over_realizations(tmp_path, monkeypatch, full):
    """fits.nc's stderr (more than one realization) is the ± a fit's legend prints."""
    seen = texts_of(monkeypatch)
    sweep, hstop, fits = full
    fits = fits.copy()
    fits["stderr"] = xr.full_like(fits["value"], 0.05)
    fits["n_realizations"] = ("fit", np.full(fits.sizes["fit"], 3))
    registry.make_all(sweep, hstop, fits, tmp_path, names=["fig06"], formats=("png",))
    assert "Fig. 6: Γc = 0.280 ± 0.050" in seen["fig06"]
    one = fits.assign(n_realizations=("fit", np.ones(fits.sizes["fit"], int)),
                      stderr=xr.full_like(fits["value"], np.nan))
    registry.make_all(sweep, hstop, one, tmp_path, names=["fig06"], formats=("png",))
    assert "Fig. 6: Γc = 0.280 ± 0.001" in seen["fig06"]


def test_fig10_draws_the_stored_points(tmp_path, monkeypatch):
    """fig10 draws fits.nc's xi_point points, without any per-scene fit: ξ/d 13 and 15 at
    Γ = 2.13 (seeds 1, 2) give 14 ± 1, 6 and 8 at 4.26 give 7 ± 1; δ/(βd) likewise."""
    figs = kept(monkeypatch)
    pts = xi_contract([2.13, 2.13, 4.26, 4.26], [1, 2, 1, 2], [13, 15, 6, 8], [12, 14, 5, 7])
    vibration.fig10(None, None, pts, tmp_path, formats=("png",))
    ax = figs["fig10"].axes[0]
    got = {}
    for c in ax.containers:
        line, _, (bars,) = c.lines
        seg = bars.get_segments()
        got[(line.get_color(), round(float(line.get_xdata()[0]), 4))] = (
            float(line.get_ydata()[0]), (seg[0][1][1] - seg[0][0][1]) / 2)
    assert got == {("tab:blue", 2.13): pytest.approx((14.0, 1.0)),
                   ("tab:blue", 4.26): pytest.approx((7.0, 1.0)),
                   ("tab:red", round(2.13 * 1.02, 4)): pytest.approx((13.0, 1.0)),
                   ("tab:red", round(4.26 * 1.02, 4)): pytest.approx((6.0, 1.0))}
    one = xi_contract([2.13, 4.26], [1, 1], [13, 6], [12, 5])
    vibration.fig10(None, None, one, tmp_path, formats=("png",))
    assert all(not c.has_yerr for c in figs["fig10"].axes[0].containers)  # no NaN bars


# ------------------------------------------------------------------ figures a grid feeds
def _points(*rows):
    return [types.SimpleNamespace(name=f"s{k}", regime=r, theta=t, n_paper=n, gamma=g,
                                  lambda_over_d=dl) for k, (r, t, n, g, dl) in enumerate(rows)]


def _cases(*rows):
    return [types.SimpleNamespace(theta=t, gamma=g, lambda_over_d=dl) for t, g, dl in rows]


def test_figures_fed_by_the_grid_known_answers(full):
    sweep, hstop, fits = full
    assert registry.figures_fed_by(sweep, hstop, fits) == [f"fig{n:02d}" for n in range(3, 14)]
    # an h_stop-only study at one angle, Gamma = 0: no flow rule, no figure
    assert registry.figures_fed_by(*registry.grid_datasets([], _cases((24, 0.0, 3.0)))) == []
    # two angles: Fig. 3's points
    assert registry.figures_fed_by(*registry.grid_datasets(
        [], _cases((24, 0.0, 3.0), (26, 0.0, 3.0)))) == ["fig03"]
    # two Gammas at one angle are two points for Fig. 6's two parameters: not yet
    assert registry.figures_fed_by(*registry.grid_datasets(
        [], _cases((24, 0.0, 3.0), (24, 0.21, 3.0), (26, 0.0, 3.0)))) == ["fig03"]
    # three: Fig. 6 too
    assert registry.figures_fed_by(*registry.grid_datasets(
        [], _cases((24, 0.0, 3.0), (24, 0.21, 3.0), (24, 0.43, 3.0), (26, 0.0, 3.0)))) == [
        "fig03", "fig06"]
    # gravity scenes at d/lambda = 1/2 and no h_stop: Fig. 4 only (Fig. 5 wants 1/3)
    assert registry.figures_fed_by(*registry.grid_datasets(
        _points(("gravity", 24, 12500, 0.0, 2.0)))) == ["fig04"]
    # a vibrated scene at Gamma = 0 only (the vibration regime's reference)
    assert registry.figures_fed_by(*registry.grid_datasets(
        _points(("vibration", 20, 62500, 0.0, 3.0)))) == ["fig08", "fig09"]
    assert registry.figures_fed_by(None, None) == []


def test_figures_fed_by_a_grid_listed_once_per_seed():
    """Three seeds list every point and case three times: the same figures as one seed."""
    pts = _points(("gravity", 24, 12500, 0.0, 3.0), ("gravity", 24, 25000, 0.0, 3.0),
                  ("vibration", 20, 62500, 2.13, 3.0), ("vibration", 20, 62500, 4.26, 3.0))
    cases = _cases((24, 0.0, 3.0), (24, 0.21, 3.0), (24, 0.43, 3.0), (26, 0.0, 3.0))
    once = registry.figures_fed_by(*registry.grid_datasets(pts, cases))
    assert registry.figures_fed_by(*registry.grid_datasets(pts * 3, cases * 3)) == once
    assert "fig05" in once and "fig06" in once
