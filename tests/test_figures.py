"""granflow.present.figures: every figure renders to PNG for full, sparse and empty inputs; failed
fits say so, unsteady runs are labelled, missing data is announced."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from helpers import synthetic_hstop, synthetic_profiles, synthetic_sweep, texts_of

from granflow.analysis import sweep_fits as analysis
from granflow.present import figures
from granflow.reduce import collect


def test_full_inputs_render_every_figure(tmp_path, monkeypatch):
    seen = texts_of(monkeypatch)
    sweep = synthetic_sweep(unsteady=(0, 9))
    hstop = synthetic_hstop()
    paths = figures.make_all(sweep, hstop, analysis.analysis_dataset(sweep, hstop), tmp_path,
                             formats=("png",))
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
    figures.make_all(sweep, None, pairs, tmp_path, names=["fig03", "fig05", "fig11"],
                     formats=("png",))
    joined = {k: " ".join(v) for k, v in seen.items()}
    assert figures.NO_DATA in joined["fig03"]                 # no h_stop dataset
    assert "Eq. 9: fit failed (forced failure)" in joined["fig11"]
    assert "α =" not in joined["fig11"]
    assert "not steady" in joined["fig05"]


def test_empty_inputs_render_every_figure(tmp_path, monkeypatch):
    seen = texts_of(monkeypatch)
    paths = figures.make_all(None, None, analysis.analysis_dataset(None, None), tmp_path,
                             formats=("png",))
    assert len(paths) == 11
    for name, texts in seen.items():
        assert any(figures.NO_DATA in t or "no data" in t or "unavailable" in t
                   for t in texts), name


def test_unknown_figure_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown figure 'fig99'"):
        figures.make_all(None, None, [], tmp_path, names=["fig99"])


def test_fig10_gamma_axis_and_fig03_layout_readable(tmp_path, monkeypatch):
    """Readable in print: fig10's short log Gamma axis has tick labels; fig03's note
    sits in the title line, its legend has one column per Gamma."""
    figs = {}
    real = figures._save

    def keep(fig, outdir, name, formats=("png", "pdf")):
        fig.canvas.draw()
        figs[name] = {
            "x": [t.get_text() for t in fig.axes[0].get_xticklabels(minor=True)
                  + fig.axes[0].get_xticklabels() if t.get_text()],
            "title": fig.axes[0].get_title(loc="left"),
            "ncol": fig.axes[0].get_legend()._ncols if fig.axes[0].get_legend() else 0}
        return real(fig, outdir, name, formats)

    monkeypatch.setattr(figures, "_save", keep)
    monkeypatch.setitem(figures.RC, "savefig.dpi", 60)
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    figures.make_all(sweep, hstop, analysis.analysis_dataset(sweep, hstop), tmp_path,
                     names=["fig03", "fig10"], formats=("png",))
    assert {"2", "3", "5"} <= set(figs["fig10"]["x"]), figs["fig10"]["x"]
    assert figures.NO_EXPERIMENT in figs["fig03"]["title"]
    assert figs["fig03"]["ncol"] == 2


def test_every_figure_has_a_caption_and_the_report_renders_it(root, tmp_path):
    """Each figure's caption says what the paper's figure shows and what this run's shows;
    workflow/report/figure.rst is made from them and renders per figure."""
    import types

    import jinja2

    from granflow.present import report

    names = [f"fig{n:02d}" for n in range(2, 14)]
    for name in names:
        text = figures.caption(name)
        assert text.startswith("Paper: ") and " This run: " in text, name
    rst = (root / "workflow" / "report" / "figure.rst").read_text()
    assert rst == figures.caption_rst()  # regenerate: figures.caption_rst()
    env = jinja2.Environment()
    for name in names[1:]:
        out = env.from_string(rst).render(
            snakemake=types.SimpleNamespace(wildcards={"fig": name}))
        assert out.strip() == f"**{name}.** {figures.caption(name)}"
    png = tmp_path / "fig10.png"
    png.write_bytes(b"\x89PNG fake")
    fits = tmp_path / "fits.csv"
    fits.write_text("parameter,condition,value,std,n_points,paper_value,rel_deviation,status\n")
    page = report.one_page([png], fits, "t")
    assert "δ/(beta d)" in page or "delta/(beta d) (Eq. 12, red)" in page


def test_guide_line_stays_inside_the_data_known_answer():
    """σ ∝ γ̇² through the data's geometric mean (1e-3, 1) drawn only while inside the data's
    y range 1e-2 .. 1e2: x from 1e-4 to 1e-2 (not over the data's 6 decades of x)."""
    x, y = figures._guide_x([1e-6, 1.0], [1e-2, 1e2], 2.0, n=3)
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
    assert figures._touches(ax, box(0.05, 0.8, 0.3, 0.9))      # upper left: on the line
    assert not figures._touches(ax, box(0.7, 0.8, 0.95, 0.95))  # upper right: clear
    ax.plot([0.8], [0.9], "o", ms=4)                           # a point there
    assert figures._touches(ax, box(0.7, 0.8, 0.95, 0.95))
    assert not figures._touches(ax, box(0.05, 0.02, 0.2, 0.1))
    ax.text(0.1, 0.05, "note")
    assert figures._touches(ax, box(0.05, 0.02, 0.2, 0.1))
    plt.close(fig)


def test_law_legends_clear_of_the_data_and_guides_inside_it(tmp_path, monkeypatch):
    """Print check: fig04(d)'s Eq. 2 legend meets neither its line nor a point;
    fig07's and fig11's legends lie under their axes; the flow-curve guides of fig05(c) and
    fig09(b) stay within the data's y range."""
    seen: dict[str, dict] = {}
    real = figures._save

    def keep(fig, outdir, name, formats=("png", "pdf")):
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        info = {}
        if name == "fig04":
            ax = fig.axes[3]
            leg = ax.get_legend()
            info["clear"] = leg is not None and not figures._touches(
                ax, leg.get_window_extent(r))
            info["labels"] = [t.get_text() for t in leg.get_texts()] if leg else []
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
        return real(fig, outdir, name, formats)

    monkeypatch.setattr(figures, "_save", keep)
    monkeypatch.setitem(figures.RC, "savefig.dpi", 60)
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    figures.make_all(sweep, hstop, analysis.analysis_dataset(sweep, hstop), tmp_path,
                     names=["fig04", "fig05", "fig07", "fig09", "fig11"], formats=("png",))
    assert any(t.startswith("Eq. 2") for t in seen["fig04"]["labels"]), seen["fig04"]
    assert seen["fig04"]["clear"]
    assert seen["fig07"]["below"] and seen["fig11"]["below"]
    for name in ("fig05", "fig09"):
        (glo, ghi), (dlo, dhi) = seen[name]["guide"], seen[name]["data"]
        assert dlo * (1 - 1e-9) <= glo < ghi <= dhi * (1 + 1e-9), (name, seen[name])
