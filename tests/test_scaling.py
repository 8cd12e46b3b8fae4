"""Tests of granflow.reduce.scaling: the dimensionless views."""


import numpy as np
import pytest
import xarray as xr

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


# The paper's beads: d = 6 mm, rho = 2500 kg/m^3, g = 9.81 m/s^2. By hand:
#   g d           = 9.81 x 0.006            = 0.05886 m^2/s^2   (temperature unit)
#   sqrt(g d)     = sqrt(0.05886)           = 0.242611 m/s      (0.242611^2 = 0.058860)
#   rho g d       = 2500 x 0.05886          = 147.15 Pa
#   sqrt(g / d)   = sqrt(9.81 / 0.006)      = sqrt(1635) = 40.4351 1/s
#   sqrt(d / g)   = 1 / 40.4351             = 0.0247310 s
def test_scales_of_the_paper_beads():
    d, rho = 0.006, 2500.0
    assert scaling.temperature_scale(d) == pytest.approx(0.05886, rel=1e-12)
    assert scaling.velocity_scale(d) == pytest.approx(0.242611, rel=1e-6)
    assert scaling.stress_scale(d, rho) == pytest.approx(147.15, rel=1e-12)
    assert scaling.shear_rate_scale(d) == pytest.approx(40.4351, rel=1e-6)
    assert scaling.time_scale(d) == pytest.approx(0.0247310, rel=1e-5)
    assert scaling.z_over_d(0.012, d) == pytest.approx(2.0)


@pytest.mark.parametrize("d", [1e-4, 0.006, 0.3])
def test_scales_are_one_consistent_unit_system(d):
    """Independent of the formulas' spelling: velocity^2 = temperature, a velocity per length
    is a shear rate, shear rate x time = 1, stress = density x temperature, and on the Moon
    (g = 1.62 m/s^2) a velocity unit is sqrt(9.81 / 1.62) = 2.4608 times smaller."""
    v, t_unit = scaling.velocity_scale(d), scaling.time_scale(d)
    assert v ** 2 == pytest.approx(scaling.temperature_scale(d), rel=1e-12)
    assert v / d == pytest.approx(scaling.shear_rate_scale(d), rel=1e-12)
    assert scaling.shear_rate_scale(d) * t_unit == pytest.approx(1.0, rel=1e-12)
    assert d / t_unit == pytest.approx(v, rel=1e-12)
    assert scaling.stress_scale(d, 2500.0) == pytest.approx(2500.0 * v ** 2, rel=1e-12)
    assert v / scaling.velocity_scale(d, g=1.62) == pytest.approx(2.4608, rel=1e-4)
    # four times the bead: twice the velocity and time units, four times the temperature
    assert scaling.velocity_scale(4 * d) == pytest.approx(2 * v, rel=1e-12)
    assert scaling.time_scale(4 * d) == pytest.approx(2 * t_unit, rel=1e-12)
    assert scaling.temperature_scale(4 * d) == pytest.approx(4 * v ** 2, rel=1e-12)


def test_dimensionless_dataset():
    d, rho = 0.006, 2500.0
    out = scaling.dimensionless(_ds(d, rho))
    # by hand from the units of test_scales_of_the_paper_beads:
    #   vx 2 m/s / 0.242611 = 8.24366; T 0.5 / 0.05886 = 8.49473; sigma 100 / 147.15 = 0.679579
    #   shear rate 10 x 0.0247310 = 0.247310; t = 0.1 s / 0.0247310 = 4.04351 per sample
    np.testing.assert_allclose(out.z_over_d, [0, 1, 2, 3])
    np.testing.assert_allclose(out.vx, 8.24366, rtol=1e-6)
    np.testing.assert_allclose(out["T"], 8.49473, rtol=1e-6)
    np.testing.assert_allclose(out.sigma_zz, 0.679579, rtol=1e-6)
    np.testing.assert_allclose(out.shear_rate, 0.247310, rtol=1e-5)
    np.testing.assert_allclose(out.phi, 0.6)
    np.testing.assert_allclose(out.free_surface, 10.0)
    np.testing.assert_allclose(out.time_over_tau, [0, 4.04351, 8.08703], rtol=1e-6)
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
    # vx = 3 z: at z = 2.5 d = 0.015 m, vx = 0.045 m/s / 0.242611 = 0.185482; the shear rate
    # is 3 1/s everywhere, x 0.0247310 s = 0.0741929
    np.testing.assert_allclose(out.vx.sel(z_over_d=2.5), 0.185482, rtol=1e-5)
    np.testing.assert_allclose(out.shear_rate.sel(z_over_d=2.5), 0.0741929, rtol=1e-5)


def test_froude_similar_piles_have_one_dimensionless_profile():
    """Two piles that differ only by the bead size (d and 4d) at the same Froude scaling --
    velocities x 2, temperature and stresses x 4, shear rates / 2, times x 2, heights x 4 --
    are one and the same pile in the paper's units: ``dimensionless`` cannot tell them apart."""
    small, big = _ds(d=0.006), _ds(d=0.024)  # heights (z, free_surface) are in d already
    for name, factor in (("vx", 2.0), ("mean_vx", 2.0), ("T", 4.0), ("sigma_zz", 4.0),
                         ("shear_rate", 0.5)):
        big[name] = big[name] * factor
        big[name].attrs = small[name].attrs
    big = big.assign_coords(time=big.time * 2.0)
    a, b = scaling.dimensionless(small), scaling.dimensionless(big)
    for name in ("vx", "mean_vx", "T", "sigma_zz", "shear_rate", "phi", "free_surface"):
        np.testing.assert_allclose(b[name].values, a[name].values, rtol=1e-12, err_msg=name)
    np.testing.assert_allclose(b.z_over_d, a.z_over_d, rtol=1e-12)
    np.testing.assert_allclose(b.time_over_tau, a.time_over_tau, rtol=1e-12)
