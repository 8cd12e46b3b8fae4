"""Known-answer tests of granflow.reduce.profiles on synthetic dumps."""

import numpy as np
import pytest
import xarray as xr
from xarray.testing import assert_allclose

from granflow.engine.dump import CONTACT_COLUMNS, format_snapshot
from granflow.reduce.profiles import depth_profiles, free_surface_height, slice_volumes, time_series

D = 0.006
RHO = 2500.0
M = RHO * np.pi / 6 * D ** 3
G = 9.81
NAMES = ("type", "x", "y", "z", "vx", "vy", "vz", "radius")


def lattice(nx, ny, nz, a=D, z_start=0.0):
    """Simple cubic lattice of spheres of diameter D, spacing a, layers at z_start+(k+1/2)a."""
    i, j, k = np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij")
    x, y, z = ((i.ravel() + 0.5) * a, (j.ravel() + 0.5) * a,
               z_start + (k.ravel() + 0.5) * a)
    return x, y, z, [[0, nx * a], [0, ny * a], [z_start - D, z_start + nz * a + D]]


def atoms(x, y, z, vx=0.0, vy=0.0, vz=0.0, typ=1, radius=D / 2):
    n = len(x)
    b = lambda v: np.broadcast_to(np.asarray(v, float), (n,))  # noqa: E731
    return {"type": b(typ), "x": x, "y": y, "z": z, "vx": b(vx), "vy": b(vy), "vz": b(vz),
            "radius": b(radius)}


def write(path, snaps, local=False):
    path.write_text("".join(format_snapshot(t, c, box, local=local, fmt="%.12g")
                            for t, c, box in snaps))
    return path


def test_slices_sum_to_sphere_volume():
    rng = np.random.default_rng(1)
    zc, r = rng.uniform(-0.05, 0.05, 200), rng.uniform(0.001, 0.01, 200)
    bins, vol = slice_volumes(zc, r, 0.003, 0.0017)
    np.testing.assert_allclose(vol.sum(axis=1), 4 / 3 * np.pi * r ** 3, rtol=1e-12)
    assert (vol >= -1e-20).all()
    # a sphere centred on a bin edge puts half its volume on each side
    bins, vol = slice_volumes(np.array([0.01]), np.array([0.002]), 0.0, 0.01)
    half = np.bincount(bins.ravel() - bins.min(), vol.ravel())
    np.testing.assert_allclose(half, [2 / 3 * np.pi * 0.002 ** 3] * 2, rtol=1e-12)


def test_simple_cubic_lattice_phi(tmp_path):
    x, y, z, box = lattice(4, 4, 8)
    p = write(tmp_path / "a.dump", [(0, atoms(x, y, z), box)])
    ds = depth_profiles(p, z0=0.0, bin_width=D / 4, density=RHO, dt=1e-5, time_series=False)
    # any whole lattice period averages to pi/6
    bulk = ds.phi.sel(z=slice(D, 7 * D)).coarsen(z=4).mean()
    np.testing.assert_allclose(bulk, np.pi / 6, rtol=1e-10)
    assert ds.z.attrs["units"] == "m" and ds.phi.attrs["long_name"]
    np.testing.assert_allclose(ds.z_over_d, ds.z / D)
    # bins misaligned with the layers: still pi/6 per period-wide bin
    ds = depth_profiles(p, z0=0.0013, bin_width=D, density=RHO, dt=1e-5, time_series=False)
    np.testing.assert_allclose(ds.phi.sel(z=slice(D, 6 * D)), np.pi / 6, rtol=1e-10)
    # total solid volume conserved
    np.testing.assert_allclose(ds.phi.sum() * 16 * D ** 2 * D, len(z) * np.pi / 6 * D ** 3)


