"""The h_stop protocol's tables (granflow.studies.hstop_protocol, `granflow hstop-tables`):
typed-in rows give typed-in cells, and docs/explanation/hstop.md carries what the command
prints from the stored rows."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granflow import cli
from granflow.studies import hstop_protocol

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "explanation" / "hstop.md"
ROWS = ROOT / "reference" / "hstop" / "rows.jsonl"
BEGIN, END = "<!-- hstop-tables:begin -->", "<!-- hstop-tables:end -->"


def _row(theta, seed, t_obs, h_n, h, step=0.5, prep="cut", kind="value", **kw):
    return {"theta": theta, "gamma": 0.0, "seed": seed, "prep": prep,
            "observation_time": t_obs, "step_over_d": step, "kind": kind,
            "status": "converged", "h_stop_nominal_over_d": h_n,
            "half_width_nominal_over_d": 0.25, "h_stop_over_d": h, "half_width_over_d": 0.3,
            "n_probes": 5, "bead_seconds": 30000.0, "entry_bead_seconds": 20000.0,
            "cpu_seconds": 100.0, **kw}


@pytest.fixture
def rows_file(tmp_path):
    rows = [_row(24, 1, 2.45, 5.0, 4.0), _row(24, 2, 2.45, 6.0, 5.0),
            _row(24, 1, 4.9, 6.5, 5.5), _row(24, 2, 4.9, 6.5, 5.6),
            _row(24, 1, 4.9, 7.0, 6.0, step=0.25), _row(24, 1, 4.9, 6.0, 5.0, prep="launch"),
            # a chain resumed: its second line replaces the first
            _row(24, 1, 2.45, 5.5, 4.5)]
    path = tmp_path / "rows.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return path


def test_cells_means_and_the_doubling_move(rows_file):
    rows = hstop_protocol.read_rows(rows_file)
    assert len(rows) == 6
    text = hstop_protocol.observation_table(rows)
    assert "| 24 | 1 | 5.50 ± 0.25 (4.50) | 6.50 ± 0.25 (5.50) |" in text
    # mean of 5.5 and 6.0 is 5.75, s.e. 0.25; at 4.9 s both 6.5: s.e. 0
    assert "| 24 | mean ± s.e. | 5.75 ± 0.25 (n = 2) | 6.50 ± 0.00 (n = 2) |" in text
    assert "θ = 24°: 2.45 → 4.9 s: +0.75 d" in text


def test_step_preparation_and_cost_tables(rows_file):
    rows = hstop_protocol.read_rows(rows_file)
    step = hstop_protocol.step_table(rows, 4.9)
    assert "| Δh 0.25 d | Δh 0.5 d |" in step
    assert "| 24 | 1 | 7.00 ± 0.25 (6.00) | 6.50 ± 0.25 (5.50) |" in step
    prep = hstop_protocol.preparation_table(rows, 4.9, 0.5)
    assert "| 24 | 1 | 6.50 ± 0.25 (5.50) | 6.00 ± 0.25 (5.00) |" in prep
    cost = hstop_protocol.cost_table(rows)
    assert "| 24 | 1 | cut | 2.45 | 0.5 | 5 | 10,000 | 20,000 | 100 |" in cost


def test_a_row_without_its_keys_is_refused_naming_the_line(tmp_path):
    bad = tmp_path / "rows.jsonl"
    bad.write_text(json.dumps({"theta": 24}) + "\n")
    with pytest.raises(ValueError, match=r"rows.jsonl, line 1: not a chain row"):
        hstop_protocol.read_rows(bad)


def test_the_page_carries_what_the_command_prints_from_the_stored_rows(capsys):
    headline = ROWS.parents[1] / "headline"
    assert cli.main(["hstop-tables", str(ROWS), "--hstop", str(headline / "hstop.nc"),
                     "--laws", str(headline / "bisection-69a38c9.csv"),
                     str(headline / "fits.csv")]) == 0
    printed = capsys.readouterr().out
    page = PAGE.read_text()
    block = page.split(BEGIN)[1].split(END)[0]
    assert block.strip() == printed.strip()


def test_eq1_table_per_bed_on_both_heights_knows_the_paper_law():
    """Two beds whose N-based h_stop follows the paper's Eq. 1 (the measured one 0.8 d
    lower): the N rows give the paper's numbers in band; the measured theta2 moves."""
    import numpy as np
    import xarray as xr
    from helpers import PAPER_NV, synthetic_hstop

    beds = []
    for seed in (1, 2):
        hs = synthetic_hstop(seed)
        hs["h_stop_nominal_over_d"] = hs["h_stop_over_d"]
        hs["h_stop_over_d"] = hs["h_stop_over_d"] - 0.8
        beds.append(hs.assign_coords(seed=("case", np.full(hs.sizes["case"], seed))))
    text = hstop_protocol.eq1_table(xr.concat(beds, dim="case"))
    rows = {tuple(c.strip() for c in line.strip("|").split("|")[:2]): line
            for line in text.splitlines()[2:] if line.startswith("| ")}
    for par, paper in zip(("theta1_deg", "theta2_deg", "L"), PAPER_NV):
        line = rows[("N", par)]
        mean = float(line.split("|")[5].split("±")[0])
        assert mean == pytest.approx(paper, rel=0.02) and line.rstrip().endswith("in band |")
    measured = float(rows[("measured", "theta2_deg")].split("|")[5].split("±")[0])
    assert abs(measured - PAPER_NV[1]) > 1.0  # the 0.8 d offset moves theta2


