"""Tests of granflow.reduce.scaling: the dimensionless views."""

import math

import numpy as np
import xarray as xr

from granflow.model.scene import G
from granflow.reduce import scaling


def _ds(d=0.006, rho=2500.0):
    z = np.arange(4) * d
    t = np.arange(3) * 0.1
    u = lambda un, ln: {"units": un, "long_name": ln}  # noqa: E731
    return xr.Dataset(
        {"vx": ("z", 2.0 * np.ones(4), u("m s-1", "vx")),
         "T": ("z", 0.5 * np.ones(4), u("m2 s-2", "T")),
         "sigma_zz": ("z", 100.0 * np.ones(4), u("Pa", "szz")),
         "shear_rate": ("z", 10.0 * np.ones(4), u("s-1", "gdot")),
         "phi": ("z", 0.6 * np.ones(4), u("1", "phi")),
         "mean_vx": ("time", np.ones(3), u("m s-1", "mean vx")),
         "free_surface": ("time", np.full(3, 10 * d), u("m", "h"))},
        coords={"z": ("z", z, u("m", "z")), "time": ("time", t, u("s", "t"))},
        attrs={"d": d, "density": rho})


def test_scales_match_paper_definitions():
    d, rho = 0.006, 2500.0
    assert scaling.velocity_scale(d) == math.sqrt(G * d)
    assert scaling.temperature_scale(d) == G * d
    assert scaling.stress_scale(d, rho) == rho * G * d
    np.testing.assert_allclose(10.0 / scaling.shear_rate_scale(d), 10.0 * math.sqrt(d / G))
    assert scaling.z_over_d(0.012, d) == 2.0


def test_dimensionless_dataset():
    d, rho = 0.006, 2500.0
    out = scaling.dimensionless(_ds(d, rho))
    np.testing.assert_allclose(out.z_over_d, np.arange(4))
    np.testing.assert_allclose(out.vx, 2.0 / math.sqrt(G * d))
    np.testing.assert_allclose(out["T"], 0.5 / (G * d))
    np.testing.assert_allclose(out.sigma_zz, 100.0 / (rho * G * d))
    np.testing.assert_allclose(out.shear_rate, 10.0 * math.sqrt(d / G))
    np.testing.assert_allclose(out.phi, 0.6)
    np.testing.assert_allclose(out.free_surface, 10.0)
    np.testing.assert_allclose(out.time_over_tau, np.arange(3) * 0.1 / math.sqrt(d / G))
    for v in out.data_vars.values():
        assert v.attrs["units"] == "1" and "scale" in v.attrs and v.attrs["long_name"]
    assert out.vx.attrs["scale"] == "sqrt(g d)"
    # stresses are dropped without a density
    ds = _ds().drop_attrs() if hasattr(xr.Dataset, "drop_attrs") else _ds()
    ds.attrs = {"d": d}
    assert "sigma_zz" not in scaling.dimensionless(ds)


def test_dimensionless_of_depth_profiles(tmp_path):
    from granflow.engine.dump import format_snapshot
    from granflow.reduce.profiles import depth_profiles

    d = 0.006
    z = (np.arange(5) + 0.5) * d
    cols = {"type": np.ones(5), "x": np.full(5, d / 2), "y": np.full(5, d / 2), "z": z,
            "vx": z * 3, "vy": 0 * z, "vz": 0 * z, "radius": np.full(5, d / 2)}
    p = tmp_path / "a.dump"
    p.write_text(format_snapshot(0, cols, [[0, d], [0, d], [0, 6 * d]])
                 + format_snapshot(5, cols, [[0, d], [0, d], [0, 6 * d]]))
    ds = depth_profiles(p, z0=0.0, bin_width=d, density=2500.0, dt=1e-3,
                        steps_per_period=10, samples_per_period=2)
    out = scaling.dimensionless(ds)
    assert set(out.dims) >= {"z_over_d", "phase", "time", "component"}
    np.testing.assert_allclose(out.vx.sel(z_over_d=2.5), 3 * 2.5 * d / math.sqrt(G * d))
    np.testing.assert_allclose(out.shear_rate.sel(z_over_d=2.5), 3 * math.sqrt(d / G))
