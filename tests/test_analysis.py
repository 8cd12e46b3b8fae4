"""granflow.analysis.sweep_fits: the paper's parameters recovered from synthetic data built from its laws;
failed fits never show a number; fits.csv / fits.nc round trip."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from helpers import (
    ALPHA,
    BETA,
    C3D,
    C_SURFACE,
    GAMMA_C,
    INCOHERENT_FRACTION,
    PAPER_NV,
    PAPER_V21,
    XI_A,
    synthetic_hstop,
    synthetic_sweep,
)

from granflow.analysis import fit_store
from granflow.analysis import laws
from granflow.analysis import sweep_fits as analysis
from granflow.analysis import vibration_fits


@pytest.fixture(scope="module")
def pairs():
    return analysis.analyse(synthetic_sweep(unsteady=(0, 9)), synthetic_hstop())


def one(pairs, key, **match):
    got = analysis.select(pairs, key, **match)
    assert len(got) == 1, (key, match, [c for c, _ in got])
    return got[0]


def test_flow_rule_and_theta_c(pairs):
    cond, f = one(pairs, "eq1", gamma=0.0, height="measured")
    assert cond == "gamma=0, lambda_over_d=3" and f.converged
    for p, v in zip(("theta1_deg", "theta2_deg", "L"), PAPER_NV):
        assert f.value(p) == pytest.approx(v, rel=0.02)
    _, f21 = one(pairs, "eq1", gamma=0.21, height="measured")
    assert f21.value("theta1_deg") == pytest.approx(PAPER_V21[0], abs=0.2)
    assert f21.extra["n_bounds_excluded"] == 1      # the lower bound at 22 deg


def test_flow_rule_on_the_n_based_height_recovers_its_own_law():
    """Eq. 1 on both heights of one dataset whose N-based h_stop follows the paper's law
    and whose measured one lies 0.8 d lower: the N fit (condition height=N) gives the
    paper's numbers, the measured fit does not, and only the measured one gives theta_c."""
    hs = synthetic_hstop()
    law = hs["h_stop_over_d"].copy()
    hs["h_stop_nominal_over_d"] = law
    hs["h_stop_over_d"] = law - 0.8
    (cond, f_n), = [p for p in analysis.flow_rule_fits(hs, height="N")
                    if p[1].extra["key"] == "eq1" and p[1].extra["gamma"] == 0.0]
    assert cond == "height=N, gamma=0, lambda_over_d=3" and f_n.converged
    for p, v in zip(("theta1_deg", "theta2_deg", "L"), PAPER_NV):
        assert f_n.value(p) == pytest.approx(v, rel=0.02)
    measured = analysis.flow_rule_fits(hs)
    (_, f_m), = [p for p in measured
                 if p[1].extra["key"] == "eq1" and p[1].extra["gamma"] == 0.0]
    assert abs(f_m.value("theta2_deg") - PAPER_NV[1]) > 1.0  # the offset moves theta2
    assert analysis.theta_c_fit(measured + analysis.flow_rule_fits(hs, height="N")) is f_m


@pytest.mark.parametrize("drop", [True, False])
def test_without_n_based_heights_the_n_based_fit_fails_saying_why(drop):
    hs = synthetic_hstop()
    hs = (hs.drop_vars(["h_stop_nominal_over_d", "half_width_nominal_over_d"]) if drop else
          hs.assign(h_stop_nominal_over_d=hs["h_stop_nominal_over_d"] * np.nan))
    got = {c: f for c, f in analysis.flow_rule_fits(hs, height="N")
           if f.extra["key"] == "eq1"}
    f = got["height=N, gamma=0, lambda_over_d=3"]  # 8 angles: the grid feeds it, the data not
    assert not f.converged
    assert "no N-based h_stop" in f.message and "step_down" in f.message
    # one angle at Gamma = 0.021: not applicable to the grid, whatever the data
    assert got["height=N, gamma=0.021, lambda_over_d=3"].message.startswith(laws.GRID_LIMITED)


