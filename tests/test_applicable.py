"""Laws a study's grid cannot feed are "not applicable to this grid", not failures: the
smoke preset's grid and the README's own sweep, with synthetic datasets on those grids (no
simulation). Said once in fits.csv's statuses, the end-of-run summary and the report; the
figures the grid does not feed are not planned, and the report says why once."""

from __future__ import annotations

import csv
import html
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from helpers import PAPER_NV, ROOT, eq1_h_stop, synthetic_hstop, synthetic_profiles, synthetic_sweep
from test_own_sweep import recipe

from granflow.analysis import applicable, fit_store
from granflow.analysis import sweep_fits as analysis
from granflow.model import config as gconfig
from granflow.model import sweep
from granflow.present import report
from granflow.present.figures import registry
from granflow.reduce import collect


def grid_sweep(points, steady: bool = True) -> xr.Dataset:
    """A sweep whose scenes are the grid's points, their fields the paper's laws (every
    scene not steady with ``steady=False``, as in a smoke run)."""
    dss, meta = [], {}
    for k, p in enumerate(points):
        vib = p.regime == "vibration"
        ds = synthetic_profiles(p.theta, p.n_paper, p.gamma, p.lambda_over_d,
                                kind="exponential" if vib and p.gamma > 0 else "bagnold",
                                steady=steady, seed=k)
        dss.append(ds)
        meta[ds.attrs["scene_name"]] = {"regime": p.regime, "row": p.row,
                                        "n_paper": p.n_paper}
    return collect.collect(dss, points=meta)


def grid_hstop(cases) -> xr.Dataset | None:
    """An h_stop dataset on the grid's cases (Eq. 1 at the paper's Γ = 0 parameters)."""
    if not cases:
        return None
    th = np.array([c.theta for c in cases], float)
    h = np.asarray(eq1_h_stop(th, *PAPER_NV), float)
    return xr.Dataset(
        {"h_stop_over_d": ("case", h, {"units": "1"}),
         "half_width_over_d": ("case", np.full(h.size, 0.25), {"units": "1"}),
         "kind": ("case", np.array(["value"] * h.size))},
        coords={"theta": ("case", th, {"units": "degree"}),
                "gamma": ("case", np.array([c.gamma for c in cases], float)),
                "lambda_over_d": ("case", np.array([c.lambda_over_d for c in cases], float))})


def study(tmp_path: Path, yaml_text: str, name: str):
    """The fits.csv (and the grid) of a study run on synthetic datasets of its own grid."""
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml_text)
    cfg = gconfig.load(path)
    points, cases = sweep.points(cfg), sweep.hstop_cases(cfg)
    results = tmp_path / "results" / f"study~{name}"
    (results / "tables").mkdir(parents=True)
    ds = analysis.analysis_dataset(grid_sweep(points), grid_hstop(cases),
                                   hstop_file=f"{results}/hstop/hstop.nc")
    fit_store.write_fits(ds, str(results / "tables" / "fits.csv"),
                         str(tmp_path / f"{name}-fits.nc"))
    return results, points, cases


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    return study(tmp_path_factory.mktemp("smoke"), "fidelity: smoke\nstudy: smoke\n", "smoke")


@pytest.fixture(scope="module")
def own(tmp_path_factory):
    yaml_text, _ = recipe(ROOT)
    return study(tmp_path_factory.mktemp("own"), yaml_text, "mine")


def records(results: Path) -> list[dict[str, str]]:
    with open(results / "tables" / "fits.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("which, laws_na", [
    ("smoke", {"eq1", "eq1_censored", "eq2", "eq5", "eq6_surface", "eq6_ratio", "eq6_beta",
               "eq6_direct", "gamma_c", "phi_bulk", "xi_power", "xi_power_slip",
               "delta_power"}),
    ("own", {"eq1", "eq2", "eq5", "eq6_surface", "eq6_ratio", "eq6_beta", "eq6_direct",
             "gamma_c", "phi_bulk", "eq9", "xi_power", "xi_power_slip", "delta_power"}),
])
def test_laws_the_grid_cannot_feed_are_not_applicable_not_failed(request, which, laws_na):
    results, _, _ = request.getfixturevalue(which)
    recs = records(results)
    na = {r["law"] for r in recs if applicable.is_not_applicable(r["status"])}
    assert na == laws_na
    # the laws the grid does feed fit the synthetic data: no failure at all
    assert not [r for r in recs if r["status"].startswith("failed")], which
    assert all(r["verdict"] == "not applicable" for r in recs
               if applicable.is_not_applicable(r["status"]))


