"""The law registry (granflow.analysis.laws): a law added with one registry entry appears in
the fits Dataset, in fits.csv, in the report's fit table and in a figure's legend; the paper's
laws take their names, parameters, units and legends from it."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from helpers import synthetic_hstop, synthetic_sweep, texts_of

from granflow.analysis import fit_store, laws
from granflow.analysis import fits as F
from granflow.analysis import sweep_fits as analysis
from granflow.analysis import vibration_fits
from granflow.present import report
from granflow.present.figures import registry

# Known answer, typed from the paper's Eq. 2: phi(theta) = 0.595 - 0.009 (theta - 20.92), which
# the synthetic gravity scenes follow (their bulk phi to 0.3 %, the bulk average of binned
# profiles); a straight line phi = b0 + b1 theta through them has
B1 = -0.009
B0 = 0.595 + 0.009 * 20.92


def _linear_phi(sweep, hstop, pairs):
    """The throwaway law's fit rule: phi_bulk of the gravity scenes against theta, a line."""
    name, params = laws.law("test_phi_line").name, laws.law("test_phi_line").params
    if sweep is None:
        return [("regime=gravity", F.failed(name, params, "no scene"))]
    grav = sweep["regime"].values == "gravity"
    x, y = sweep["theta"].values[grav], sweep["phi_bulk"].values[grav]
    (b1, b0), cov = np.polyfit(x, y, 1, cov="unscaled")
    fit = F.FitResult(name=name, params={"phi_slope_per_deg": b1, "phi_at_zero_deg": b0},
                      stds={"phi_slope_per_deg": float(np.sqrt(cov[0, 0])),
                            "phi_at_zero_deg": float(np.sqrt(cov[1, 1]))},
                      converged=True, n_points=int(x.size), r2=1.0)
    return [(analysis.Condition(regime="gravity"), fit)]


THROWAWAY = laws.Law(
    "test_phi_line", "Test law", "Test law: phi_bulk linear in theta",
    "bulk phi of the gravity scenes against theta, a straight line",
    (laws.Parameter("phi_slope_per_deg", "1/degree", "per degree", "b1", 5),
     laws.Parameter("phi_at_zero_deg", "1", "volume fraction", "b0", 4)),
    "every gravity scene", figure="law_test_phi",
    model=lambda x, phi_slope_per_deg, phi_at_zero_deg: phi_at_zero_deg + phi_slope_per_deg * x,
    x_range=(20.0, 30.0), analyse=_linear_phi)


@pytest.fixture
def registered():
    laws.register(THROWAWAY)
    try:
        yield THROWAWAY
    finally:
        laws.unregister(THROWAWAY.key)
    assert THROWAWAY.key not in laws.LAWS and "phi_slope_per_deg" not in laws.PARAMETERS


def test_a_registered_law_reaches_dataset_csv_report_and_figure(registered, tmp_path,
                                                                monkeypatch):
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    ds = analysis.analysis_dataset(sweep, hstop)
    # the fits Dataset: its law coordinate, its parameters with the registry's units
    line = fit_store.select_fits(ds, "test_phi_line")
    assert line.sizes["fit"] == 1
    b1 = float(line["value"].sel(parameter="phi_slope_per_deg")[0])
    b0 = float(line["value"].sel(parameter="phi_at_zero_deg")[0])
    assert b1 == pytest.approx(B1, rel=0.01) and b0 == pytest.approx(B0, rel=0.003)
    assert str(ds["units"].sel(parameter="phi_slope_per_deg").values) == "1/degree"
    # fits.csv, written from that Dataset
    csv_path = tmp_path / "fits.csv"
    fit_store.write_fits(ds, str(csv_path), str(tmp_path / "fits.nc"))
    rows = {r["parameter"]: r for r in csv.DictReader(open(csv_path))}
    assert float(rows["phi_slope_per_deg"]["value"]) == b1
    assert rows["phi_at_zero_deg"]["condition"] == "regime=gravity"
    assert rows["phi_at_zero_deg"]["status"] == "ok"
    # the report's fit table (made from fits.csv)
    page = report.fits_page(csv_path)
    assert "phi_slope_per_deg" in page and "phi_at_zero_deg" in page
    # a figure of its own, with the registry's legend
    seen = texts_of(monkeypatch)
    assert registry.figures_of_laws() == {"law_test_phi": "test_phi_line"}
    paths = registry.make_all(sweep, hstop, ds, tmp_path, names=["law_test_phi"],
                             formats=("png",))
    assert [p.name for p in paths] == ["law_test_phi.png"]
    legend = " ".join(seen["law_test_phi"])
    assert f"Test law: b1 = {b1:.5f}" in legend and f"b0 = {b0:.4f}" in legend


