"""Every dataset kind the pipeline writes follows the conventions: CF global
attributes, z positive up, the config subset of a scene, units per fitted parameter, a sweep
indexable by its numbers. Checked by hand against CF-1.10 sections 2.6 and 4.3 (the IOOS
checker itself runs in tests/test_cf_compliance.py)."""

from __future__ import annotations

import json
import sys
import types

import numpy as np
import pytest
import xarray as xr
from helpers import synthetic_hstop, synthetic_profiles, synthetic_sweep

from granflow.analysis import fit_store
from granflow.analysis import laws
from granflow.analysis import sweep_fits as analysis
from granflow.core import provenance
from granflow.model import config as gconfig
from granflow.model import sweep as gsweep
from granflow.reduce import collect

DOI = "10.1016/j.powtec.2019.01.080"


def check_cf(ds: xr.Dataset, title_word: str) -> None:
    a = ds.attrs
    assert a["Conventions"] == "CF-1.10"
    assert title_word in a["title"]
    assert DOI in a["references"]
    assert "written by" in a["history"] and a["history"][:2] == "20"  # an ISO UTC time first
    assert "granflow" in a["source"] and "git " in a["source"]
    commit = a["granflow_git_commit"]
    assert commit == "unknown" or (len(commit) == 40 and int(commit, 16) >= 0)
    assert ("dirty" in a["source"]) == bool(a["granflow_git_dirty"])
    if "z" in ds.variables:
        assert ds["z"].attrs["positive"] == "up" and ds["z"].attrs["axis"] == "Z"
        assert ds["z"].attrs["units"] == "m"
    if "time" in ds.variables:  # CF 4.4: "<unit> since <epoch>", the epoch the run's start
        t = ds["time"]
        assert t.attrs["axis"] == "T" and t.attrs["standard_name"] == "time"
        assert t.attrs.get("units", t.encoding.get("units")) == \
            "seconds since 1970-01-01 00:00:00"
        assert "the run's start" in t.attrs["comment"]
    check_cf_details(ds)


def check_cf_details(ds: xr.Dataset) -> None:
    """Issue 24.9, by hand: no _FillValue on a coordinate (as read back: its encoding), no
    units on text, a numeric global attribute of ATTRIBUTE_UNITS with its <name>_units."""
    from granflow.core.provenance import ATTRIBUTE_UNITS
    for name in ds.coords:
        assert "_FillValue" not in ds[name].encoding, name
    for name in ds.variables:
        v = ds[name]
        if v.dtype.kind in "OSU":
            assert "units" not in v.attrs, name
    for key, unit in ATTRIBUTE_UNITS.items():
        if key in ds.attrs:
            assert ds.attrs[f"{key}_units"] == unit, key


def test_profiles_nc_carries_cf_and_its_config_subset(tmp_path, monkeypatch, root):
    cfg = gconfig.load(root / "config" / "config.yaml")
    point = gsweep.points(cfg)[0]
    # the reduce rule passes the scene's config subset (params: config_subset)
    monkeypatch.setattr(sys.modules["__main__"], "snakemake",
                        types.SimpleNamespace(config=cfg, rule="reduce_profiles"), raising=False)
    ds = synthetic_profiles(24.0, 12500, 0.0)
    scene = gsweep.scene(cfg, point).to_dict()
    ds.attrs.update(provenance.attrs({"scene_name": point.name, "liggghts_version":
                                      "LIGGGHTS-PUBLIC 3.8.0", "scene": scene},
                                     gsweep.scene_config_subset(cfg, point.name)))
    provenance.write_dataset(ds, tmp_path / "profiles.nc")
    with xr.open_dataset(tmp_path / "profiles.nc") as back:
        check_cf(back, "profiles")
        assert back.attrs["source"].startswith("LIGGGHTS-PUBLIC 3.8.0; granflow")
        assert "snakemake rule reduce_profiles" in back.attrs["history"]
        sub = json.loads(back.attrs["config"])
        assert sub["grid_row"]["id"] == point.row and sub["material"]["d"] == 0.006
        assert sub["timing"] == cfg["timing"] and sub["fidelity"] == "quick"
        # one N: the config's N (the name's), the beads simulated beside it
        assert f"/N~{back.attrs['N']}/" in point.name and back.attrs["N"] == point.n_paper
        assert back.attrs["n_beads"] == point.n < point.n_paper
    assert "Conventions" not in ds.attrs  # the caller's dataset is not changed
    with xr.open_dataset(tmp_path / "profiles.nc", **provenance.READ_TIMES) as back:
        assert back["time"].values.tolist() == ds["time"].values.tolist()  # seconds, floats