@pytest.mark.parametrize("field", ["linear", "bagnold"])
def test_velocity_profiles_recovered(tmp_path, field):
    x, y, z, box = lattice(3, 3, 20)
    h = 20 * D
    v = {"linear": lambda z: 7.0 * z,
         "bagnold": lambda z: 0.5 / h ** 1.5 * (h ** 1.5 - (h - z) ** 1.5)}[field]
    dv = {"linear": lambda z: 7.0 + 0 * z,
          "bagnold": lambda z: 0.75 / h ** 1.5 * (h - z) ** 0.5}[field]
    p = write(tmp_path / "a.dump", [(0, atoms(x, y, z, vx=v(z)), box),
                                    (10, atoms(x, y, z, vx=v(z)), box)])
    ds = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, time_series=False)
    ds = ds.sel(z=slice(0, h))
    expect = xr.DataArray(v(ds.z.values), coords={"z": ds.z})
    assert_allclose(ds.vx.drop_vars("z_over_d"), expect, rtol=1e-9)
    np.testing.assert_allclose(ds.T, 0, atol=1e-12)
    inner = ds.shear_rate.isel(z=slice(1, -1))
    zi = inner.z.values  # second-order centred difference of the exact profile
    np.testing.assert_allclose(inner, (v(zi + D) - v(zi - D)) / (2 * D), rtol=1e-8)
    np.testing.assert_allclose(inner[:10], dv(zi[:10]), rtol=2e-3)
    assert ds.shear_rate.attrs["units"] == "s-1"


def test_gaussian_fluctuations_give_temperature(tmp_path):
    rng = np.random.default_rng(7)
    x, y, z, box = lattice(10, 10, 6)
    s = 0.05
    snaps = [(t, atoms(x, y, z, vx=0.3 + 2 * z + rng.normal(0, s, len(z)),
                       vy=rng.normal(0, s, len(z)), vz=rng.normal(0, s, len(z))), box)
             for t in range(0, 400, 20)]
    p = write(tmp_path / "a.dump", snaps)
    ds = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, time_series=False)
    ds = ds.sel(z=slice(0, 6 * D))
    n = 100 * len(snaps)  # samples per bin
    np.testing.assert_allclose(ds.T, 3 * s ** 2, rtol=5 * np.sqrt(2 / (3 * n)))
    np.testing.assert_allclose(ds.vx, 0.3 + 2 * ds.z, atol=5 * s / np.sqrt(n))
    # kinetic normal stress rho phi <dv_x^2>, compression positive
    np.testing.assert_allclose(ds.sigma_xx, RHO * np.pi / 6 * s ** 2,
                               rtol=5 * np.sqrt(2 / n))
    assert ds.attrs["n_samples"] == len(snaps)


def test_vibration_wave_phase_resolved(tmp_path):
    A, kappa, k = 0.2, 0.15 / D, 0.3 / D  # vy = A exp(-kappa z) cos(omega t - k z)
    P, S = 400, 4
    x, y, z, box = lattice(2, 2, 12)
    snaps = []
    for t in range(0, 3 * P, P // S):
        vy = A * np.exp(-kappa * z) * np.cos(2 * np.pi * t / P - k * z)
        snaps.append((t, atoms(x, y, z, vx=1.0, vy=vy), box))
    p = write(tmp_path / "a.dump", snaps)
    ds = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, steps_per_period=P,
                        samples_per_period=S)
    ds = ds.sel(z=slice(0, 12 * D))
    np.testing.assert_allclose(ds.phase, [0, np.pi / 2, np.pi, 3 * np.pi / 2])
    assert list(ds.n_phase_samples.values) == [3, 3, 3, 3]
    zz = ds.z.values
    expect = A * np.exp(-kappa * zz)[None, :] * np.cos(ds.phase.values[:, None] - k * zz)
    np.testing.assert_allclose(ds.vy_phase.transpose("phase", "z"), expect, atol=1e-9)
    np.testing.assert_allclose(ds.vy_amplitude, A * np.exp(-kappa * zz), rtol=1e-8)
    slope = np.polyfit(ds.z_over_d, np.log(ds.vy_amplitude), 1)[0]
    np.testing.assert_allclose(-slope, kappa * D, rtol=1e-8)
    lag = np.angle(np.exp(1j * (ds.vy_lag.values - k * zz)))
    np.testing.assert_allclose(lag, 0, atol=1e-8)


def _column(n, a=D):
    """A vertical column of n touching beads at rest in a periodic a x a box, with contacts."""
    z = (np.arange(n) + 0.5) * a
    x = np.full(n, a / 2)
    box = [[0, a], [0, a], [0, (n + 1) * a]]
    ids = np.arange(1, n + 1)  # flowing beads, no bed
    f = (n - 1 - np.arange(n - 1)) * M * G  # on the upper bead of each pair: weight above
    c = {"x1": x[1:], "y1": x[1:], "z1": z[1:], "x2": x[:-1], "y2": x[:-1], "z2": z[:-1],
         "id1": ids[1:], "id2": ids[:-1], "periodic": 0 * f, "fx": 0 * f, "fy": 0 * f, "fz": f}
    return x, z, box, c