def test_the_throwaway_law_changes_no_other_fit(registered):
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    with_law = fit_store.table_rows_of(analysis.analysis_dataset(sweep, hstop))
    laws.unregister(registered.key)
    without = fit_store.table_rows_of(analysis.analysis_dataset(sweep, hstop))
    laws.register(registered)
    assert [r for r in with_law if not r["parameter"].startswith("phi_")
            or r["parameter"] == "phi_bulk"] == without


def test_paper_laws_come_from_the_registry():
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    pairs = analysis.analyse(sweep, hstop)
    # the parameters of the paper's laws, in the order of their equations (fits.csv's order)
    typed = {"eq1": ["theta1_deg", "theta2_deg", "L"], "eq2": ["c3D"],
             "eq7": ["vs_over_sqrt_gd", "xi_over_d"], "eq9": ["alpha", "beta"],
             "eq10": ["T0_over_Tmax", "ell_over_d"], "eq12": ["gamma_vy", "kappa", "delta_over_d"],
             "gamma_c": ["h0_over_d", "Gamma_c"]}
    seen = {f.extra["key"]: list(f.params) for _, f in pairs}
    assert {k: seen.get(k) for k in typed} == typed
    assert set(seen) == set(laws.paper_law_keys())
    # a failed fit is named and shaped by the registry too
    bad = F.fit_flow_rule([22.0], [5.0])
    assert bad.name == laws.law("eq1").name and list(bad.params) == laws.law("eq1").params
    # paper values of a law are those of paper_values
    assert {pv.value for pv in laws.law("eq12").paper_values()} == {0.112, 0.115}


def test_legend_and_units_of_the_registry():
    fit = F.FitResult("Eq. 9", {"alpha": 1.3312, "beta": 0.6667},
                      {"alpha": 0.012, "beta": 0.0031}, True)
    assert laws.law("eq9").legend(fit, tag="T") == "Eq. 9, T: α = 1.33 ± 0.01, β = 0.667 ± 0.003"
    f12 = F.FitResult("Eq. 12", {"gamma_vy": 0.1151, "kappa": 0.1119, "delta_over_d": 8.9},
                      {"gamma_vy": 0.001, "kappa": 0.001, "delta_over_d": 0.1}, True)
    assert laws.law("eq12").legend(f12) == "±0.115 exp(−0.112 z/d)"
    assert laws.parameter_units("theta1_deg") == ("degree", "angle")
    assert laws.parameter_units("c3D")[0] == "1/degree"
    assert laws.parameter_units("theta_c_deg") == ("degree", "angle")   # derived: by its name


def test_eq10_fits_use_the_registry_s_bulk_bins():
    """Each vibrated scene's Eq. 10 fit (both temperatures) uses exactly the bins from the
    registry's bed margin above the bed to its surface margin under the free surface, the
    band Eq. 9 is declared with too."""
    sweep = synthetic_sweep()
    # "except close to the boundaries": 1 d above the bed, 2 d under the free surface
    bed, top = 1.0, 2.0
    assert laws.law("eq10").z_margins_d == laws.law("eq9").z_margins_d == (bed, top)
    z, scenes = sweep["z_over_d"].values, list(sweep["scene"].values)
    fits10 = analysis.select(analysis.analyse(sweep, None), "eq10")
    assert len(fits10) == 2 * 9
    for _, fit in fits10:
        i, H = scenes.index(fit.extra["scene"]), fit.extra["H_over_d"]
        T = sweep[dict(vibration_fits.TEMPERATURES)[fit.extra["temperature"]]].values[i]
        assert fit.converged and fit.extra["z_window"] == [bed, H - top]
        assert fit.n_points == np.sum((z >= bed) & (z <= H - top) & np.isfinite(T)) > 10


def test_registry_refusals():
    with pytest.raises(ValueError, match="already registered"):
        laws.register(laws.law("eq1"))
    with pytest.raises(ValueError, match="not in laws.PARAMETERS"):
        laws.Law("x", "Eq. 0", "x", "x", ("no_such_parameter",))
    with pytest.raises(ValueError, match="one of the paper's"):
        laws.unregister("eq1")
    with pytest.raises(KeyError, match="no law 'nope'"):
        laws.law("nope")