def test_history_appends_a_line_per_write(tmp_path):
    ds = xr.Dataset({"a": ("x", np.arange(3.0))}, attrs={"history": "made by hand"})
    provenance.write_dataset(ds, tmp_path / "a.nc")
    with xr.open_dataset(tmp_path / "a.nc") as back:
        lines = back.attrs["history"].splitlines()
    assert lines[0] == "made by hand" and "a.nc written by" in lines[1]
    assert "LIGGGHTS (version not recorded)" in back.attrs["source"]


def test_sweep_nc_cf_and_indexable_by_numbers(tmp_path):
    path = collect.write_sweep(synthetic_sweep(), tmp_path / "sweep.nc")
    with xr.open_dataset(path) as ds:
        check_cf(ds, "sweep")
        raw = ds.load()
    # the README's two lines
    ds = xr.open_dataset(path).set_index(scene=["theta", "N", "gamma", "lambda_over_d"])
    at24 = ds.sel(theta=24)
    assert set(at24["gamma"].values) == {0.0, 0.021, 0.21}
    one = ds.sel(theta=20, gamma=4.26)
    h = float(raw["h"].values[list(raw["scene"].values).index(str(one["scene_name"].values[0]))])
    assert float(one["h"].values[0]) == h
    ds.close()
    # one N: the scene named N~12500 is Table 2's N = 12500; the beads it simulates on its
    # 8d x 8d base are the separate n_beads = 400
    same = collect.open_sweep(path, index=True).sel(theta=24, N=12500)
    assert same.sizes["scene"] == 1 and str(same["scene_name"].values[0]).startswith(
        "theta~24/N~12500/")
    assert int(same["n_beads"].values[0]) == 400
    two = collect.open_sweep(path, index=True).sel(theta=20, N=62500)
    assert two.sizes["scene"] == 3 and set(two["gamma"].values) == {2.13, 4.26, 6.4}


def test_fits_nc_units_per_parameter(tmp_path):
    sweep, hstop = synthetic_sweep(), synthetic_hstop()
    prov = json.dumps({"s": {"liggghts_version": "LIGGGHTS-PUBLIC 3.8.0"}})
    fit_store.write_fits(analysis.analyse(sweep, hstop), str(tmp_path / "fits.csv"),
                        str(tmp_path / "fits.nc"), attrs={"scene_provenance": prov})
    with xr.open_dataset(tmp_path / "fits.nc") as ds:
        check_cf(ds, "fits")
        assert ds.attrs["source"].startswith("LIGGGHTS-PUBLIC 3.8.0;")
        units = {str(p): str(u) for p, u in zip(ds["parameter"].values, ds["units"].values)}
        meaning = {str(p): str(m) for p, m in zip(ds["parameter"].values,
                                                   ds["unit_meaning"].values)}
    assert units["theta1_deg"] == units["theta2_deg"] == "degree"
    assert units["L"] == units["Gamma_c"] == units["kappa"] == "1"
    assert "bead diameters" in meaning["L"] and "1/d" in meaning["kappa"]


@pytest.mark.parametrize("name, word", [("hstop.nc", "h_stop"), ("convergence.nc",
                                                                  "convergence")])
def test_other_datasets_carry_cf(tmp_path, name, word):
    ds = synthetic_hstop() if name == "hstop.nc" else xr.Dataset({"err": ("k", [0.1, 0.2])})
    provenance.write_dataset(ds, tmp_path / name)
    with xr.open_dataset(tmp_path / name) as back:
        check_cf(back, word)


def test_parameter_units_known_answers():
    assert laws.parameter_units("theta_c_deg") == ("degree", "angle")
    assert laws.parameter_units("xi_over_d")[0] == "1"
    assert "sqrt(g d)" in laws.parameter_units("vs_over_sqrt_gd")[1]
    assert laws.parameter_units("alpha") == ("1", "dimensionless number")


def test_title_follows_the_file_kind_not_a_merged_input(tmp_path):
    """profiles.nc merges the segments' time series: their title must not stay."""
    ts = xr.Dataset({"other_series": ("t_other", [0.1, 0.2])})
    provenance.write_dataset(ts, tmp_path / "seg0001.ts.nc")
    with xr.open_dataset(tmp_path / "seg0001.ts.nc") as back:
        assert back.attrs["title"] == "granflow scene: time series of one run segment"
        merged = synthetic_profiles(24.0, 12500, 0.0).merge(back.load(),
                                                            combine_attrs="drop_conflicts")
    provenance.write_dataset(merged, tmp_path / "profiles.nc")
    with xr.open_dataset(tmp_path / "profiles.nc") as out:
        assert out.attrs["title"] == provenance.TITLES["profiles.nc"]
        assert out.attrs["history"].splitlines()[-1].split(": ", 1)[1].startswith(
            "profiles.nc written by")