def test_contact_stress_of_a_resting_column(tmp_path):
    n = 10
    x, z, box, c = _column(n)
    pa = write(tmp_path / "a.dump", [(0, atoms(x, x, z), box)])
    pc = write(tmp_path / "a.contacts",
               [(0, {f"c_cpl[{i + 1}]": c[k] for i, k in enumerate(CONTACT_COLUMNS)}, box)],
               local=True)
    ds = depth_profiles(pa, pc, z0=0.0, bin_width=D / 2, density=RHO, dt=1e-5,
                        time_series=False)
    inner = ds.sel(z=slice(D / 2, (n - 0.5) * D))
    # sigma_zz = weight of the beads above the height / area (compression positive)
    above = np.ceil(inner.z.values / D - 0.5)  # beads with centre above z
    np.testing.assert_allclose(inner.sigma_zz, (n - above) * M * G / D ** 2, rtol=1e-9)
    np.testing.assert_allclose(ds.sigma_xz, 0, atol=1e-12)
    assert ds.attrs["n_contact_samples"] == 1
    # momentum balance over the column: integral of sigma_zz dz = sum f l / A
    np.testing.assert_allclose((ds.sigma_zz * D / 2).sum(), (c["fz"] * D).sum() / D ** 2)


def test_contact_with_bed_bead_counts_flowing_side_only(tmp_path):
    lam, delta = 3 * D, 0.2 * D
    zf = 0.5 * D  # flowing bead; its contact point with the bed is at zf - (r - delta/2)
    zb = zf - (D / 2 + lam / 2 - delta)
    box = [[0, D], [0, D], [-lam, 3 * D]]
    W = 5 * M * G
    # bed bead listed first: the force is on particle 1 (the bed), i.e. -W on the flowing one
    c = {"x1": [D / 2], "y1": [D / 2], "z1": [zb], "x2": [D / 2], "y2": [D / 2], "z2": [zf],
         "id1": [1], "id2": [2], "periodic": [0], "fx": [0.0], "fy": [0.0], "fz": [-W]}
    pa = write(tmp_path / "a.dump",
               [(0, atoms(np.array([D / 2, D / 2]), np.array([D / 2, D / 2]),
                          np.array([zb, zf]), typ=np.array([2, 1]),
                          radius=np.array([lam / 2, D / 2])), box)])
    pc = write(tmp_path / "a.contacts", [(0, c, box)], local=True)
    ds = depth_profiles(pa, pc, z0=0.0, bin_width=D / 10, density=RHO, dt=1e-5, bed_type=2,
                        n_bed=1, bed_diameter=lam, d=D, time_series=False)
    s = ds.sigma_zz.sel(z=slice(0, D))
    expect = np.where((s.z > 0.1 * D) & (s.z < 0.5 * D), W / D ** 2, 0.0)
    np.testing.assert_allclose(s, expect, atol=1e-9 * W / D ** 2)
    # the bed bead is not in phi: only the flowing bead's volume
    np.testing.assert_allclose(ds.phi.sum() * D ** 3 / 10, np.pi / 6 * D ** 3)
    # same contact with the flowing bead as particle 1
    c2 = {"x1": [D / 2], "y1": [D / 2], "z1": [zf], "x2": [D / 2], "y2": [D / 2], "z2": [zb],
          "id1": [2], "id2": [1], "periodic": [0], "fx": [0.0], "fy": [0.0], "fz": [W]}
    pc2 = write(tmp_path / "b.contacts", [(0, c2, box)], local=True)
    ds2 = depth_profiles(pa, pc2, z0=0.0, bin_width=D / 10, density=RHO, dt=1e-5,
                         bed_type=2, n_bed=1, bed_diameter=lam, d=D, time_series=False)
    assert_allclose(ds2.sigma_zz, ds.sigma_zz)