def test_gravity_regime_laws(pairs):
    _, f2 = one(pairs, "eq2")
    assert f2.value("c3D") == pytest.approx(C3D, rel=0.05)
    assert f2.extra["n_excluded_unsteady"] == 1
    # the synthetic scenes follow Eq. 6 as written, on h / (h_stop_NV d/lambda)
    cond, fs = one(pairs, "eq6_surface", hstop_eff="nv_x_d_over_lambda")
    assert cond == "regime=gravity, hstop_eff=nv_x_d_over_lambda"
    assert fs.value("c_surface") == pytest.approx(C_SURFACE, rel=0.03)
    assert fs.extra["excluded_unsteady"] == ["theta~21/N~112500/gamma~0/dl~0.333"]
    # h = 5d at 24 deg lies below h_stop_NV(24) = 7.1d: left out of Eqs. 5-6
    assert fs.extra["excluded_h_below_h_stop"] == ["theta~24/N~12500/gamma~0/dl~0.333"]
    _, fr = one(pairs, "eq6_ratio")
    assert fr.value("v_over_vs") == pytest.approx(0.6, abs=0.05)   # Bagnold: 3/5
    _, fb = one(pairs, "eq6_beta", hstop_eff="nv_x_d_over_lambda")
    assert fb.value("beta_tilde") == pytest.approx(fs.value("c_surface")
                                                   * fr.value("v_over_vs"))
    # the same flows on h / h_stop_NV: a c three times larger, roughly (the -1 offset)
    _, fs_nv = one(pairs, "eq6_surface", hstop_eff="nv")
    assert 2.0 < fs_nv.value("c_surface") / fs.value("c_surface") < 4.5
    cond, fg = one(pairs, "gamma_c")
    assert cond == "theta/theta_c=1.05"
    assert fg.value("Gamma_c") == pytest.approx(GAMMA_C, rel=0.05)
    assert fg.extra["theta_deg"] == 22.0


def test_bagnold_beats_linear_and_both_r2_reported(pairs):
    rows = analysis.select(pairs, "eq4_r2")
    steady = [(c, f) for c, f in rows if f.converged]
    assert len(steady) == 8
    for cond, f in steady:
        assert f.value("r2_bagnold") > f.value("r2_linear"), cond
        assert f.extra["better"] == "bagnold"


def test_vibration_regime_laws(pairs):
    cond, f9 = one(pairs, "eq9", temperature="total")
    assert cond == "theta=20, T=total"
    assert f9.value("alpha") == pytest.approx(ALPHA, rel=0.03)
    assert f9.value("beta") == pytest.approx(BETA, rel=0.02)
    # T_incoherent = 0.8 T: same beta, alpha / 0.8^beta
    _, f9i = one(pairs, "eq9", temperature="incoherent")
    assert f9i.value("beta") == pytest.approx(BETA, rel=0.02)
    assert f9i.value("alpha") == pytest.approx(ALPHA / INCOHERENT_FRACTION ** BETA, rel=0.03)
    _, fx = one(pairs, "xi_power")
    assert fx.value("xi_exponent") == pytest.approx(-1.0, abs=0.03)
    assert fx.value("xi_prefactor") == pytest.approx(XI_A, rel=0.05)
    assert fx.extra["n_paper_left_out"] == [37500]
    _, fd = one(pairs, "delta_power", temperature="total")
    assert fd.value("xi_exponent") == pytest.approx(-1.0, abs=0.03)
    cond, f12 = one(pairs, "eq12", scene="theta~20/N~62500/gamma~2.13/dl~0.333")
    assert cond == "theta=20, N=62500, gamma=2.13, lambda_over_d=3"
    assert f12.value("kappa") == pytest.approx(BETA**-1 * 2.13 / XI_A, rel=0.03)
    for cond, f7 in analysis.select(pairs, "eq7"):
        if f7.converged:
            g = cond.items_["gamma"]            # conditions carry their numbers
            assert f7.value("xi_over_d") == pytest.approx(XI_A / g, rel=0.05)
    for _, f10 in analysis.select(pairs, "eq10"):
        if f10.converged:
            assert f10.value("ell_over_d") > 0
    # Eq. 7 with slip: the synthetic profiles have none, so the same xi
    for cond, f7s in analysis.select(pairs, "eq7_slip"):
        if f7s.converged:
            g = cond.items_["gamma"]
            assert f7s.value("xi_slip_over_d") == pytest.approx(XI_A / g, rel=0.1)
    _, fxs = one(pairs, "xi_power_slip")
    assert fxs.value("xi_exponent") == pytest.approx(-1.0, abs=0.1)


def test_unsteady_scene_excluded_and_never_numbered(pairs):
    name = "theta~20/N~37500/gamma~2.13/dl~0.333"        # index 9: not steady
    for key, match in (("eq7", {}), ("eq10", {"temperature": "total"}), ("eq12", {})):
        cond, f = one(pairs, key, scene=name, **match)
        assert not f.converged and "not steady" in f.message and "unsteady" in cond
        assert all(math.isnan(v) for v in f.params.values())
    _, f9 = one(pairs, "eq9", temperature="total")
    assert f9.extra["n_excluded_unsteady"] == 1


