"""The README headline (granflow.analysis.headline, `granflow headline`): mean ± realization
spread, the paper's value and the registry's band, a verdict worked out from the numbers; no
paper value beside a failed fit, "in band" only inside the band, grid-limited fits said once."""

from __future__ import annotations

import csv
import math
import re

import pytest
from helpers import synthetic_hstop, synthetic_sweep

from granflow.analysis import fit_store, headline, laws
from granflow.analysis import sweep_fits as analysis
from granflow.analysis.fit_table import COLUMNS


def table_rows(text: str) -> list[dict[str, str]]:
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    return [dict(zip(head, (c.strip() for c in line.strip("|").split("|"))))
            for line in lines[1:]]


def fits_csv(tmp_path, sweep, hstop):
    path = tmp_path / "fits.csv"
    fit_store.write_fits(analysis.analysis_dataset(sweep, hstop), str(path),
                         str(tmp_path / "fits.nc"))
    return path


@pytest.fixture(scope="module")
def with_hstop(tmp_path_factory):
    return fits_csv(tmp_path_factory.mktemp("with"), synthetic_sweep(), synthetic_hstop())


def test_no_paper_value_beside_a_failed_fit(tmp_path, with_hstop):
    hstop = synthetic_hstop()  # chains at Γ = 0 whose h_stop came out NaN: Eq. 1 fails
    for var in ("h_stop_over_d", "h_stop_nominal_over_d"):  # on both heights
        hstop[var] = hstop[var].where(hstop["gamma"] != 0)
    path = fits_csv(tmp_path, synthetic_sweep(), hstop)
    rows = table_rows(headline.markdown_of_csv(path))
    failed = [r for r in rows if r["verdict"].startswith("fit failed")]
    # a failed law is one row naming all its parameters
    assert any(r["parameter"] == "theta1_deg, theta2_deg, L" for r in failed)
    assert any(r["parameter"] == "c3D" for r in failed)        # θc unavailable
    for r in failed:
        assert r["paper"] == "" and r["band"] == "", r
        assert r["granflow (mean ± s.e., n)"] == ""
    # the same table with a converged Eq. 1 does set the paper's value beside it
    ok = table_rows(headline.markdown_of_csv(with_hstop))
    t1 = [r for r in ok if r["parameter"] == "theta1_deg" and r["condition"].startswith(
        "height=N, gamma=0,")][0]
    assert t1["paper"] == "20.92" and t1["verdict"] == "in band"


def _record(value: float, paper: str = "20.92", verdict: str = "in band") -> dict:
    r = {c: "" for c in COLUMNS}
    r.update(parameter="theta1_deg", condition="height=N, gamma=0, lambda_over_d=3", value=repr(value),
             std="0.05", n_points="7", paper_value=paper, status="ok", fit_stderr="0.05",
             n_realizations="3", stderr_realizations="0.3", verdict=verdict, law="eq1")
    return r


@pytest.mark.parametrize("value", [19.90, 19.93, 20.92, 21.91, 21.93, 25.0])
def test_in_band_only_inside_the_band(value):
    """The verdict comes from the numbers and the registry's band (±1°), not from a verdict
    column that says otherwise."""
    rows = table_rows(headline.markdown([_record(value)]))
    assert len(rows) == 1
    inside = abs(value - 20.92) <= laws.band_of("theta1_deg").half_width(20.92)
    assert (rows[0]["verdict"] == "in band") == inside
    assert rows[0]["verdict"] == ("in band" if inside else "out of band")
    lo, hi = (float(x) for x in re.findall(r"[\d.]+", rows[0]["band"])[:2])
    assert (lo, hi) == pytest.approx((19.92, 21.92))
    assert rows[0]["granflow (mean ± s.e., n)"] == f"{value:.4g} ± 0.3 (n = 3)"


def test_grid_limited_fits_said_once_and_delta_listed_once(with_hstop):
    """Eq. 1 at Γ = 0.021 and 0.13 from one angle each (the synthetic h_stop's Γc cases):
    one sentence, not six failed rows; δ/(βd)'s exponent once (T = total)."""
    path = with_hstop
    text = headline.markdown_of_csv(path)
    rows = table_rows(text)
    assert not [r for r in rows if "0.021" in r["condition"] or "0.13" in r["condition"]]
    assert text.count("gamma=0.021") == 1 and text.count("gamma=0.13") == 1
    assert text.count("not applicable to this grid") == 1
    assert "Eq. 1 (eq1): 1 angle(s) tested at Γ = 0.021" in text
    delta = [r for r in rows if "delta_over_beta_d" in r["condition"]]
    assert len(delta) == 1 and "T=total" in delta[0]["condition"]
    # every fit the CSV has for a headline parameter at Γ = 0.021 is the grid's
    recs = list(csv.DictReader(open(path)))
    lim = [r for r in recs if r["law"] == "eq1" and r["condition"].startswith("gamma=0.021")]
    assert lim and all(r["status"].startswith(laws.GRID_LIMITED) for r in lim)
    assert all(r["verdict"] == "not applicable" for r in lim)
    assert not math.isnan(float([r for r in recs if r["parameter"] == "L"][0]["value"]))