def test_contact_across_periodic_boundary_same_as_interior(tmp_path):
    L = 10 * D
    box = [[0, L], [0, L], [0, 4 * D]]
    f = np.array([-2.0, 0.3, -1.5])  # on particle 1
    off = np.array([0.8, 0.4, 0.3]) * D  # branch 1 - 2

    def contacts(p2):
        p1 = p2 + off
        wrapped = p1.copy()
        wrapped[:2] %= L
        return {"x1": [wrapped[0]], "y1": [wrapped[1]], "z1": [p1[2]], "x2": [p2[0]],
                "y2": [p2[1]], "z2": [p2[2]], "id1": [1], "id2": [2], "periodic": [1],
                "fx": [f[0]], "fy": [f[1]], "fz": [f[2]]}

    xs, zs = np.array([L / 2, L / 2 + off[0]]), np.array([D, D + off[2]])
    pa = write(tmp_path / "a.dump", [(0, atoms(xs, xs, zs), box)])
    res = []
    for p2, name in ((np.array([L / 2, L / 2, D]), "interior"),
                     (np.array([L - 0.2 * D, L - 0.1 * D, D]), "wrapped"),
                     (np.array([L - 0.2 * D, L - 0.1 * D, D]) - [L, 0, 0], "image")):
        c = contacts(p2)
        if name == "image":  # partner given at its image position instead of wrapped
            c["x1"] = [p2[0] + off[0]]
        pc = write(tmp_path / f"{name}.contacts", [(0, c, box)], local=True)
        res.append(depth_profiles(pa, pc, z0=0.0, bin_width=D / 8, density=RHO, dt=1e-5,
                                  time_series=False))
    assert_allclose(res[1], res[0])
    assert_allclose(res[2], res[0])
    np.testing.assert_allclose((res[0].sigma_xz * L * L * D / 8).sum(), -f[0] * off[2])
    np.testing.assert_allclose((res[0].contact_stress.sel(component="xx") * L * L * D / 8
                                ).sum(), f[0] * off[0])


def test_repeated_timestep_and_column_order(tmp_path):
    rng = np.random.default_rng(3)
    x, y, z, box = lattice(3, 3, 5)
    snaps = [(t, atoms(x, y, z, vx=rng.normal(1, 0.1, len(z)), vy=rng.normal(0, .1, len(z))),
              box) for t in (0, 10, 20, 30)]
    ref = depth_profiles(write(tmp_path / "ref.dump", snaps), z0=0.0, bin_width=D / 2,
                         density=RHO, dt=1e-5)
    # two segments, the second starting with a (different) copy of t=20
    dup = (20, atoms(x, y, z, vx=100.0), box)
    a = write(tmp_path / "seg0001.dump", snaps[:3])
    b = write(tmp_path / "seg0002.dump", [dup, snaps[3]])
    seg = depth_profiles([a, b], z0=0.0, bin_width=D / 2, density=RHO, dt=1e-5)
    assert seg.attrs["n_samples"] == 4
    assert_allclose(seg, ref)
    # permuted columns plus an id column
    perm = [(t, {"id": np.arange(len(c["x"])) + 1,
                 **{k: c[k] for k in ("radius", "vz", "z", "type", "vx", "x", "vy", "y")}}, bx)
            for t, c, bx in snaps]
    assert_allclose(depth_profiles(write(tmp_path / "perm.dump", perm), z0=0.0,
                                   bin_width=D / 2, density=RHO, dt=1e-5), ref)


def test_bed_type_excluded_and_every_atom_counts_without_it(tmp_path):
    x, y, z, box = lattice(3, 3, 4)
    low = z < D
    bed = atoms(x[low], y[low], z[low] - D, typ=2, radius=D / 2)
    flow = atoms(x, y, z, vx=1.0)
    both = {k: np.concatenate([bed[k], flow[k]]) for k in flow}
    p = write(tmp_path / "a.dump", [(0, both, box)])
    ex = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, bed_type=2)
    al = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5)
    assert float(ex.phi.where(ex.z < 0).sum()) == 0.0
    np.testing.assert_allclose(al.phi.sel(z=-D / 2), np.pi / 6)
    np.testing.assert_allclose(al.vx.sel(z=-D / 2), 0.0)
    np.testing.assert_allclose(ex.kinetic_energy, 0.5 * len(z) * M)
    np.testing.assert_allclose(al.kinetic_energy, 0.5 * len(z) * M)  # bed at rest


