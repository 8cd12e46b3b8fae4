"""Realizations (seeds): per-seed fits combined into mean ± standard error over realizations
(granflow.analysis.fit_store.combine_realizations, sweep_fits.analysis_dataset)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
import xarray as xr
from helpers import PAPER_NV, synthetic_hstop, synthetic_sweep

from granflow.analysis import fit_store, laws
from granflow.analysis import sweep_fits as analysis
from granflow.analysis.fitting import FitResult, failed
from granflow.core.paper_values import Condition


def _fit(value: float, std: float) -> FitResult:
    return FitResult("Eq. 2 packing fraction", {"c3D": value}, {"c3D": std}, True,
                     n_points=5, r2=0.9, extra={"key": "eq2"})


def test_draws_of_known_spread_give_mean_and_standard_error():
    mu, sigma, n = 0.009, 0.002, 400
    draws = np.random.default_rng(7).normal(mu, sigma, n)
    cond = Condition(regime="gravity", lambda_over_d=3.0)
    per_seed = {s: [(cond, _fit(v, 1e-4 * (1 + s % 3)))] for s, v in enumerate(draws)}
    pairs, real = fit_store.combine_realizations(per_seed)
    ds = fit_store.fits_dataset(pairs, realizations=real)
    row = ds.isel(fit=0).sel(parameter="c3D")
    assert int(ds["n_realizations"][0]) == n and ds.sizes["seed"] == n
    assert float(row["value"]) == pytest.approx(mu, abs=3 * sigma / math.sqrt(n))
    assert float(row["stderr"]) == pytest.approx(sigma / math.sqrt(n), rel=0.1)
    np.testing.assert_allclose(row["value_per_seed"].values, draws)
    # the fit's own error is kept apart: the mean of the per-seed fit errors
    assert float(row["fit_stderr"]) == pytest.approx(2e-4, rel=0.01)
    assert float(row["std"]) == float(row["fit_stderr"])
    # in band: the paper's 0.009 ± 25 %
    assert str(row["verdict"].values) == "in band"
    assert float(row["band_low"]) == pytest.approx(0.00675)


def test_one_seed_has_no_realization_spread_and_a_failed_seed_is_left_out():
    cond = Condition(regime="gravity", lambda_over_d=3.0)
    one, real = fit_store.combine_realizations({4: [(cond, _fit(0.01, 1e-4))]})
    ds = fit_store.fits_dataset(one, realizations=real)
    assert math.isnan(float(ds["stderr"].sel(parameter="c3D")[0]))
    assert list(ds["seed"].values) == [4]
    lost = failed("Eq. 2 packing fraction", ["c3D"], "too few points", key="eq2")
    pairs, real = fit_store.combine_realizations(
        {1: [(cond, _fit(0.010, 1e-4))], 2: [(cond, lost)], 3: [(cond, _fit(0.012, 1e-4))]})
    ds = fit_store.fits_dataset(pairs, realizations=real)
    assert int(ds["n_realizations"][0]) == 2
    assert list(ds["converged_per_seed"].values[0]) == [1, 0, 1]
    assert float(ds["value"].sel(parameter="c3D")[0]) == pytest.approx(0.011)
    assert float(ds["stderr"].sel(parameter="c3D")[0]) == pytest.approx(0.001)
    assert pairs[0][1].extra["failed_seeds"] == {"2": "too few points"}
    every, real = fit_store.combine_realizations({1: [(cond, lost)], 2: [(cond, lost)]})
    ds = fit_store.fits_dataset(every, realizations=real)
    assert str(ds["verdict"].sel(parameter="c3D")[0].values) == "failed: too few points"
    assert math.isnan(float(ds["value"].sel(parameter="c3D")[0]))


def _seeded(ds: xr.Dataset, dim: str, seed: int) -> xr.Dataset:
    out = ds.assign_coords(seed=(dim, np.full(ds.sizes[dim], seed)))
    if dim == "scene":
        names = [f"{n}/seed~{seed}" for n in ds["scene"].values.astype(str)]
        out = out.assign_coords(scene=names, scene_name=("scene", names))
    return out


def test_sweep_and_hstop_per_seed_give_the_spread_of_eq1(tmp_path):
    """Three realizations whose h_stop follows Eq. 1 with L = 4.73 × (0.9, 1, 1.1): the
    combined L is 4.73 ± 0.473/√3, each seed's L on the seed dimension."""
    factors = {1: 0.9, 2: 1.0, 3: 1.1}
    sweeps, hstops = [], []
    for seed, k in factors.items():
        h = synthetic_hstop(seed)
        h["h_stop_over_d"] = h["h_stop_over_d"] * xr.where(h["kind"] == "value", k, 1.0)
        hstops.append(_seeded(h, "case", seed))
        sweeps.append(_seeded(synthetic_sweep(), "scene", seed))
    sweep, hstop = xr.concat(sweeps, "scene"), xr.concat(hstops, "case")
    assert [s for s, _, _ in analysis.realizations(sweep, hstop)] == [1, 2, 3]
    ds = analysis.analysis_dataset(sweep, hstop)
    eq1 = fit_store.select_fits(ds, "eq1", gamma=0.0).isel(fit=0).sel(parameter="L")
    np.testing.assert_allclose(eq1["value_per_seed"].values,
                               [PAPER_NV[2] * k for k in factors.values()], rtol=0.02)
    assert float(eq1["value"]) == pytest.approx(PAPER_NV[2], rel=0.02)
    per = eq1["value_per_seed"].values
    assert float(eq1["stderr"]) == pytest.approx(per.std(ddof=1) / math.sqrt(3), rel=1e-9)
    assert float(eq1["stderr"]) == pytest.approx(0.1 * PAPER_NV[2] / math.sqrt(3), rel=0.15)
    assert int(eq1["n_realizations"]) == 3
    # per-scene fits are matched by the scene without its seed
    eq12 = fit_store.select_fits(ds, "eq12", scene="theta~20/N~62500/gamma~2.13/dl~0.333")
    assert eq12.sizes["fit"] == 1 and int(eq12["n_realizations"][0]) == 3
    same = fit_store.select_fits(ds, "eq12", scene="theta~20/N~62500/gamma~2.13/dl~0.333/seed~2")
    assert same.sizes["fit"] == 1
    # Fig. 10's points: one per vibrated scene and seed
    pts = fit_store.xi_points(ds)
    assert pts.sizes["xi_point"] == 27 and sorted(set(pts["seed"].values)) == [1, 2, 3]
    assert np.all(np.isfinite(pts["xi_over_d"].values))
    np.testing.assert_allclose(pts["xi_over_d"].values * pts["gamma"].values, 28.5, rtol=0.06)
    # fits.csv: the added columns, the realization spread beside the fit's own error
    fit_store.write_fits(ds, str(tmp_path / "fits.csv"), str(tmp_path / "fits.nc"))
    rows = list(csv.DictReader(open(tmp_path / "fits.csv")))
    assert list(rows[0])[-6:] == ["stderr_realizations", "fit_stderr", "n_realizations",
                                  "band", "verdict", "law"]
    r = [r for r in rows if r["parameter"] == "L" and r["condition"] ==
         "gamma=0, lambda_over_d=3"][0]
    assert float(r["stderr_realizations"]) == pytest.approx(float(eq1["stderr"]))
    assert r["n_realizations"] == "3" and r["band"] == "±25 %" and r["verdict"] == "in band"
    back = fit_store.load_fits(str(tmp_path / "fits.nc"))
    assert back["value_per_seed"].dims == ("fit", "parameter", "seed")
    assert fit_store.froude_of(back)["seed"].values.tolist().count(2) == 9