def test_extrapolation_recovers_a_known_law_of_the_observation_time():
    """h(T) = 6 - 2 / T at four T_obs on two beds (one 0.1 d higher, one lower): h_inf 6,
    c 2; the bias column is the mean's distance from h_inf."""
    t = [2.45, 4.9, 9.8, 19.6]
    h_inf, e_inf, c, e_c = hstop_protocol.extrapolate(t, [6 - 2 / x for x in t])
    assert (h_inf, c) == (pytest.approx(6.0), pytest.approx(2.0))
    assert e_inf == pytest.approx(0.0, abs=1e-9)
    rows = [_row(24, s, x, 6 - 2 / x + dh, 5.0) for s, dh in ((1, 0.1), (2, -0.1)) for x in t]
    text = hstop_protocol.extrapolation_table(rows)
    # the two beds' spread of +-0.1 d becomes the error: s^2 = 8 x 0.01 / 6
    s2 = 8 * 0.01 / 6
    x = [1 / v for v in t] * 2
    mx = sum(x) / 8
    sxx = sum((v - mx) ** 2 for v in x)
    e_c = (s2 / sxx) ** 0.5
    e_h = (s2 * (1 / 8 + mx ** 2 / sxx)) ** 0.5
    assert f"| 24 | 8 | 6.00 ± {e_h:.2f} | 2.00 ± {e_c:.2f} |" in text
    assert f"{-2 / 2.45:+.2f} d" in text


def test_arrest_times_of_the_cut_probes_only():
    probes = [{"theta": 24, "seed": 1, "observation_time": 19.6, "verdict": "arrested",
               "source": 0, "h_nominal_over_d": 6.5, "t_arrest": 12.0},
              {"theta": 24, "seed": 1, "observation_time": 19.6, "verdict": "arrested",
               "source": None, "h_nominal_over_d": 3.0, "t_arrest": 0.49},  # launched
              {"theta": 24, "seed": 1, "observation_time": 19.6, "verdict": "arrested",
               "source": 2, "h_nominal_over_d": 5.5, "t_arrest": 4.0}]
    text = hstop_protocol.arrest_time_table(probes, 19.6)
    assert "| 24 | 1 | 5.50: 4.00, 6.50: 12.00 |" in text


def test_law_change_table_sets_each_law_on_hstop_beside_its_earlier_value():
    """The N-based Eq. 1 row is set beside the earlier measured-height row of the same
    condition; the change is in units of the two standard errors combined; a law that does
    not rest on h_stop is left out; a failed fit shows no number and no paper value."""
    def row(law, par, cond, value, se, n="3", status="ok", paper="20.92"):
        return {"law": law, "parameter": par, "condition": cond, "value": value,
                "stderr_realizations": se, "n_realizations": n, "status": status,
                "std": "0.1", "paper_value": paper}

    before = [row("Eq. 1", "theta1_deg", "gamma=0, lambda_over_d=3", "21.0", "0.3"),
              row("Eq. 2", "c3D", "regime=gravity, lambda_over_d=3", "0.009", "0.001")]
    after = [row("eq1", "theta1_deg", "height=N, gamma=0, lambda_over_d=3", "21.5", "0.4"),
             row("eq1", "theta1_deg", "height=N, gamma=0.21, lambda_over_d=3", "", "",
                 n="0", status="failed: too few points"),
             row("eq2", "c3D", "regime=gravity, lambda_over_d=3", "0.010", "0.001")]
    text = hstop_protocol.law_change_table(before, after, "old", "new")
    lines = [line for line in text.splitlines() if line.startswith("| Eq")]
    assert len(lines) == 2 and "c3D" not in text
    cells = [c.strip() for c in lines[0].strip("|").split("|")]
    assert cells[:4] == ["Eq. 1", "theta1_deg", "N", "gamma=0, lambda_over_d=3"]
    assert cells[4:] == ["21 ± 0.3 (n = 3)", "21.5 ± 0.4 (n = 3)", "+1.0", "20.92"]
    failed = [c.strip() for c in lines[1].strip("|").split("|")]
    assert failed[4:] == ["fit failed", "fit failed", "", ""]