def test_own_sweep_messages_name_the_study_files(own):
    results, _, cases = own
    assert cases == []
    eq1 = [r for r in records(results) if r["law"] == "eq1"]
    assert eq1 and all(f"{results}/hstop/hstop.nc" in r["status"] for r in eq1)
    assert not [r for r in records(results) if "results/hstop/hstop.nc" in r["status"]
                and "study~" not in r["status"]]
    vib = [r for r in records(results) if r["law"] == "eq9"]
    assert vib and all("no vibrated scene" in r["status"] for r in vib)


@pytest.mark.parametrize("which", ["smoke", "own"])
def test_said_once_in_the_summary_and_the_report(request, tmp_path, which):
    results, points, cases = request.getfixturevalue(which)
    problems = report.run_problems(results, tmp_path / "logs", [], [])
    text = report.summary_text(problems)
    assert "0 failed fits" in text.splitlines()[0]
    assert text.count(applicable.NOT_APPLICABLE) == 1
    assert f"(see {results}/tables/fits.csv)" in text
    fed = registry.figures_fed_by(*registry.grid_datasets(points, cases))
    not_drawn = [f for f in registry.FIGURES if f not in fed]
    page = report.one_page([], results / "tables" / "fits.csv", "t", problems=problems,
                           not_drawn=not_drawn)
    assert page.count(applicable.NOT_APPLICABLE) == 1
    assert "What went wrong" not in page
    assert page.count("Not drawn, the study") == 1
    for name in not_drawn:
        assert html.escape(f"{name} (needs {registry.NEEDS[name]})") in page
    fits_page = report.fits_page(results / "tables" / "fits.csv")
    assert fits_page.count(applicable.NOT_APPLICABLE) == 1


def test_figures_without_data_are_not_planned(smoke, own):
    _, points, cases = smoke
    # one chain at one angle (no Eq. 1), one gravity scene, one vibrated Γ
    assert registry.figures_fed_by(*registry.grid_datasets(points, cases)) == [
        "fig04", "fig05", "fig08", "fig09", "fig11", "fig12", "fig13"]
    _, points, cases = own
    assert registry.figures_fed_by(*registry.grid_datasets(points, cases)) == [
        "fig04", "fig05"]


def test_a_failure_is_what_the_grid_should_have_made():
    """The full synthetic grid feeds every law: Eq. 1 whose chains came out NaN is failed,
    and θc's laws with it, not "not applicable"."""
    hstop = synthetic_hstop()
    hstop["h_stop_over_d"] = hstop["h_stop_over_d"].where(hstop["gamma"] != 0)
    pairs = analysis.analyse(synthetic_sweep(), hstop)
    eq1 = [f for _, f in analysis.select(pairs, "eq1", gamma=0.0)]
    assert eq1 and not eq1[0].converged and not applicable.is_not_applicable(eq1[0].message)
    c3d = analysis.select(pairs, "eq2")[0][1]
    assert not c3d.converged and c3d.message.startswith("θc unavailable")
    # the Γc cases' single-angle Eq. 1 groups are the grid's, whatever the data
    lim = [f for _, f in analysis.select(pairs, "eq1", gamma=0.021)]
    assert lim and applicable.is_not_applicable(lim[0].message)


def test_the_summary_names_the_studys_own_headline(own):
    """The end-of-run summary's headline lines name the study's page, not the
    reproduction's results/report/headline.md."""
    results, _, _ = own
    first = report.headline_summary(results / "tables" / "fits.csv").splitlines()[0]
    assert first == f"granflow headline ({results}/report/headline.md):"