def test_verdict_follows_the_registry_band():
    band = laws.band_of("theta1_deg")
    assert band.text("degree") == "±1°" and laws.Band(0.1, False).text("1") == "±0.1"
    assert laws.verdict("theta1_deg", 21.9, 20.92) == "in band"
    assert laws.verdict("theta1_deg", 21.96, 20.92) == "out of band"
    assert laws.verdict("theta1_deg", math.nan, 20.92, False, "too few") == "failed: too few"
    assert laws.verdict("a_bagnold", 1.0, math.nan) == ""
    # every parameter the paper gives a value of has a band
    from granflow.core.paper_values import PAPER_VALUES
    for pv in PAPER_VALUES:
        if pv.parameter in laws.PARAMETERS:
            assert laws.band_of(pv.parameter) is not None, pv.parameter


def test_a_scene_unsteady_in_one_seed_is_the_same_fit_with_the_steady_seed_condition():
    name = "theta~20/N~62500/gamma~2.13/dl~0.333"
    cond = Condition(theta=20.0, N=62500, gamma=2.13, lambda_over_d=3.0)
    out = failed("Eq. 12 v_y envelope (rms)", ["gamma_vy", "kappa", "delta_over_d"],
                 "excluded: scene not steady (x)", key="eq12", scene=f"{name}/seed~1")
    ok = FitResult("Eq. 12 v_y envelope (rms)", {"gamma_vy": 0.1, "kappa": 0.12,
                                                "delta_over_d": 8.3},
                   {"gamma_vy": 0.01, "kappa": 0.01, "delta_over_d": 0.5}, True,
                   extra={"key": "eq12", "scene": f"{name}/seed~2"})
    pairs, real = fit_store.combine_realizations(
        {1: [(cond.with_items(unsteady=True), out)], 2: [(cond, ok)]})
    assert len(pairs) == 1 and "unsteady" not in pairs[0][0]
    assert pairs[0][1].extra["scene"] == name and pairs[0][1].value("kappa") == 0.12
    ds = fit_store.fits_dataset(pairs, realizations=real)
    assert int(ds["n_realizations"][0]) == 1 and list(ds["seed"].values) == [1, 2]


def test_the_default_config_plans_three_realizations():
    """The shipped reproduction (config/config.yaml with its quick preset) runs every scene
    and h_stop chain on at least 3 beds; one draw is one flag away."""
    from pathlib import Path

    from granflow.model import config, sweep

    root = Path(__file__).resolve().parents[1]
    default = config.load(root / "config" / "config.yaml")
    assert len(sweep.seeds(default)) >= 3
    runs = list(sweep.scene_runs(default, default))
    per_point: dict[str, set[int]] = {}
    for r in runs:
        per_point.setdefault(r.point.name, set()).add(r.seed)
    assert per_point and all(len(s) >= 3 for s in per_point.values())
    chains: dict[str, set[int]] = {}
    for r in sweep.hstop_runs(default, default):
        chains.setdefault(r.case.name, set()).add(r.seed)
    assert chains and all(len(s) >= 3 for s in chains.values())
    one = config.load(root / "config" / "config.yaml", overrides={"seeds": [1]})
    assert sweep.seeds(one) == [1]
