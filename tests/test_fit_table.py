"""fits.csv rows, paper-value lookup and atomic writing."""

from __future__ import annotations

import csv
import math
import os

import numpy as np
import pytest
from helpers import eq1_h_stop

from granflow.analysis import fits as F
from granflow.analysis.fit_table import (
    COLUMNS,
    fit_rows,
    table_rows,
    write_fits_csv,
)
from granflow.core import paper_values as P


def ok_fit(params: dict[str, float], stds: dict[str, float] | None = None, n: int = 10,
           name: str = "test") -> F.FitResult:
    stds = stds or {k: 0.01 for k in params}
    return F.FitResult(name=name, params=params, stds=stds, converged=True, n_points=n, r2=0.9)


def read(path) -> list[dict[str, str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


# ------------------------------------------------------------------ paper values


def test_paper_values_as_stated_in_the_paper():
    want = {
        ("theta1_deg", "gamma=0"): 20.92, ("theta2_deg", "gamma=0"): 33.56,
        ("L", "gamma=0"): 4.73, ("theta1_deg", "gamma=0.21"): 20.47,
        ("theta2_deg", "gamma=0.21"): 32.0, ("L", "gamma=0.21"): 2.19,
        ("c3D", ""): 0.009, ("phi_max", ""): 0.595, ("c_surface", "hstop_eff=nv"): 0.18,
        ("v_over_vs", ""): 0.6, ("beta_tilde", "hstop_eff=nv"): 0.108, ("beta_pouliquen", ""): 0.136,
        ("Gamma_c", "theta/theta_c=1.05"): 0.28, ("phi_bulk", "theta=20"): 0.59,
        ("alpha", "theta=20"): 1.33, ("beta", "theta=20"): 2 / 3,
        ("kappa", "theta=20, N=62500, gamma=2.13"): 0.112,
        ("gamma_vy", "theta=20, N=62500, gamma=2.13"): 0.115,
        ("xi_exponent", "theta=20"): -1.0,
    }
    got = {(pv.parameter, pv.condition): pv.value for pv in P.PAPER_VALUES}
    for key, value in want.items():
        assert got[key] == pytest.approx(value), key
    assert len(got) == len(P.PAPER_VALUES), "a (parameter, condition) typed twice"
    assert all(pv.source for pv in P.PAPER_VALUES)
    # the names the fits and figures use read the table above (one home for each number)
    assert P.PHI_MAX == got[("phi_max", "")]
    assert (P.EQ9_ALPHA, P.EQ9_BETA) == (got[("alpha", "theta=20")], got[("beta", "theta=20")])


def test_lookup_matches_conditions():
    assert P.lookup("theta1_deg", "gamma=0").value == 20.92
    assert P.lookup("theta1_deg", "Gamma=0.210, theta=22").value == 20.47
    assert P.lookup("theta1_deg", "gamma=0.1") is None
    assert P.lookup("theta1_deg", "experiment").value == 24.7
    assert P.lookup("c3D", "anything=1").value == 0.009
    assert P.lookup("kappa", "theta=20,N=62500,gamma=2.13").value == 0.112
    assert P.lookup("kappa", "theta=20, N=62500, gamma=3.2") is None
    assert P.lookup("beta_tilde", "experiment").value == 0.1  # most specific wins
    # the paper's 0.108 stands beside the fit on h/h_stop_NV only (it agrees with
    # Pouliquen's 0.136 only there); the fit with the d/lambda factor has no paper value
    assert P.lookup("beta_tilde_direct", "regime=gravity, hstop_eff=nv").value == 0.108
    assert P.lookup("beta_tilde", "regime=gravity, hstop_eff=nv_x_d_over_lambda") is None
    assert P.lookup("a_bagnold", "gamma=0") is None


def test_condition_carries_numbers_and_displays_as_text():
    c = P.Condition(theta=20.0, N=62500, gamma=2.13, lambda_over_d=3.0, unsteady=True)
    assert c == "theta=20, N=62500, gamma=2.13, lambda_over_d=3, unsteady"
    assert c.items_["gamma"] == 2.13 and c.get("n") == 62500 and c.get("unsteady") is True
    assert P.lookup("kappa", c).value == 0.112            # from the numbers, not the text
    assert P.lookup("kappa", c.with_items(gamma=3.2)) is None
    assert P.Condition({"theta/theta_c": 1.05}) == "theta/theta_c=1.05"
    assert P.Condition(gamma=np.float64(0.0), N=np.int64(5)).items_ == {"gamma": 0.0, "N": 5}


# ------------------------------------------------------------------ rows


def test_rows_of_converged_fit_with_paper_values():
    fit = ok_fit({"theta1_deg": 21.0, "theta2_deg": 33.0, "L": 5.0}, n=12)
    rows = fit_rows(fit, "gamma=0")
    assert [r["parameter"] for r in rows] == ["theta1_deg", "theta2_deg", "L"]
    assert all(set(r) == set(COLUMNS) for r in rows)
    r = rows[2]
    assert r["value"] == 5.0 and r["std"] == 0.01 and r["n_points"] == 12
    assert r["paper_value"] == 4.73 and r["status"] == "ok" and r["condition"] == "gamma=0"
    assert r["rel_deviation"] == pytest.approx((5.0 - 4.73) / 4.73)


def test_rows_without_paper_value():
    rows = fit_rows(ok_fit({"a_bagnold": 0.05}), "gamma=0")
    assert rows[0]["paper_value"] == "" and rows[0]["rel_deviation"] == ""
    assert rows[0]["value"] == 0.05


def test_failed_fit_rows_are_empty_and_marked():
    fit = F.fit_flow_rule([22, 25, 28], [10, 5, 3])
    rows = fit_rows(fit, "gamma=0")
    assert len(rows) == 3
    for r in rows:
        assert r["value"] == "" and r["std"] == "" and r["rel_deviation"] == ""
        assert r["status"].startswith("failed: too few points")
        assert r["paper_value"] != ""  # still shown for reference, never as the value


def test_nan_std_of_converged_fit_is_empty():
    rows = fit_rows(ok_fit({"c3D": 0.01}, {"c3D": math.nan}), "")
    assert rows[0]["std"] == "" and rows[0]["rel_deviation"] == pytest.approx(1 / 9)


# ------------------------------------------------------------------ csv


def test_write_csv_round_trip_and_atomic(tmp_path):
    th = np.array([21.3, 21.6, 22, 22.5, 23, 24, 25, 26, 28, 30, 32, 33])
    h = eq1_h_stop(th, 20.92, 33.56, 4.73) + np.random.default_rng(1).normal(0, .1, 12)
    fits = [("gamma=0", F.fit_flow_rule(th, h)),
            ("gamma=0.21", F.fit_flow_rule([22, 25], [3, 2])),
            ("theta=20, N=62500, gamma=2.13", ok_fit({"gamma_vy": 0.12, "kappa": 0.1,
                                                      "delta_over_d": 10.0}))]
    out = tmp_path / "sub" / "fits.csv"
    out.parent.mkdir()
    out.write_text("stale\n")
    assert write_fits_csv(table_rows(fits), out) == out
    rows = read(out)
    assert list(rows[0]) == list(COLUMNS)
    assert len(rows) == 9
    ok = [r for r in rows if r["condition"] == "gamma=0"]
    assert all(r["status"] == "ok" for r in ok)
    t1 = next(r for r in ok if r["parameter"] == "theta1_deg")
    assert float(t1["paper_value"]) == 20.92
    assert float(t1["rel_deviation"]) == pytest.approx((float(t1["value"]) - 20.92) / 20.92)
    bad = [r for r in rows if r["condition"] == "gamma=0.21"]
    assert all(r["status"].startswith("failed: ") for r in bad)
    assert all(r["value"] == r["std"] == r["rel_deviation"] == "" for r in bad)
    assert {r["paper_value"] for r in bad} == {"20.47", "32.0", "2.19"}
    kappa = next(r for r in rows if r["parameter"] == "kappa")
    assert float(kappa["rel_deviation"]) == pytest.approx((0.1 - 0.112) / 0.112)
    delta = next(r for r in rows if r["parameter"] == "delta_over_d")
    assert delta["paper_value"] == ""
    assert sorted(os.listdir(out.parent)) == ["fits.csv"]  # no temporary file left


def test_write_csv_failure_leaves_old_file(tmp_path):
    out = tmp_path / "fits.csv"
    out.write_text("old\n")
    with pytest.raises(ValueError):
        write_fits_csv([{"parameter": "x", "bogus": 1}], out)
    assert out.read_text() == "old\n"
    assert os.listdir(tmp_path) == ["fits.csv"]


def test_table_rows_keeps_order():
    rows = table_rows([("a=1", ok_fit({"alpha": 1.3})), ("theta=20", ok_fit({"alpha": 1.4}))])
    assert [(r["condition"], r["paper_value"]) for r in rows] == [("a=1", ""),
                                                                 ("theta=20", 1.33)]