def test_include_unsteady_flags_instead():
    pairs = analysis.analyse(synthetic_sweep(unsteady=(9,)), synthetic_hstop(),
                             include_unsteady=True)
    cond, f = one(pairs, "eq7", scene="theta~20/N~37500/gamma~2.13/dl~0.333")
    assert f.converged and cond.endswith("unsteady")
    assert one(pairs, "eq9", temperature="total")[1].extra["n_unsteady_included"] == 1


def test_without_hstop_dependent_fits_are_not_applicable_without_paper_fallback(tmp_path):
    """A grid without h_stop chains cannot feed Eq. 1 nor the laws that need θc or
    h_stop_NV: not applicable to this grid (not failed), with no value and no fallback."""
    pairs = analysis.analyse(synthetic_sweep(), None)
    for key in ("eq1", "eq2", "eq5", "eq6_surface", "gamma_c"):
        for _, f in analysis.select(pairs, key):
            assert not f.converged, key
            assert all(math.isnan(v) for v in f.params.values())
    assert one(pairs, "eq9", temperature="total")[1].converged  # the rest still fits
    csv_path, nc_path = tmp_path / "fits.csv", tmp_path / "fits.nc"
    fit_store.write_fits(pairs, str(csv_path), str(nc_path))
    rows = list(csv.DictReader(open(csv_path)))
    for r in rows:
        if r["status"] != "ok":
            assert r["value"] == "" and r["std"] == "" and r["rel_deviation"] == ""
    c3d = [r for r in rows if r["parameter"] == "c3D"][0]
    assert c3d["status"].startswith("not applicable to this grid: θc needs the Γ = 0 flow")
    assert c3d["verdict"] == "not applicable"
    assert c3d["paper_value"] == "0.009"
    na = {r["law"] for r in rows if r["status"].startswith("not applicable to this grid: ")}
    assert na == {"eq1", "eq2", "eq5", "eq6_ratio", "eq6_surface", "eq6_beta", "eq6_direct",
                  "gamma_c"}
    assert not [r for r in rows if r["status"].startswith("failed: ") and r["law"] in na]


def test_empty_sweep_gives_failed_fits_only():
    pairs = analysis.analyse(None, None)
    assert pairs and not any(f.converged for _, f in pairs)


def test_fits_nc_round_trip(pairs, tmp_path):
    fit_store.write_fits(pairs, str(tmp_path / "f.csv"), str(tmp_path / "f.nc"))
    ds = fit_store.load_fits(str(tmp_path / "f.nc"))
    back = fit_store.fit_pairs(ds)
    assert len(back) == len(pairs) == ds.sizes["fit"]
    for (c1, f1), (c2, f2) in zip(pairs, back):
        assert c1 == c2 and c1.items_ == c2.items_
        assert f1.converged == f2.converged and f1.extra["key"] == f2.extra["key"]
        assert list(f1.params) == list(f2.params)
        for p, v in f1.params.items():
            if f1.converged and np.isfinite(v):
                assert f2.params[p] == pytest.approx(v)
            else:
                assert math.isnan(f2.params[p])
    for v in ("rel_deviation", "r2", "n_points"):
        assert ds[v].attrs["units"] == "1"
    units = dict(zip(ds["parameter"].values.astype(str), ds["units"].values.astype(str)))
    assert units["theta1_deg"] == "degree" and units["kappa"] == "1"  # degrees are not 1
    assert units["c3D"] == "1/degree"
    for v in ("value", "std", "paper_value"):  # units per parameter: no one units attribute
        assert "units" not in ds[v].attrs and "units per parameter" in ds[v].attrs["comment"]
    # conditions are numeric coordinates: select Eq. 12 at N = 62500, Gamma = 2.13
    k = fit_store.select_fits(ds, "eq12", n_paper=62500, gamma=2.13)
    assert k.sizes["fit"] == 1 and float(k["theta"][0]) == 20.0
    assert float(k["paper_value"].sel(parameter="kappa")[0]) == 0.112
    f9 = ds.where((ds["law"] == "eq9") & (ds["temperature"] == "total"), drop=True)
    assert float(f9["value"].sel(parameter="beta")[0]) == pytest.approx(BETA, rel=0.02)
    # fits.csv is made from the Dataset: its rows, the same as the pairs' rows
    from granflow.analysis.fit_table import table_rows
    assert fit_store.table_rows_of(ds) == table_rows(pairs)


