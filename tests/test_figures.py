"""granflow.present.figures: every figure renders to PNG for full, sparse and empty inputs; failed
fits say so, unsteady runs are labelled, missing data is announced."""

from __future__ import annotations

import dataclasses

import matplotlib.text
import pytest
from test_collect import synthetic_hstop, synthetic_profiles, synthetic_sweep

from granflow.analysis import sweep_fits as analysis
from granflow.present import figures
from granflow.reduce import collect


def texts_of(monkeypatch) -> dict[str, list[str]]:
    """Capture every text drawn on each figure before it is saved (at a test resolution)."""
    monkeypatch.setitem(figures.RC, "savefig.dpi", 60)
    seen: dict[str, list[str]] = {}
    real = figures._save

    def spy(fig, outdir, name, formats=("png", "pdf")):
        seen[name] = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
        return real(fig, outdir, name, formats)

    monkeypatch.setattr(figures, "_save", spy)
    return seen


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
