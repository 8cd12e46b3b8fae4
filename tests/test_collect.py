"""granflow.reduce.collect: the sweep dataset from profiles datasets (synthetic, built by
tests/helpers.py from the paper's laws, and of a tiny LIGGGHTS run made here)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from helpers import C3D, D, PHI_MAX, RHO, synthetic_profiles, synthetic_sweep, tiny_scene

from granflow.model.scene import paper_n
from granflow.reduce import collect
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, simulate


# ------------------------------------------------------------------------------- tests
def test_scalars_follow_their_definitions():
    ds = synthetic_profiles(28.0, 37500, 0.0, noise=0.0)
    s = collect.scene_scalars(ds)
    assert s["h_source"] == "free_surface"
    assert s["h_over_d"] == pytest.approx(15.0, rel=1e-2)
    # v_s is the profile's v_x at the free surface (the synthetic profile reaches its v_s
    # there), no longer the mean of the top 2d (kept as v_s_top2d)
    h = s["h"]
    assert s["v_s"] == pytest.approx(float(ds["vx"].max()), rel=1e-2)
    assert s["v_s_top2d"] == pytest.approx(float(ds["surface_vx"][0]), rel=1e-9)
    up = (ds["z"].values > 0) & (ds["z"].values <= h)
    rho, vx = ds["density"].values[up], ds["vx"].values[up]
    assert s["v_mean"] == pytest.approx(np.sum(rho * vx) / np.sum(rho))
    assert s["phi_bulk"] == pytest.approx(PHI_MAX - C3D * (28 - 20.92), rel=1e-9)
    assert s["steady"] == 1 and s["n_window_samples"] == 40


@pytest.mark.parametrize("h_over_d", [5.0, 6.3, 8.0, 15.0, 25.0, 45.0])
@pytest.mark.parametrize("bin_over_d", [0.5, 0.25])
def test_bagnold_profile_gives_three_fifths(h_over_d, bin_over_d):
    """Eq. 4 with a soft free surface (phi falls linearly to 0 over h +- d/2, so h is the
    half-density height): v/v_s = 3/5 within 2 % for any h >= 5d (the old v_s, the mean of
    the top 2d, made v/v_s = 1 for h <= 2d and ~0.7 at 5d)."""
    zd = np.arange(-2.0 + bin_over_d / 2, h_over_d + 3.0, bin_over_d)
    h = h_over_d
    phi = 0.58 * np.clip((h + 0.5 - zd) / 1.0, 0.0, 1.0)
    phi = np.where(zd <= 0, 0.3, phi)
    vx = 1.7 * (h ** 1.5 - np.clip(h - np.clip(zd, 0, None), 0, None) ** 1.5)
    vx = np.where(phi > 0, vx, np.nan)
    out = collect.surface_and_mean_velocity(zd * D, RHO * phi, vx, h * D)
    # linear interpolation across the kink of the profile at h: within a percent
    assert out["v_s"] == pytest.approx(1.7 * h ** 1.5, rel=1e-2)
    assert out["v_mean"] / out["v_s"] == pytest.approx(0.6, rel=0.02)


def test_h_from_phi_without_time_series():
    ds = synthetic_profiles(24.0, 37500, 0.0, noise=0.0).drop_dims("time")
    s = collect.scene_scalars(ds)
    assert s["h_source"] == "phi"
    assert s["h_over_d"] == pytest.approx(15.0, abs=1.0)
    assert math.isfinite(s["v_s"])


def test_collect_stacks_scenes_on_a_common_grid_with_units():
    a = synthetic_profiles(24.0, 12500, 0.0, noise=0.0)
    b = synthetic_profiles(20.0, 62500, 2.13, kind="exponential", steady=False, noise=0.0)
    sw = collect.collect([a, b], points={a.attrs["scene_name"]: {"regime": "gravity",
                                                                  "row": "g24a",
                                                                  "n_paper": 12500}})
    assert sw.sizes["scene"] == 2 and sw.sizes["phase"] == 4
    assert list(sw["regime"].values) == ["gravity", "vibration"]
    assert list(sw["row"].values) == ["g24a", ""]
    assert list(sw["n_paper"].values) == [12500, 62500]   # second from the base area
    assert list(sw["steady"].values) == [1, 0]
    assert "not steady" in str(sw["steady_reason"].values[1])
    for v in sw.data_vars:  # numbers carry units, text none (CF)
        assert ("units" in sw[v].attrs) == (sw[v].dtype.kind in "fiu"), v
    for c in ("theta", "N", "gamma", "lambda_over_d", "seed", "z", "z_over_d"):
        assert "units" in sw[c].attrs, c
    for c in ("regime", "row", "scene"):
        assert "units" not in sw[c].attrs, c
    # one meaning of N: the paper's; the simulated count is n_beads
    assert list(sw["N"].values) == [12500, 62500]
    assert list(sw["n_beads"].values) == [a.attrs["n_particles"], b.attrs["n_particles"]]
    assert list(sw["seed"].values) == [1, 1]

    # exact on shared bin centres, NaN above the thinner pile's bins
    za = a["z"].values
    got = sw["vx"].isel(scene=0).sel(z=za, method="nearest").values
    np.testing.assert_allclose(got, a["vx"].values, rtol=1e-9, atol=1e-12)
    assert np.isnan(sw["vx"].isel(scene=0).values[-1])
    assert np.isfinite(sw["vx"].isel(scene=1).values[-1])
    assert "time" not in sw.dims
    assert json.loads(sw.attrs["scene_provenance"])[b.attrs["scene_name"]]["steady"] == 0


def test_refuses_empty_and_mixed_d():
    with pytest.raises(ValueError, match="no profiles"):
        collect.collect([])
    a = synthetic_profiles(24.0, 12500, 0.0)
    b = synthetic_profiles(28.0, 12500, 0.0)
    b.attrs["d"] = 0.003
    with pytest.raises(ValueError, match="different bead diameters"):
        collect.collect([a, b])


def test_write_and_read_back(tmp_path):
    sw = synthetic_sweep(unsteady=(1,))
    path = collect.write_sweep(sw, tmp_path / "sweep.nc")
    back = collect.open_sweep(path)
    assert back.sizes["scene"] == 18
    assert str(back["steady_reason"].values[1]).startswith("not steady")
    xr.testing.assert_allclose(back["h_over_d"], sw["h_over_d"])


@pytest.mark.liggghts
def test_collect_a_real_run(tmp_path):
    """A tiny LIGGGHTS run (600 beads on 8d x 8d at 24 deg) reduced by reduce_run into the
    layout of results/scenes and collected: the scene's name, coordinates and the paper's N
    come from the files, the bulk packing is a dense pile's, the height of the free surface
    (from the beads' positions over time) is that of the beads above the bed top packed at
    the bulk fraction, and the profiles are the file's own."""
    scene = tiny_scene(n_particles=600)
    # the name carries the paper's N (18750 on 20d x 100d), the profiles n_beads = 600 too
    name = f"theta~24/N~{paper_n(600, scene.box)}/gamma~0/dl~0.333"
    run = tmp_path / "run"
    manifest = simulate(scene, run, scene_name=name, controller=FixedController(0.0),
                        log=lambda line: None)
    out = tmp_path / "scenes" / name / "profiles.nc"
    out.parent.mkdir(parents=True)
    bin_over_d = 0.5
    reduce_run(run / "manifest.json", out, bin_width_over_d=bin_over_d)
    with xr.open_dataset(out) as ds:
        assert (ds.attrs["N"], ds.attrs["n_beads"]) == (18750, 600)
    sw = collect.collect_files([out])
    assert list(sw["scene"].values) == [name]
    assert float(sw["theta"][0]) == 24.0 and float(sw["gamma"][0]) == 0.0
    assert int(sw["n_beads"][0]) == 600 and int(sw["N"][0]) == paper_n(600, scene.box)
    assert int(sw["n_paper"][0]) == int(sw["N"][0])
    assert float(sw["lambda_over_d"][0]) == 3.0 and str(sw["regime"][0].values) == "gravity"
    assert int(sw["steady"][0]) == int(bool(manifest["steady"])) == 0
    phi_bulk, h = float(sw["phi_bulk"][0]), float(sw["h_over_d"][0])
    assert 0.55 < phi_bulk < 0.65
    assert str(sw["h_source"][0].values) == "free_surface"
    with xr.open_dataset(out) as ds:
        zd, phi = ds["z_over_d"].values, ds["phi"].values
        h_packed = float(np.nansum(phi[zd > 0]) * bin_over_d / phi_bulk)
        got = sw["phi"].isel(scene=0).sel(z=ds["z"].values, method="nearest").values
        np.testing.assert_allclose(got, phi, rtol=1e-9, equal_nan=True)
    assert h == pytest.approx(h_packed, rel=0.05)
    # below the paper's N <-> h/d (7.5d here): some beads fill the bed's gaps under its top
    assert 0.6 * scene.nominal_height_over_d() < h < scene.nominal_height_over_d()
    assert np.isfinite(float(sw["v_s"][0])) and np.isfinite(float(sw["v_mean"][0]))
    back = collect.open_sweep(collect.write_sweep(sw, tmp_path / "sweep.nc"))
    xr.testing.assert_allclose(back["h_over_d"], sw["h_over_d"])


def test_scene_names_from_run_directories_carry_tag_and_seed():
    from pathlib import Path
    name = collect._scene_name_from_path(Path(
        "results/scenes/theta~24/N~12500/gamma~0/dl~0.333/p~0123abcd/seed~2/profiles.nc"))
    assert name == "theta~24/N~12500/gamma~0/dl~0.333/p~0123abcd/seed~2"
    assert collect._scene_name_from_path(Path(
        "results/scenes/theta~24/N~12500/gamma~0/dl~0.333/profiles.nc")) == \
        "theta~24/N~12500/gamma~0/dl~0.333"