def _ladder_row(rung: str, value: str, se: str = "", fit_se: str = "0.2", n: str = "1") -> dict:
    return {"rung": rung, "parameter": "theta1_deg", "condition": "height=N, gamma=0, lambda_over_d=3",
            "value": value, "stderr_realizations": se, "fit_stderr": fit_se,
            "n_realizations": n}


def test_bias_against_a_larger_rung_beside_each_law():
    """quick's mean minus the rung's, ± the errors in quadrature (the rung's fit error where
    it has one realization); not measured where the rung has no value."""
    ladder = [_ladder_row("quick", "21.8", se="0.3", n="3"),
              _ladder_row("quick-base20x20", "21.4", se="0.4", n="2")]
    other = {**_record(21.8), "condition": "height=N, gamma=0.21, lambda_over_d=3"}
    key = "measured bias: quick − quick-base20x20"
    text = headline.markdown([_record(21.8), other], ladder)
    row, row_other = table_rows(text)
    assert row[key] == "+0.4 ± 0.5 (n = 2)"
    assert row_other[key] == "not measured"       # the rung has no such law
    assert "shown where quick-base20x20 has at least 2 beds." in text
    failed = {**_record(21.8), "status": "failed: too few points"}
    row, _ = table_rows(headline.markdown([failed, _record(21.8)], ladder))
    assert row[key] == ""


def test_bias_left_out_where_the_rung_has_one_bed():
    """One bed of the larger rung is one draw: no bias column, the reason said once."""
    ladder = [_ladder_row("quick", "21.8", se="0.3", n="3"),
              _ladder_row("quick-base20x20", "21.4", fit_se="0.4", n="1")]
    text = headline.markdown([_record(21.8)], ladder)
    (row,) = table_rows(text)
    assert not any(k.startswith("measured bias") for k in row)
    assert text.count("fewer for every law here") == 1
    (row,) = table_rows(headline.markdown([_record(21.8)]))
    assert not any(k.startswith("measured bias") for k in row)


_EQ1_FAILED = ("failed: seed 1: too few points: 3 finite point(s) with h_stop > 0 for 3 "
               "parameters, need at least 4; seed 2: theta1_deg = 22 at its upper bound "
               "[0, 22]: the data do not constrain the law; seed 3: too few points: 3 finite "
               "point(s) with h_stop > 0 for 3 parameters, need at least 4")


def test_a_failed_law_is_one_row_with_its_shortest_reason():
    """Three parameters of one failed Eq. 1 fit: one row, each reason once with its seeds,
    and no cell of the table over 120 characters."""
    recs = [{**_record(math.nan), "parameter": p, "status": _EQ1_FAILED, "value": ""}
            for p in ("theta1_deg", "theta2_deg", "L")]
    text = headline.markdown([_record(21.0), *recs])
    ok, failed = table_rows(text)
    assert ok["verdict"] == "in band"
    assert failed["parameter"] == "theta1_deg, theta2_deg, L"
    assert failed["verdict"] == ("fit failed: seeds 1, 3: 3 finite h_stop for 3 parameters; "
                                 "seed 2: theta1_deg at its upper bound")
    for line in text.splitlines():
        if line.startswith("| "):
            assert max(len(c.strip()) for c in line.strip("|").split("|")) <= headline.MAX_CELL


@pytest.mark.parametrize("message, short", [
    ("too few points: 2 finite ratio(s), need at least 3", "too few points: 2 finite ratio(s)"),
    ("optimiser failed: RuntimeError: " + "x " * 80, None),
    ("the likelihood is flat (parameters not determined by the data)",
     "the likelihood is flat"),
])
def test_short_reasons(message, short):
    got = headline.short_reason(message)
    assert len(got) <= 60
    if short is not None:
        assert got == short
    # one message for every seed: no seed label
    assert headline.failure_text("failed: " + message) == got
