"""granflow.open_dataset: every dataset selectable by its physical coordinates, one `sel`
per dataset on small files made by the writers' own functions (test_manual's
writer_datasets), checked against a plain read selected by mask."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from test_manual import ROOT, writer_datasets

import granflow
from granflow.present import manual


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("open")
    writer_datasets(tmp)
    return {name: tmp / "results" / rel for name, rel in manual.DATASETS.items()}


def plain(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as ds:
        return ds.load()


def test_hstop_by_theta_and_gamma(paths):
    raw = plain(paths["hstop.nc"])
    with pytest.raises((KeyError, ValueError)):
        raw.sel(theta=24, gamma=0.21)  # what a plain read cannot do
    ds = granflow.open_dataset(paths["hstop.nc"])
    got = ds.sel(theta=24, gamma=0.21)["h_stop_over_d"]
    mask = np.isclose(raw["theta"], 24) & np.isclose(raw["gamma"], 0.21)
    assert mask.sum() == 1
    assert got.values.ravel().tolist() == raw["h_stop_over_d"].values[mask].tolist()
    assert list(ds.indexes["case"].names) == ["theta", "gamma", "lambda_over_d", "seed"]


def test_sweep_by_theta_and_gamma(paths):
    raw = plain(paths["sweep.nc"])
    got = granflow.open_dataset(paths["sweep.nc"]).sel(theta=20, gamma=4.26)["h"]
    mask = np.isclose(raw["theta"], 20) & np.isclose(raw["gamma"], 4.26)
    assert got.size == int(mask.sum()) == 3
    assert sorted(got.values.tolist()) == sorted(raw["h"].values[mask].tolist())


def test_fits_by_law_and_gamma(paths):
    raw = plain(paths["fits.nc"])
    got = granflow.open_dataset(paths["fits.nc"]).sel(law="eq1", gamma=0.0, height="N")
    mask = (raw["law"].values == "eq1") & np.isclose(raw["gamma"], 0.0) & \
        (raw["height"].values == "N")
    assert got.sizes["fit"] == int(mask.sum()) == 1
    assert float(got["value"].sel(parameter="theta1_deg")[0]) == pytest.approx(
        float(raw["value"].sel(parameter="theta1_deg").values[mask][0]))


def test_phase_by_theta_and_protocol(paths):
    raw = plain(paths["phase.nc"])
    got = granflow.open_dataset(paths["phase.nc"]).sel(theta=19, protocol="rest")
    mask = np.isclose(raw["theta"], 19) & (raw["protocol"].values == "rest")
    assert got.sizes["chain"] == int(mask.sum()) == 2
    assert got["gamma_a"].values.tolist() == raw["gamma_a"].values[mask].tolist()


def test_ladder_by_parameter_and_gamma(paths):
    raw = plain(paths["ladder.nc"])
    got = granflow.open_dataset(paths["ladder.nc"]).sel(parameter="theta1_deg", gamma=0.0,
                                                       variant="")["value"]
    k = list(raw["condition"].values).index("gamma=0, lambda_over_d=3")
    assert str(raw["parameter"].values[k]) == "theta1_deg"
    assert got.values.ravel().tolist() == raw["value"].isel(law=k).values.ravel().tolist()


def test_a_file_it_does_not_index_is_returned_as_read(tmp_path):
    path = tmp_path / "other.nc"
    xr.Dataset({"x": ("t", [1.0, 2.0])}, coords={"t": [0.0, 1.0]}).to_netcdf(path)
    ds = granflow.open_dataset(path)
    assert list(ds.indexes) == ["t"] and ds.sel(t=1.0)["x"].item() == 2.0


#: one README line: granflow.open_dataset("results/<dir>/<file>").sel(<keys>)["<variable>"]
README_SEL = re.compile(r'granflow\.open_dataset\("results/\w+/(\w+\.nc)"\)\.sel\(([^)]*)\)'
                        r'\["(\w+)"\]')


def test_the_readme_selects_each_dataset_by_its_indexed_coordinates(paths):
    """Each README line selects by coordinates the opened dataset indexes, and names a
    variable it has; the same keys at a record's own values select that record."""
    lines = README_SEL.findall((ROOT / "README.md").read_text())
    assert sorted(name for name, _, _ in lines) == sorted(paths), lines
    for name, args, variable in lines:
        ds = granflow.open_dataset(paths[name])
        keys = [a.split("=")[0].strip() for a in args.split(",")]
        assert set(keys) <= set(ds.indexes), (name, keys, sorted(ds.indexes))
        assert variable in ds.data_vars, (name, variable)
        (dim,) = {ds[k].dims[0] for k in keys}
        records = [{k: ds[k].values[i] for k in keys} for i in range(ds.sizes[dim])]
        record = next(r for r in records  # a record's own values, all numbers finite
                      if all(np.isfinite(v) for v in r.values() if isinstance(v, float)))
        assert ds.sel(record)[variable].size >= 1, (name, record)
