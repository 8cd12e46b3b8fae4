"""The fidelity ladder (granflow.studies.ladder, present.figures.ladder, the rung presets):
synthetic fits datasets with known answers, no simulation."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from granflow import cli
from granflow.core import provenance
from granflow.model import config as gconfig
from granflow.present.figures.ladder import cost_axis, ladder_figure, panel_laws
from granflow.studies import ladder

ROOT = Path(__file__).resolve().parents[1]
PRESETS = ROOT / "config" / "presets"
CONFIG = ROOT / "config" / "config.yaml"
#: presets that are not rungs of the ladder (quick is both)
NOT_RUNGS = {"smoke", "paper"}


# ---- the rung presets -------------------------------------------------------------------------
@pytest.mark.parametrize("r", ladder.RUNGS, ids=lambda r: r.name)
def test_rung_preset_validates_and_is_priced(r, capsys):
    cfg = gconfig.load(CONFIG, overrides={"fidelity": r.name})
    assert cfg["fidelity"] == r.name
    assert cli.main(["estimate", str(CONFIG), "--config-override", f"fidelity={r.name}"]) == 0
    out = capsys.readouterr().out
    assert f"fidelity {r.name}" in out and "| total |" in out
    price = ladder.priced(r, CONFIG)
    assert 0 < price["lower"] <= price["upper"] < math.inf


@pytest.mark.parametrize("r", ladder.RUNGS, ids=lambda r: r.name)
def test_rung_changes_against_quick_exactly_its_knobs(r):
    quick = gconfig.read_yaml(PRESETS / "quick.yaml")
    preset = gconfig.read_yaml(PRESETS / f"{r.name}.yaml")
    assert ladder.preset_changes(quick, preset) == dict(r.changes)


def test_every_rung_preset_is_on_the_ladder_and_allowed_as_fidelity():
    files = {p.stem for p in PRESETS.glob("*.yaml")} - NOT_RUNGS
    assert files == {r.name for r in ladder.RUNGS}
    allowed = gconfig.schema()["properties"]["fidelity"]["enum"]
    assert set(files) <= set(allowed)


def test_rungs_match_the_ladder_of_the_issue():
    by = {r.name: r for r in ladder.RUNGS}
    cfg = {n: gconfig.load(CONFIG, overrides={"fidelity": n}) for n in by}
    area = {n: c["box"]["lx_over_d"] * c["box"]["ly_over_d"] for n, c in cfg.items()}
    assert area["quick-base20x20"] == 4 * area["quick"]
    assert (cfg["hstop-base20x100"]["box"]["lx_over_d"],
            cfg["hstop-base20x100"]["box"]["ly_over_d"]) == (20, 100)
    assert by["hstop-base20x100"].parts == "hstop"
    assert len(by["quick"].seeds) >= 3 and len(by["quick-base20x20"].seeds) >= 2


def test_preset_changes_names_only_what_differs():
    base = {"box": {"lx_over_d": 10, "ly_over_d": 10}, "rows": {"g24a": {}, "v20": {"N": [1]}},
            "timing": {"dt": 1e-4}}
    over = {"box": {"lx_over_d": 20, "ly_over_d": 10}, "rows": {}, "timing": {"dt": 1e-4}}
    assert ladder.preset_changes(base, over) == {"box.lx_over_d": 20, "rows": {}}
    assert ladder.preset_changes(base, {**base, "timing": {}}) == {"timing": {}}


def test_unknown_rung_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError, match="allowed: .*quick-base20x20"):
        ladder.rung("quick-base30")
    assert [r.name for r in ladder.selected(["quick-dt-half", "quick"])] == ["quick",
                                                                             "quick-dt-half"]
    assert [r.seeds for r in ladder.selected(["quick", "quick-dt-half"], [4])] == [(4,), (4,)]
    assert ladder.selected(["quick"])[0].seeds == (1, 2, 3)
    both = ladder.selected(["quick", "quick-base20x20"], [4], {"quick-base20x20": [1]})
    assert [r.seeds for r in both] == [(4,), (1,)]
    with pytest.raises(ValueError, match="no such rung"):
        ladder.selected(["quick"], None, {"quick-base40x40": [1]})


def test_ladder_rungs_key_defaults_to_every_rung_and_refuses_others():
    cfg = gconfig.load(CONFIG)
    assert cfg["ladder"]["rungs"] == [r.name for r in ladder.RUNGS]
    with pytest.raises(gconfig.ConfigError, match="ladder.rungs"):
        gconfig.load(CONFIG, overrides={"ladder": {"rungs": ["quick-base30"]}})


def test_study_command_runs_the_workflow_in_its_own_directory(tmp_path):
    r = ladder.rung("quick-dt-half")
    cmd = ladder.study_command(r, 2, snakemake=["python", "-m", "snakemake"],
                               snakefile="Snakefile", configfiles=["/p/config/config.yaml"],
                               workdir=ladder.study_dir(tmp_path, r.name, 2), cores=2)
    assert cmd[cmd.index("--directory") + 1] == str(tmp_path / "quick-dt-half" / "seed~2")
    assert cmd[:3] == ["python", "-m", "snakemake"]
    assert "fidelity=quick-dt-half" in cmd and ("seed=2" in cmd or "seeds=[2]" in cmd)
    assert cmd[cmd.index("--") + 1:] == ["results/tables/fits.csv", "results/fits/fits.nc"]
    hs = ladder.study_command(ladder.rung("hstop-base20x100"), 1, snakemake=["s"],
                              snakefile="S", configfiles=["c"], workdir="w", cores=2)
    assert hs[hs.index("--") + 1:] == ["results/hstop/hstop.nc"]


# ---- measured cost ---------------------------------------------------------------------------
BENCH = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def test_measured_cost_sums_the_benchmark_files(tmp_path):
    (tmp_path / "simulate" / "a").mkdir(parents=True)
    (tmp_path / "simulate" / "a" / "x.tsv").write_text(BENCH + "7200\t2:00:00\t1\t1\t1\t1\t0\t0\t90\t3600\n")
    (tmp_path / "fit_laws.tsv").write_text(BENCH + "36\t0:00:36\t1\t1\t1\t1\t0\t0\t50\tNA\n")
    cost = ladder.measured_cost(tmp_path)
    assert cost == {"core_hours": 1.0, "job_hours": pytest.approx(2.01), "n_jobs": 2.0}
    runs = tmp_path / "runs"
    for name, ranks, wall, steps in (("a", 2, 1800.0, 4e9), ("b", 1, 3600.0, 1e9)):
        (runs / name).mkdir(parents=True)
        (runs / name / "manifest.json").write_text(json.dumps(
            {"mpi_ranks": ranks, "wall_seconds": wall, "particle_steps": steps}))
    (runs / "c").mkdir()
    (runs / "c" / "manifest.json").write_text(json.dumps({"scene": "not a run's"}))
    held = ladder.measured_cost(tmp_path / "simulate", runs_dir=runs)
    assert held["run_core_hours"] == pytest.approx(2.0)
    assert held["particle_steps"] == 5e9 and held["n_runs"] == 2.0
    (tmp_path / "bad.tsv").write_text("a\tb\n1\t2\n")
    with pytest.raises(ValueError, match="bad.tsv: not a Snakemake benchmark file"):
        ladder.measured_cost(tmp_path)


# ---- reading fits.nc: today's layout and the contract's ---------------------------------------
def _fits_today(values, std=0.1):
    """fits.nc as today: fit x parameter, one realization. ``values``: {param: value}."""
    params = list(values)
    conds = ["gamma=0, lambda_over_d=3"] * len(params)
    return xr.Dataset(
        {"value": (("fit", "parameter"), np.diag([values[p] for p in params])),
         "std": (("fit", "parameter"), np.diag([std] * len(params))),
         "paper_value": (("fit", "parameter"), np.diag([20.92, 4.73][:len(params)])),
         "order": (("fit", "parameter"), np.where(np.eye(len(params)) > 0, 0, -1)),
         "status": ("fit", np.array(["ok"] * len(params)))},
        coords={"parameter": params, "units": ("parameter", ["degree", "1"][:len(params)]),
                "condition": ("fit", conds)})


def _fits_contract(per_seed, seeds, fit_se=0.05):
    """fits.nc as the contract has it: a seed dimension and value_per_seed."""
    ds = _fits_today({"theta1_deg": float(np.mean(per_seed))})
    ds = ds.assign_coords(seed=("seed", np.array(seeds)))
    ds["value_per_seed"] = (("fit", "parameter", "seed"), np.array(per_seed)[None, None, :])
    ds["fit_stderr"] = (("fit", "parameter"), np.array([[fit_se]]))
    ds["band_low"] = (("fit", "parameter"), np.array([[19.0]]))
    ds["band_high"] = (("fit", "parameter"), np.array([[23.0]]))
    return ds


def test_read_fits_today_one_seed():
    laws = ladder.read_fits(_fits_today({"theta1_deg": 21.9, "L": 1.98}), seed=3)
    key = ladder.law_key("theta1_deg", "gamma=0, lambda_over_d=3")
    assert list(laws) == [key, ladder.law_key("L", "gamma=0, lambda_over_d=3")]
    assert laws[key]["values"] == {3: 21.9}
    assert laws[key]["fit_stderr"] == 0.1 and laws[key]["paper_value"] == 20.92
    assert laws[key]["units"] == "degree" and math.isnan(laws[key]["band_low"])


def test_read_fits_contract_seed_dimension():
    laws = ladder.read_fits(_fits_contract([21.0, 22.0, 23.5], [1, 2, 5]), seed=99)
    (law,) = laws.values()
    assert law["values"] == {1: 21.0, 2: 22.0, 5: 23.5}  # the file's seeds, not the argument
    assert law["fit_stderr"] == 0.05 and (law["band_low"], law["band_high"]) == (19.0, 23.0)


def test_combine_recovers_a_known_spread():
    mean, sd, se, n = ladder.combine([1.0, 2.0, 3.0, math.nan])
    assert (mean, sd, n) == (2.0, 1.0, 3) and se == pytest.approx(1 / math.sqrt(3))
    rng = np.random.default_rng(0)
    draws = rng.normal(4.0, 0.5, size=2000)
    mean, sd, se, n = ladder.combine(list(draws))
    assert mean == pytest.approx(4.0, abs=4 * 0.5 / math.sqrt(2000))
    assert sd == pytest.approx(0.5, rel=0.05) and se == pytest.approx(0.5 / math.sqrt(2000),
                                                                       rel=0.05)
    assert ladder.combine([7.0])[:2] == (7.0, pytest.approx(math.nan, nan_ok=True))
    assert ladder.combine([])[3] == 0


# ---- the ladder dataset, its verdicts, csv, netCDF and figure --------------------------------
def _rung_laws(per_law, seeds):
    """Merged laws of one rung from {param: [value per seed]} (today's layout per seed)."""
    studies = []
    for k, s in enumerate(seeds):
        values = {p: v[k] for p, v in per_law.items()}
        studies.append(ladder.read_fits(_fits_today(values), seed=s))
    return ladder.merge_studies(studies)


def _ladder():
    # theta1: 21.9 +- 0.1 at quick and at 20x20: converged (but out of the band: set by the
    # model); L: 2 at quick, 4 at 20x20: moving
    rungs = {
        "quick": _rung_laws({"theta1_deg": [21.8, 21.9, 22.0], "L": [1.9, 2.0, 2.1]},
                            [1, 2, 3]),
        "quick-base20x20": _rung_laws({"theta1_deg": [21.85, 21.95], "L": [3.9, 4.1]},
                                      [1, 2]),
    }
    for laws in rungs.values():  # a band as the registry will give it
        for law in laws.values():
            p = law["paper_value"]
            law["band_low"], law["band_high"] = p * 0.98, p * 1.02
    costs = {"quick": {s: {"core_hours": 0.5, "job_hours": 0.6, "run_core_hours": 0.7,
                           "particle_steps": 4e9} for s in (1, 2, 3)},
             "quick-base20x20": {s: {"core_hours": 2.0, "job_hours": 2.5} for s in (1, 2)}}
    knobs = {r.name: r.knob for r in ladder.RUNGS}
    return ladder.ladder_dataset(rungs, costs, knobs,
                                 priced={"quick": {"upper": 3.4, "lower": 1.1}})


def test_ladder_dataset_dimensions_mean_and_stderr():
    ds = _ladder()
    assert dict(ds.sizes) == {"rung": 2, "law": 2, "seed": 3}
    t1 = ladder.law_key("theta1_deg", "gamma=0, lambda_over_d=3")
    v = ds.sel(law=t1)
    assert float(v["value"].sel(rung="quick")) == pytest.approx(21.9)
    assert float(v["stderr"].sel(rung="quick")) == pytest.approx(0.1 / math.sqrt(3))
    assert float(v["fit_stderr"].sel(rung="quick")) == pytest.approx(0.1)
    assert int(v["n_realizations"].sel(rung="quick-base20x20")) == 2
    assert math.isnan(float(v["value_per_seed"].sel(rung="quick-base20x20", seed=3)))
    assert ds["core_hours"].values.tolist() == [1.5, 4.0]
    assert ds["run_core_hours"].values[0] == pytest.approx(2.1)
    assert math.isnan(ds["run_core_hours"].values[1])  # not recorded by its studies
    assert float(ds["particle_steps_per_seed"].sel(rung="quick", seed=2)) == 4e9
    assert ds["units"].sel(law=t1).item() == "degree"


def test_verdicts_converged_moving_and_set_by_the_model():
    ds = _ladder()
    t1 = ladder.law_key("theta1_deg", "gamma=0, lambda_over_d=3")
    L = ladder.law_key("L", "gamma=0, lambda_over_d=3")
    assert ds["verdict"].sel(law=t1).item() == "set by the model or protocol"
    assert ds["verdict"].sel(law=L).item().startswith("moving with quick-base20x20 (2 -> 4)")
    wide = ds.copy(deep=True)
    wide["band_low"][:] = [0.0, 0.0]
    wide["band_high"][:] = [100.0, 100.0]
    assert ladder.verdicts(wide)[t1] == "converged"
    only = ds.sel(rung=["quick"])
    assert ladder.verdicts(only)[t1] == "quick only"
    blind = ds.copy(deep=True)
    blind["spread"][:] = np.nan
    blind["fit_stderr"][:] = np.nan
    assert ladder.verdicts(blind)[L] == "no spread known to judge quick-base20x20 by"
    # one realization at the larger rung, its fit error 10 times quick's spread: a 3-unit
    # difference is neither a move (it is under twice that error) nor a convergence
    loose = ds.copy(deep=True)
    a = list(loose["rung"].values).index("quick-base20x20")
    b = list(loose["law"].values).index(L)
    loose["value"].values[a, b] = 5.0
    loose["spread"].values[a, b] = np.nan
    loose["fit_stderr"].values[a, b] = 2.0
    assert ladder.verdicts(loose)[L].startswith("not resolved by quick-base20x20 (±2 against")
    loose["fit_stderr"].values[a, b] = 0.5     # now 3 > 2 x 0.5: a move
    assert ladder.verdicts(loose)[L].startswith("moving with quick-base20x20 (2 -> 5)")


def test_ladder_csv_and_netcdf(tmp_path):
    ds = _ladder()
    ladder.write_csv(ds, tmp_path / "ladder.csv")
    rows = list(csv.DictReader((tmp_path / "ladder.csv").open()))
    assert tuple(rows[0]) == ladder.COLUMNS and len(rows) == 4
    q = next(r for r in rows if r["rung"] == "quick" and r["parameter"] == "L")
    assert q["values_per_seed"] == "1:1.9 2:2 3:2.1" and q["n_realizations"] == "3"
    assert q["core_hours"] == "1.5" and q["priced_core_hours_upper"] == "3.4"
    assert q["run_core_hours"] == "2.1" and q["particle_steps"] == "1.2e+10"
    provenance.write_dataset(ds, tmp_path / "ladder.nc")
    with xr.open_dataset(tmp_path / "ladder.nc") as back:
        assert back.attrs["Conventions"].startswith("CF-")
        assert set(back["value_per_seed"].dims) == {"rung", "law", "seed"}
        assert back["core_hours"].attrs["units"] == "h"
        for name in back.data_vars:
            assert "long_name" in back[name].attrs, name


def test_ladder_figure_draws_laws_with_a_paper_value(tmp_path):
    ds = _ladder()
    assert len(panel_laws(ds)) == 2
    (png,) = ladder_figure(ds, tmp_path / "ladder.png")
    assert png.stat().st_size > 10_000
    # one rung without the runs' core-hours: the whole axis is the sampled CPU time
    # one rung without the runs' core-hours: the whole axis is the sampled CPU time, of one
    # realization (the mean over the rung's seeds)
    assert cost_axis(ds)[1] == "core-hours per realization (CPU, sampled)"
    assert cost_axis(ds)[0].tolist() == [0.5, 2.0]
    held = ds.copy(deep=True)
    held["run_core_hours_per_seed"].loc[{"rung": "quick-base20x20", "seed": [1, 2]}] = 5.0
    assert cost_axis(held)[0].tolist() == [pytest.approx(0.7), 5.0]
    empty = ds.copy(deep=True)
    empty["core_hours_per_seed"][:] = np.nan
    empty["run_core_hours_per_seed"][:] = np.nan
    assert panel_laws(empty) == []
    assert ladder_figure(empty, tmp_path / "none.png")[0].exists()


def test_snakemake_ladder_collects_the_studies_it_finds(root, tmp_path):
    """`snakemake ladder` on finished (synthetic) studies of the quick rung: no study is
    rerun, ladder.csv/nc and the figure are made, with the measured costs."""
    import shutil
    import subprocess
    import sys

    shutil.copytree(root / "config", tmp_path / "config")
    truth = {1: 21.8, 2: 22.0, 3: 22.3}
    for seed, value in truth.items():
        study = tmp_path / "results" / "ladder" / "quick" / f"seed~{seed}"
        study.mkdir(parents=True)
        provenance.write_dataset(_fits_today({"theta1_deg": value}), study / "fits.nc")
        (study / "cost.json").write_text(ladder.cost_json(
            {"core_hours": 0.25 * seed, "job_hours": 0.5, "n_jobs": 3}))
    cmd = [sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"), "-d",
           str(tmp_path), "--cores", "1", "--config", "ladder={rungs: [quick]}", "--",
           "ladder"]
    dry = subprocess.run(cmd[:-2] + ["-n", "--", "ladder"], capture_output=True, text=True,
                         timeout=600)
    assert dry.returncode == 0, dry.stderr[-3000:]
    assert "rule ladder_study" not in dry.stdout and "rule ladder_table" in dry.stdout
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = tmp_path / "results" / "ladder"
    rows = list(csv.DictReader((out / "ladder.csv").open()))
    (row,) = [r for r in rows if r["parameter"] == "theta1_deg"]
    assert float(row["value"]) == pytest.approx(np.mean(list(truth.values())), rel=1e-5)
    assert float(row["core_hours"]) == pytest.approx(1.5) and row["n_realizations"] == "3"
    assert float(row["priced_core_hours_upper"]) > 0
    with xr.open_dataset(out / "ladder.nc") as ds:
        assert ds["value_per_seed"].sel(rung="quick").values.ravel().tolist() == list(
            truth.values())
    assert (out / "ladder.png").stat().st_size > 10_000


def _chain_summary(theta: float, gamma: float, kind: str, h: float,
                   half_width: float | None) -> dict:
    """One finished h_stop chain's summary (hstop.json), as the hstop_summary rule writes it."""
    return {"theta": theta, "gamma": gamma, "lambda_over_d": 3.0, "kind": kind,
            "h_stop_over_d": h, "half_width_over_d": half_width, "n_probes": 7,
            "n_undecided": 0, "simulated_time": 10.0, "wall_seconds": 100.0}


def test_hstop_rung_fits_eq1_from_its_chains_alone():
    """An h_stop rung has no scene: Eq. 1 is fitted from its chains, known theta1, theta2, L
    recovered; the laws that need scenes say they had none."""
    from granflow.analysis.laws import flow_rule_hstop
    from granflow.run.hstop import collect_hstop

    t1, t2, L = 21.0, 33.0, 4.0
    thetas = [22, 23, 24, 25, 26, 28]
    h = [float(v) for v in flow_rule_hstop(np.array(thetas), t1, t2, L)]
    summaries = [_chain_summary(t, 0.0, "value", v, 0.01) for t, v in zip(thetas, h)]
    fits = ladder.fit_hstop_only(collect_hstop(summaries, d=0.006))
    laws = ladder.read_fits(fits, seed=1)
    key = next(k for k in laws if k.startswith("theta1_deg [gamma=0,"))
    assert laws[key]["values"][1] == pytest.approx(t1, abs=0.05)
    assert laws[key.replace("theta1_deg", "theta2_deg", 1)]["values"][1] == pytest.approx(
        t2, abs=0.3)
    assert laws[key.replace("theta1_deg", "L", 1)]["values"][1] == pytest.approx(L, rel=0.02)
    no_scene = [law for law in laws.values() if law["parameter"] == "c3D"]
    assert no_scene and all(math.isnan(v) for law in no_scene for v in law["values"].values())


def test_hstop_row_fit_script_fits_a_row_of_chains_as_fit_laws_does(tmp_path):
    """benchmarks/hstop_row_fit.py on chains run without their study: three values and three
    upper bounds (each above the true h_stop) of a known Eq. 1. Least squares refuses (three
    values for three parameters); the censored fit recovers theta1 and L."""
    import subprocess
    import sys

    from granflow.analysis.laws import flow_rule_hstop

    t1, t2, L = 21.5, 30.0, 2.0
    chains = {22: "value", 23: "value", 24: "value", 25: "upper_bound", 26: "upper_bound",
              28: "upper_bound"}
    for theta, kind in chains.items():
        h = float(flow_rule_hstop(np.array([theta]), t1, t2, L)[0])
        value = kind == "value"
        summary = _chain_summary(theta, 0.21, kind, h if value else h + 0.3,
                                 0.05 if value else None)
        chain = tmp_path / f"results/hstop/theta~{theta}/gamma~0.21/dl~0.333/p~0/seed~3"
        chain.mkdir(parents=True)
        (chain / "hstop.json").write_text(json.dumps(summary))
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "hstop_row_fit.py"),
                          str(tmp_path), "--d", "0.006"], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    lines = run.stdout.splitlines()
    assert sum("upper_bound" in line for line in lines) == 3
    (lsq,) = [line for line in lines if line.startswith("Eq. 1 flow rule [")]
    assert "failed: too few points" in lsq
    (cens,) = [line for line in lines if "(censored)" in line]
    got = dict(part.split(" ")[:2] for part in cens.split(": ", 1)[1].split(", "))
    assert float(got["theta1_deg"]) == pytest.approx(t1, abs=0.05)
    assert float(got["L"]) == pytest.approx(L, rel=0.05)