def test_time_series(tmp_path):
    x, y, z, box = lattice(8, 2, 10)
    vx = np.where(x < 4 * D, 1.0, 3.0) * (z > 8 * D)  # top two layers move
    snaps = [(t, atoms(x, y, z, vx=vx * (1 + t / 100)), box) for t in (0, 100, 200)]
    p = write(tmp_path / "a.dump", snaps)
    ts = time_series(p, z0=0.0, dt=1e-4, n_slabs=2, density=RHO)
    np.testing.assert_allclose(ts.time, [0, 0.01, 0.02])
    np.testing.assert_allclose(ts.vx_slab.isel(time=0), [0.2, 0.6])
    np.testing.assert_allclose(ts.mean_vx, 0.4 * np.array([1, 2, 3]))
    np.testing.assert_allclose(ts.free_surface, 10 * D, atol=0.3 * D)
    # surface_vx: centres within 2 d of the surface = top two layers
    np.testing.assert_allclose(ts.surface_vx, 2.0 * np.array([1, 2, 3]))
    np.testing.assert_allclose(ts.kinetic_energy[0], 0.5 * M * (vx ** 2).sum())
    for name, v in ts.data_vars.items():
        assert v.attrs["units"] and v.attrs["long_name"], name
    assert free_surface_height(np.array([]), np.array([]), 0.0, D, 1.0) != 0.0


def test_all_variables_documented(tmp_path):
    x, y, z, box = lattice(2, 2, 3)
    p = write(tmp_path / "a.dump", [(0, atoms(x, y, z), box)])
    ds = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, steps_per_period=10,
                        samples_per_period=2)
    for name in ("phi", "vx", "vy", "vz", "T", "sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz",
                 "shear_rate", "vy_phase", "mean_vx", "surface_vx", "kinetic_energy",
                 "free_surface", "vx_slab"):
        assert name in ds
    for name, v in ds.variables.items():
        assert "units" in v.attrs and "long_name" in v.attrs, name
    with pytest.raises(ValueError, match="steps_per_period"):
        depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, steps_per_period=10)


@pytest.mark.parametrize("f,sigma", [(0.2, 0.03), (0.0, 0.05), (0.3, 0.0)])
def test_incoherent_and_total_temperature_known_answer(tmp_path, f, sigma):
    """v_y = f cos(omega t) + Gaussian noise sigma on each component, dumps every T/4:
    the incoherent T (about the phase-resolved mean) is 3 sigma^2 from the noise alone, the
    total T (about the time mean) adds the coherent oscillation's variance f^2/2."""
    rng = np.random.default_rng(11)
    P, S = 400, 4
    x, y, z, box = lattice(10, 10, 6)
    snaps = []
    for t in range(0, 40 * P, P // S):
        noise = rng.normal(0.0, sigma, (3, len(z)))
        snaps.append((t, atoms(x, y, z, vx=0.5 + noise[0],
                               vy=f * np.cos(2 * np.pi * t / P) + noise[1],
                               vz=noise[2]), box))
    p = write(tmp_path / "a.dump", snaps)
    ds = depth_profiles(p, z0=0.0, bin_width=D, density=RHO, dt=1e-5, steps_per_period=P,
                        samples_per_period=S, time_series=False).sel(z=slice(0, 6 * D))
    n = 100 * len(snaps)
    # five standard errors of the sample variances (noise alone; noise times the coherent
    # oscillation for the total); the phase means' own noise biases the difference by
    # 3 sigma^2 (S - 1)/n, negligible at n = 16000 samples per bin
    tol_inc = 5 * np.sqrt(6 * sigma ** 4 / n) + 1e-12
    tol_tot = 5 * np.sqrt((6 * sigma ** 4 + 2 * f ** 2 * sigma ** 2) / n) + 1e-12
    bias = 3 * sigma ** 2 * (S - 1) / n
    np.testing.assert_allclose(ds.T_incoherent, 3 * sigma ** 2, atol=tol_inc)
    np.testing.assert_allclose(ds.T, 3 * sigma ** 2 + f ** 2 / 2, atol=tol_tot)
    np.testing.assert_allclose(ds.T - ds.T_incoherent, f ** 2 / 2,
                               atol=5 * f * sigma * np.sqrt(2 / n) + 2 * bias + 1e-12)
    assert ds.T_incoherent.attrs["units"] == "m2 s-2"