def test_figures_read_the_stored_froude_table_and_theta_c():
    sweep, hstop = synthetic_sweep(unsteady=(0, 9)), synthetic_hstop()
    ds = analysis.analysis_dataset(sweep, hstop)
    nv = fit_store.theta_c_of(ds)
    assert nv.converged and nv.value("theta1_deg") == pytest.approx(PAPER_NV[0], rel=0.02)
    ft = fit_store.froude_of(ds)
    grav = [str(s) for s, r in zip(sweep["scene"].values, sweep["regime"].values)
            if r == "gravity"]
    assert list(ft["scene"].values.astype(str)) == grav
    # the stored h_stop_NV is Eq. 1 with the stored theta_c fit, typed here from the paper
    t = np.tan(np.radians(ft["theta"].values))
    t1, t2 = (np.tan(np.radians(nv.value(p))) for p in ("theta1_deg", "theta2_deg"))
    with np.errstate(all="ignore"):
        want = np.where(t > t1, nv.value("L") * np.log((t2 - t1) / (t - t1)), np.nan)
    np.testing.assert_allclose(ft["h_stop_nv_over_d"].values, want, rtol=1e-12)


def test_eq9_bins_that_do_not_line_up_are_an_error():
    sweep = synthetic_sweep()
    i = [k for k in range(sweep.sizes["scene"]) if str(sweep["regime"].values[k]) == "vibration"
         and float(sweep["gamma"].values[k]) > 0][0]
    name = str(sweep["scene"].values[i])
    z, T, s = vibration_fits.bulk_pairs(sweep, name)
    h = float(sweep["h_over_d"].values[i])
    assert z.min() >= 1.0 and z.max() <= h - 2.0 and z.size == T.size == s.size
    zz = sweep["z_over_d"].values
    j = int(np.flatnonzero((zz > 3) & (zz < 4))[0])
    sr = sweep["shear_rate"].values.copy()
    sr[i, j] = np.nan
    sweep["shear_rate"] = (sweep["shear_rate"].dims, sr)
    with pytest.raises(vibration_fits.BinMismatchError, match="do not line up"):
        vibration_fits.bulk_pairs(sweep, name)
    pairs = analysis.analyse(sweep, synthetic_hstop())
    _, f9 = one(pairs, "eq9", temperature="total")
    assert not f9.converged and "do not line up" in f9.message
    assert str(sweep["scene"].values[i]) in f9.message


def test_froude_fits_leave_out_stopped_and_thin_piles():
    sweep = synthetic_sweep()
    g = [k for k in range(sweep.sizes["scene"]) if str(sweep["regime"].values[k]) == "gravity"]
    k = g[-1]                       # 28 deg, thick: make it a stopped pile
    vx = sweep["vx"].values.copy()
    vx[k] *= 1e-4
    sweep["vx"] = (sweep["vx"].dims, vx)
    vm = sweep["v_mean"].values.copy()
    vm[k] *= 1e-4
    sweep["v_mean"] = ("scene", vm)
    pairs = analysis.analyse(sweep, synthetic_hstop())
    _, fs = one(pairs, "eq6_surface", hstop_eff="nv_x_d_over_lambda")
    assert fs.extra["excluded_not_flowing"] == [str(sweep["scene"].values[k])]
    assert fs.value("c_surface") == pytest.approx(C_SURFACE, rel=0.03)


def test_froude_fits_leave_out_angles_beyond_theta2(pairs):
    """A Γ = 0 flow rule whose θ2 lies below a scene's θ gives h_stop_NV <= 0 there: those
    scenes are left out of the Froude fits (and counted), never fitted with h/h_stop < 0."""
    import dataclasses

    sweep = synthetic_sweep()
    _, nv = one(pairs, "eq1", gamma=0.0, height="measured")
    low = dataclasses.replace(nv, params={**nv.params, "theta2_deg": 27.0})
    ft = analysis.froude_table(sweep, low)
    at28 = [str(s) for s, t in zip(ft["scene"].values, ft["theta"].values) if t == 28]
    assert at28 and all(ft["h_stop_nv_over_d"].sel(scene=at28).values <= 0)
    _, eq5 = analysis._froude_fits(sweep, low, False)[0]    # Eq. 5 comes first
    assert eq5.name.startswith("Eq. 5")
    assert eq5.extra["n_excluded_theta_above_theta2"] == len(at28)
    assert sorted(eq5.extra["excluded_theta_above_theta2"]) == sorted(at28)
    assert eq5.n_points <= len(ft["scene"]) - len(at28)


def test_beta_tilde_paper_value_beside_the_named_definition_only(pairs, tmp_path):
    fit_store.write_fits(pairs, str(tmp_path / "f.csv"), str(tmp_path / "f.nc"))
    rows = list(csv.DictReader(open(tmp_path / "f.csv")))
    bt = {r["condition"]: r for r in rows if r["parameter"] == "beta_tilde"}
    assert bt["regime=gravity, hstop_eff=nv"]["paper_value"] == "0.108"
    assert bt["regime=gravity, hstop_eff=nv_x_d_over_lambda"]["paper_value"] == ""
    assert bt["regime=gravity, hstop_eff=nv_x_d_over_lambda"]["value"] != ""
