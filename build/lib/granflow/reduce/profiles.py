"""Depth profiles and time series of a chute flow, coarse-grained from LIGGGHTS dumps.

The reduction follows MercuryCG's order (MercuryDPM): for every snapshot only sums over
particles or contacts are accumulated on bins of height ``bin_width`` -- volume of the spheres'
slices, mass, momentum, momentum flux ``sum m v v``, contact ``sum f l`` -- the sums are averaged
over snapshots, and the fields (velocity, temperature, stresses) are derived from the averages
last. Each particle is spread over the bins by the exact volume of its slice in each bin (not by
its centre), each contact by the length of its branch vector in each bin.

Dataset contract
----------------
:func:`depth_profiles` returns an ``xarray.Dataset``; every variable has ``attrs["units"]``
(SI) and ``attrs["long_name"]``.

Coordinates
    ``z`` (m): bin centre height above the bed top ``z0`` (bins may extend below 0 where
    flowing beads sink between bed beads); ``z_over_d`` (1, on ``z``); ``phase`` (rad, vibration
    phase omega*t mod 2 pi, only with ``steps_per_period``); ``time`` (s, timestep * dt);
    ``slab`` (index of the x-slab); ``component`` (``xx yy zz xz``).
Profiles on ``z``
    ``phi`` (solid fraction), ``vx vy vz`` (m/s, mass-weighted mean velocity), ``T`` (m^2/s^2,
    granular temperature <dvx^2+dvy^2+dvz^2> about the local mean, Eq. 8; the mean is
    the bin's time-averaged velocity, so the oscillation of vy over the vibration period counts
    as fluctuation), ``sigma_xx sigma_yy
    sigma_zz`` (Pa, kinetic + contact stress, compression positive), ``sigma_xz`` (Pa,
    -(sum m dvx dvz + sum f_x l_z) / V: the down-slope force per area carried across planes
    normal to z, positive as the paper plots it, so a steady flow has sigma_xz/sigma_zz =
    tan theta), ``kinetic_stress`` and
    ``contact_stress`` (Pa, on ``component``), ``shear_rate`` (1/s, d vx/dz), ``density``
    (kg/m^3, bulk density rho*phi).
Phase-resolved (with ``steps_per_period``)
    ``vy_phase`` (m/s, on ``phase, z``), ``vy_amplitude`` and ``vy_lag`` (m/s and rad, first
    Fourier harmonic over the phases: vy ~ vy_amplitude cos(phase - vy_lag)),
    ``T_incoherent`` (m^2/s^2, Eq. 8 about the phase-resolved mean velocity: the fluctuations
    about the mean velocity of the bin at the same vibration phase, so the coherent
    oscillation of the velocity over the period does not count; ``T`` minus
    ``T_incoherent`` is the mass-weighted variance of the phase means over the period,
    f^2/2 for v_y = f cos(omega t)).
Time series (with ``time_series=True``, see :func:`time_series`)
    ``mean_vx`` (m/s), ``surface_vx`` (m/s), ``kinetic_energy`` (J), ``free_surface`` (m
    above z0), ``vx_slab`` (m/s, on ``time, slab``).
Attributes
    ``n_samples`` (atom snapshots averaged), ``n_contact_samples``, ``bin_width``, ``z0``,
    ``d``, ``density``, ``dt``, ``first_timestep``, ``last_timestep``, and with vibration
    ``steps_per_period``, ``samples_per_period``.

Conventions
    Flow along +x, vibration along y, bed normal z; periodic in x and y (contact branch vectors
    use the minimum image in x and y). Bed beads (atom type ``bed_type``) are excluded from the
    fields; contacts between a flowing bead and a bed bead (ids ``<= n_bed``) count only the
    flowing bead's side of the branch vector, from its centre to the contact point (the point
    at ``r - delta/2`` from the centre along the line of centres, delta the overlap).
    Contacts between two bed beads are ignored.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import xarray as xr
from scipy import sparse

from granflow.engine.dump import CONTACT_COLUMNS, Snapshot, iter_snapshots

__all__ = ["depth_profiles", "time_series", "slice_volumes", "free_surface_height",
           "surface_of_phi", "SURFACE_DEPTH_D"]

#: flowing beads whose centre lies within this many d below the free surface give surface_vx
SURFACE_DEPTH_D = 2.0
#: equal x-slabs of vx_slab, the uniformity test of the steady state (Section 2.2)
N_SLABS = 4

#: the stress components of the profiles, and the axes (x 0, y 1, z 2) of each
_COMPONENTS = ("xx", "yy", "zz", "xz")
_PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xz": (0, 2)}


# ----------------------------------------------------------------------------- geometry
def _sphere_cum_volume(u: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Volume of a sphere of radius r below the plane at height u from its centre."""
    u = np.clip(u, -r, r)
    return np.pi * (r * r * (u + r) - (u * u * u + r * r * r) / 3.0)


def slice_volumes(zc: np.ndarray, r: np.ndarray, z0: float, bin_width: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Exact volume of each sphere's slice in each bin it crosses.

    Parameters
    ----------
    zc, r : numpy.ndarray
        Sphere centre heights and radii (m), shape (n,).
    z0 : float
        Height of the bin origin (m); bin ``b`` spans ``[z0 + b w, z0 + (b+1) w]``.
    bin_width : float
        Bin width ``w`` (m).

    Returns
    -------
    bins : numpy.ndarray of int, shape (n, k)
        Global bin index of each slice.
    volumes : numpy.ndarray, shape (n, k)
        Slice volumes (m^3); each row sums to 4/3 pi r^3.
    """
    zc = np.asarray(zc, float)
    r = np.broadcast_to(np.asarray(r, float), zc.shape)
    if zc.size == 0:
        return np.zeros((0, 1), int), np.zeros((0, 1))
    b0 = np.floor((zc - r - z0) / bin_width).astype(np.int64)
    b1 = np.floor((zc + r - z0) / bin_width).astype(np.int64)
    k = int((b1 - b0).max()) + 1
    edges = b0[:, None] + np.arange(k + 1)[None, :]
    cum = _sphere_cum_volume(z0 + edges * bin_width - zc[:, None], r[:, None])
    return edges[:, :-1], np.diff(cum, axis=1)


def _segment_fractions(za: np.ndarray, zb: np.ndarray, z0: float, bin_width: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Fraction of the z-extent of each segment [za, zb] in each bin it crosses."""
    lo, hi = np.minimum(za, zb), np.maximum(za, zb)
    if lo.size == 0:
        return np.zeros((0, 1), int), np.zeros((0, 1))
    b0 = np.floor((lo - z0) / bin_width).astype(np.int64)
    b1 = np.floor((hi - z0) / bin_width).astype(np.int64)
    k = int((b1 - b0).max()) + 1
    bins = b0[:, None] + np.arange(k)[None, :]
    edge = z0 + bins * bin_width
    h = (hi - lo)[:, None]
    flat = h[:, 0] <= 1e-12 * bin_width
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.clip(np.minimum(hi[:, None], edge + bin_width) - np.maximum(lo[:, None], edge),
                       0.0, None) / h
    frac[flat] = 0.0
    frac[flat, 0] = 1.0
    return bins, frac


# ----------------------------------------------------------------------------- accumulator
class _Bins:
    """Sums on a growing range of global bin indices (any integer, negative allowed)."""

    def __init__(self) -> None:
        self.lo = 0
        self.n = 0
        self.sums: dict[str, np.ndarray] = {}

    def _ensure(self, bmin: int, bmax: int) -> None:
        if self.n == 0:
            self.lo, self.n = bmin, bmax - bmin + 1
            for k in self.sums:
                self.sums[k] = np.zeros(self.n)
            return
        new_lo, new_hi = min(self.lo, bmin), max(self.lo + self.n - 1, bmax)
        if new_lo == self.lo and new_hi == self.lo + self.n - 1:
            return
        new_n = new_hi - new_lo + 1
        for k, v in self.sums.items():
            w = np.zeros(new_n)
            w[self.lo - new_lo:self.lo - new_lo + self.n] = v
            self.sums[k] = w
        self.lo, self.n = new_lo, new_n

    def add(self, bins: np.ndarray, **weights: np.ndarray) -> None:
        shape = bins.shape
        bins = bins.ravel()
        if bins.size == 0:
            for name in weights:
                self.sums.setdefault(name, np.zeros(self.n))
            return
        self._ensure(int(bins.min()), int(bins.max()))
        idx = bins - self.lo
        for name, w in weights.items():
            s = self.sums.setdefault(name, np.zeros(self.n))
            s += np.bincount(idx, weights=np.broadcast_to(w, shape).ravel(), minlength=self.n)

    def add_beads(self, bins: np.ndarray, frac: np.ndarray, **per_bead: np.ndarray) -> None:
        """Add per-bead quantities spread over bins: ``sums[name][b] += sum_i frac[i, k]
        q[i]`` over the slices ``(i, k)`` in bin ``b`` (one sparse product for all names)."""
        if bins.size == 0:
            for name in per_bead:
                self.sums.setdefault(name, np.zeros(self.n))
            return
        self._ensure(int(bins.min()), int(bins.max()))
        n_beads, k = bins.shape
        spread = sparse.csr_matrix(
            (frac.ravel(), ((bins - self.lo).ravel(), np.repeat(np.arange(n_beads), k))),
            shape=(self.n, n_beads))
        names = list(per_bead)
        q = np.column_stack([np.broadcast_to(per_bead[name], (n_beads,)) for name in names])
        binned = spread @ q
        for j, name in enumerate(names):
            self.sums.setdefault(name, np.zeros(self.n))
            self.sums[name] += binned[:, j]

    def get(self, name: str, lo: int, n: int) -> np.ndarray:
        out = np.zeros(n)
        v = self.sums.get(name)
        if v is not None and self.n:
            a, b = max(lo, self.lo), min(lo + n, self.lo + self.n)
            if b > a:
                out[a - lo:b - lo] = v[a - self.lo:b - self.lo]
        return out


# ----------------------------------------------------------------------------- helpers
def _flowing(snap: Snapshot, bed_type: int | None) -> np.ndarray:
    if bed_type is None:
        return np.ones(snap.n, bool)
    return snap["type"] != bed_type


def _is_bed_id(ids: np.ndarray, n_bed: int) -> np.ndarray:
    """Bed beads have the ids 1..n_bed (the data file lists them first)."""
    return ids <= float(n_bed)


def free_surface_height(z: np.ndarray, r: np.ndarray, z0: float, bin_width: float,
                        area: float) -> float:
    """Free-surface height above ``z0``: where the solid fraction drops below half its bulk value.

    The solid fraction is built from exact slice volumes on bins of ``bin_width``; its bulk
    value is the median over the non-empty bins; the surface is the highest height at which
    the profile crosses half that value (linear interpolation between bin centres).

    Parameters
    ----------
    z, r : numpy.ndarray
        Centre heights and radii of the flowing beads (m).
    z0 : float
        Bed top (m).
    bin_width : float
        Bin width used for the solid-fraction profile (m), e.g. d/2.
    area : float
        Base area Lx*Ly (m^2).

    Returns
    -------
    float
        Height of the free surface above ``z0`` (m); NaN without beads.
    """
    if len(z) == 0:
        return float("nan")
    bins, vol = slice_volumes(z, r, z0, bin_width)
    return _free_surface_from_slices(bins, vol, bin_width, area)


def _free_surface_from_slices(bins: np.ndarray, vol: np.ndarray, bin_width: float,
                              area: float) -> float:
    """:func:`free_surface_height` from slice volumes already binned at ``bin_width``."""
    if bins.size == 0:
        return float("nan")
    lo = int(bins.min())
    phi = np.bincount((bins - lo).ravel(), weights=vol.ravel()) / (area * bin_width)
    zc = (np.arange(len(phi)) + lo + 0.5) * bin_width
    return surface_of_phi(zc, phi, bin_width)


def surface_of_phi(zc: np.ndarray, phi: np.ndarray, bin_width: float) -> float:
    """The free surface of a solid-fraction profile: the one definition granflow uses.

    The bulk value is the median of the non-empty bins; the surface is the highest height at
    which the profile crosses half of it, linearly interpolated between the bin centres (the
    top of the last bin when the profile ends above half).

    Parameters
    ----------
    zc : numpy.ndarray
        Bin centres (m), ascending and ``bin_width`` apart.
    phi : numpy.ndarray
        Solid fraction of each bin (NaN counts as empty).
    bin_width : float
        Bin width (m).

    Returns
    -------
    float
        Height of the free surface on the axis of ``zc`` (m); NaN for an empty profile.
    """
    phi = np.nan_to_num(np.asarray(phi, dtype=float), nan=0.0)
    full = phi[phi > 0]
    if not full.size:
        return float("nan")
    half = 0.5 * float(np.median(full))
    above = np.flatnonzero(phi >= half)
    i = int(above[-1])
    if i + 1 >= len(phi):
        return float(zc[i] + 0.5 * bin_width)
    # phi[i] >= half > phi[i+1]
    f = (phi[i] - half) / (phi[i] - phi[i + 1])
    return float(zc[i] + f * bin_width)


def _attrs(units: str, long_name: str, **extra) -> dict:
    return {"units": units, "long_name": long_name, **extra}


# ----------------------------------------------------------------------------- reduction
class _Reduction:
    """Per-snapshot accumulation (sums only) shared by depth_profiles and time_series."""

    def __init__(self, *, z0, bin_width, d, density, bed_type, dt, n_slabs,
                 steps_per_period, samples_per_period, want_profiles, want_series):
        self.z0, self.w, self.d, self.rho = z0, bin_width, d, density
        self.bed_type, self.dt, self.n_slabs = bed_type, dt, n_slabs
        self.P, self.S = steps_per_period, samples_per_period
        self.want_profiles, self.want_series = want_profiles, want_series
        self.acc = _Bins()
        self.n_samples = 0
        self.area_sum = 0.0
        self.phase_counts = np.zeros(samples_per_period or 0, int)
        self.series: dict[str, list] = {k: [] for k in
                                        ("time", "timestep", "mean_vx", "surface_vx",
                                         "kinetic_energy", "free_surface", "vx_slab")}
        self.first = self.last = None
        self.n_contact_samples = 0
        self.contact_area_sum = 0.0

    # -- atoms
    def atoms(self, snap: Snapshot) -> None:
        keep = _flowing(snap, self.bed_type)
        x, z = snap["x"][keep], snap["z"][keep]
        v = np.stack([snap["vx"][keep], snap["vy"][keep], snap["vz"][keep]], axis=1)
        r = snap["radius"][keep]
        if self.d is None and len(r):
            self.d = float(2.0 * np.median(r))
        m = self.rho * (4.0 / 3.0) * np.pi * r ** 3
        Lx, Ly = snap.lengths[0], snap.lengths[1]
        area = Lx * Ly
        self.first = snap.timestep if self.first is None else self.first
        self.last = snap.timestep
        bins = vol = None
        if self.want_profiles:
            bins, vol = slice_volumes(z, r, self.z0, self.w)
            v_sphere = (4.0 / 3.0) * np.pi * r ** 3
            frac = vol / v_sphere[:, None]
            sums = {"vol": v_sphere, "mass": m}  # per bead; spread over bins by frac
            for a, name in enumerate("xyz"):
                sums["p" + name] = m * v[:, a]
            for name, (a, b) in _PAIRS.items():
                sums["k" + name] = m * (v[:, a] * v[:, b])
            if self.P:
                j = int(((snap.timestep % self.P) * self.S) // self.P)
                self.phase_counts[j] += 1
                sums[f"mass_ph{j}"] = m
                sums[f"px_ph{j}"] = sums["px"]
                sums[f"py_ph{j}"] = sums["py"]
                sums[f"pz_ph{j}"] = sums["pz"]
                sums[f"ktr_ph{j}"] = sums["kxx"] + sums["kyy"] + sums["kzz"]
            self.acc.add_beads(bins, frac, **sums)
            self.n_samples += 1
            self.area_sum += area
        if self.want_series:
            s = self.series
            s["timestep"].append(snap.timestep)
            s["time"].append(snap.timestep * self.dt)
            n = len(z)
            s["mean_vx"].append(float(v[:, 0].mean()) if n else np.nan)
            s["kinetic_energy"].append(float(0.5 * np.sum(m * np.sum(v * v, axis=1))))
            d = self.d if self.d is not None else 1.0
            ratio = 0.5 * d / self.w
            if bins is not None and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1:
                # the profile's slices regrouped into bins of d/2: the same volumes, exactly
                h = _free_surface_from_slices(np.floor_divide(bins, round(ratio)), vol,
                                              0.5 * d, area)
            else:
                h = free_surface_height(z, r, self.z0, 0.5 * d, area)
            s["free_surface"].append(h)
            top = z - self.z0 >= h - SURFACE_DEPTH_D * d
            s["surface_vx"].append(float(v[top, 0].mean()) if top.any() else np.nan)
            slab = np.clip(((x - snap.box[0, 0]) / Lx * self.n_slabs).astype(int), 0,
                           self.n_slabs - 1)
            cnt = np.bincount(slab, minlength=self.n_slabs)
            with np.errstate(invalid="ignore", divide="ignore"):
                s["vx_slab"].append(np.bincount(slab, weights=v[:, 0],
                                                minlength=self.n_slabs) / cnt)

    # -- contacts
    def contacts(self, snap: Snapshot, *, n_bed, bed_diameter, d) -> None:
        p1 = np.stack([snap["x1"], snap["y1"], snap["z1"]], axis=1)
        p2 = np.stack([snap["x2"], snap["y2"], snap["z2"]], axis=1)
        f1 = np.stack([snap["fx"], snap["fy"], snap["fz"]], axis=1)
        L = snap.lengths
        l12 = p1 - p2
        for a in (0, 1):  # minimum image in the periodic directions x and y
            l12[:, a] -= L[a] * np.round(l12[:, a] / L[a])
        bed1 = _is_bed_id(snap["id1"], n_bed)
        bed2 = _is_bed_id(snap["id2"], n_bed)
        both = ~bed1 & ~bed2
        # flowing--flowing: force on 1 times branch from 2 to 1, along z from z2 to z1
        fA = [f1[both]]
        lA = [l12[both]]
        zA = [p1[both, 2]]
        zB = [p1[both, 2] - l12[both, 2]]
        one = bed1 ^ bed2
        if one.any():
            if bed_diameter is None or d is None:
                raise ValueError("contacts with bed beads need bed_diameter and d")
            rf, rb = 0.5 * d, 0.5 * bed_diameter
            flow_is_1 = bed2[one]
            pf = np.where(flow_is_1[:, None], p1[one], p1[one] - l12[one])
            # unit normal from the flowing bead's centre towards the bed bead
            dist = np.linalg.norm(l12[one], axis=1)
            nrm = np.where(flow_is_1[:, None], -l12[one], l12[one]) / dist[:, None]
            delta = rf + rb - dist
            lf = -(rf - 0.5 * delta)[:, None] * nrm  # contact point -> flowing centre
            ff = np.where(flow_is_1[:, None], f1[one], -f1[one])
            fA.append(ff)
            lA.append(lf)
            zA.append(pf[:, 2])
            zB.append(pf[:, 2] - lf[:, 2])
        fA, lA = np.concatenate(fA), np.concatenate(lA)
        zA, zB = np.concatenate(zA), np.concatenate(zB)
        bins, frac = _segment_fractions(zA, zB, self.z0, self.w)
        sums = {}
        for name, (a, b) in _PAIRS.items():
            sums["c" + name] = (fA[:, a] * lA[:, b])[:, None] * frac
        self.acc.add(bins, **sums)
        self.n_contact_samples += 1
        self.contact_area_sum += L[0] * L[1]

    # -- derived fields
    def profiles(self) -> xr.Dataset:
        acc, w = self.acc, self.w
        if self.n_samples == 0:
            raise ValueError("no atom snapshot was read")
        lo, n = acc.lo, acc.n
        N = self.n_samples
        g = lambda name: acc.get(name, lo, n) / N  # noqa: E731  time average of a sum
        area = self.area_sum / N
        vbin = area * w
        z = (np.arange(n) + lo + 0.5) * w
        M = g("mass")
        with np.errstate(invalid="ignore", divide="ignore"):
            V = {a: g("p" + a) / M for a in "xyz"}
            kin = {c: (g("k" + c) - M * V["xyz"[i]] * V["xyz"[j]]) / vbin
                   for c, (i, j) in _PAIRS.items()}
            T = (g("kxx") + g("kyy") + g("kzz")) / M - (V["x"] ** 2 + V["y"] ** 2 + V["z"] ** 2)
        Nc = self.n_contact_samples
        if Nc:
            carea = self.contact_area_sum / Nc
            con = {c: acc.get("c" + c, lo, n) / Nc / (carea * w) for c in _PAIRS}
        else:
            con = {c: np.zeros(n) for c in _PAIRS}
        kin0 = {c: np.nan_to_num(kin[c]) for c in kin}  # empty bins carry no kinetic stress
        ds = xr.Dataset(coords={"z": ("z", z, _attrs("m", "height above the bed top"))})
        ds = ds.assign_coords(z_over_d=("z", z / self.d, _attrs("1", "height above the bed "
                                                                 "top in bead diameters")))
        ds["phi"] = ("z", g("vol") / vbin, _attrs("1", "solid volume fraction"))
        ds["density"] = ("z", M / vbin, _attrs("kg m-3", "bulk density"))
        for a in "xyz":
            ds[f"v{a}"] = ("z", V[a], _attrs("m s-1", f"mass-weighted mean velocity v_{a}"))
        ds["T"] = ("z", T, _attrs("m2 s-2", "total granular temperature <dvx^2+dvy^2+dvz^2> "
                                  "about the time-mean velocity (Eq. 8)"))
        comp = list(_COMPONENTS)
        ds = ds.assign_coords(component=("component", comp,
                                         _attrs("1", "stress tensor component")))
        ds["kinetic_stress"] = (("component", "z"), np.array([kin0[c] for c in comp]),
                                _attrs("Pa", "kinetic stress sum m dv dv / V"))
        ds["contact_stress"] = (("component", "z"), np.array([con[c] for c in comp]),
                                _attrs("Pa", "contact stress sum f l / V"))
        for c in ("xx", "yy", "zz"):
            ds[f"sigma_{c}"] = ("z", kin0[c] + con[c],
                                _attrs("Pa", f"stress sigma_{c}, kinetic + contact, "
                                       "compression positive"))
        # shear: the sign the paper plots, positive when the beads above drag those below
        # down the slope (+x), so that a steady chute flow has sigma_xz / sigma_zz = tan theta
        ds["sigma_xz"] = ("z", -(kin0["xz"] + con["xz"]),
                          _attrs("Pa", "shear stress sigma_xz = -(sum m dvx dvz + sum f_x l_z)"
                                 " / V, positive down-slope; kinetic + contact"))
        ds["shear_rate"] = ds["vx"].differentiate("z")
        ds["shear_rate"].attrs = _attrs("s-1", "shear rate d vx / dz (Eq. 3)")
        if self.P:
            S = self.S
            ph = 2 * np.pi * np.arange(S) / S
            with np.errstate(invalid="ignore", divide="ignore"):
                vyp = np.array([acc.get(f"py_ph{j}", lo, n) / acc.get(f"mass_ph{j}", lo, n)
                                for j in range(S)])
            ds = ds.assign_coords(phase=("phase", ph, _attrs(
                "rad", "vibration phase omega t mod 2 pi")))
            ds["vy_phase"] = (("phase", "z"), vyp, _attrs("m s-1", "phase-resolved mean "
                                                          "velocity v_y"))
            ds["n_phase_samples"] = ("phase", self.phase_counts.copy(),
                                     _attrs("1", "snapshots averaged at each phase"))
            # Eq. 8 about the phase-resolved mean: sum_j (K_j - |P_j|^2 / M_j) / sum_j M_j
            inc = np.zeros(n)
            mtot = np.zeros(n)
            for j in range(S):
                mj = acc.get(f"mass_ph{j}", lo, n)
                pj2 = sum(acc.get(f"p{a}_ph{j}", lo, n) ** 2 for a in "xyz")
                with np.errstate(invalid="ignore", divide="ignore"):
                    inc += np.where(mj > 0, acc.get(f"ktr_ph{j}", lo, n) - pj2 / mj, 0.0)
                mtot += mj
            with np.errstate(invalid="ignore", divide="ignore"):
                t_inc = np.where(mtot > 0, inc / mtot, np.nan)
            ds["T_incoherent"] = ("z", t_inc, _attrs(
                "m2 s-2", "incoherent granular temperature: Eq. 8 about the phase-resolved "
                "mean velocity (the coherent oscillation over the vibration period removed)"))
            c = (vyp * np.exp(-1j * ph)[:, None]).sum(axis=0) * 2.0 / S
            ds["vy_amplitude"] = ("z", np.abs(c), _attrs(
                "m s-1", "amplitude of the first harmonic of vy over the phase (Eq. 11)"))
            ds["vy_lag"] = ("z", -np.angle(c), _attrs(
                "rad", "phase lag of vy: vy ~ vy_amplitude cos(phase - vy_lag)"))
        ds.attrs.update(n_samples=self.n_samples, n_contact_samples=Nc, bin_width=w,
                        z0=self.z0, d=self.d, density=self.rho, dt=self.dt,
                        first_timestep=self.first, last_timestep=self.last,
                        surface_depth_d=SURFACE_DEPTH_D)
        if self.P:
            ds.attrs.update(steps_per_period=self.P, samples_per_period=self.S)
        return ds

    def time_series(self) -> xr.Dataset:
        s = self.series
        t = np.asarray(s["time"], float)
        ds = xr.Dataset(coords={
            "time": ("time", t, _attrs("s", "time (timestep * dt)")),
            "timestep": ("time", np.asarray(s["timestep"], np.int64),
                         _attrs("1", "LIGGGHTS timestep")),
            "slab": ("slab", np.arange(self.n_slabs), _attrs("1", "index of the x-slab"))})
        ds["mean_vx"] = ("time", np.asarray(s["mean_vx"]),
                         _attrs("m s-1", "mean vx of the flowing beads"))
        ds["surface_vx"] = ("time", np.asarray(s["surface_vx"]), _attrs(
            "m s-1", f"mean vx of flowing beads with centre within {SURFACE_DEPTH_D:g} d "
            "below the free surface"))
        ds["kinetic_energy"] = ("time", np.asarray(s["kinetic_energy"]), _attrs(
            "J", "translational kinetic energy of the flowing beads"))
        ds["free_surface"] = ("time", np.asarray(s["free_surface"]), _attrs(
            "m", "free-surface height above the bed top: where the solid fraction (bins of "
            "d/2) falls below half its median value"))
        vs = np.asarray(s["vx_slab"]).reshape(len(t), self.n_slabs)
        ds["vx_slab"] = (("time", "slab"), vs, _attrs(
            "m s-1", f"mean vx of the flowing beads in each of {self.n_slabs} equal x-slabs"))
        ds.attrs.update(z0=self.z0, d=self.d, dt=self.dt, n_slabs=self.n_slabs)
        return ds


def depth_profiles(atom_files, contact_files=None, *, z0: float, bin_width: float,
                   density: float, dt: float, d: float | None = None,
                   bed_type: int | None = None,
                   n_bed: int = 0,
                   bed_diameter: float | None = None,
                   steps_per_period: int | None = None,
                   samples_per_period: int | None = None,
                   time_series: bool = True, n_slabs: int = N_SLABS,
                   contact_columns: Sequence[str] = CONTACT_COLUMNS,
                   every: int = 1) -> xr.Dataset:
    """Time-averaged depth profiles of a chute flow from atom (and contact) dumps.

    Implements the fields of Section 3 of the paper: phi, v_x (Eq. 4), shear rate (Eq. 3),
    granular temperature (Eq. 8), stresses, and the phase-resolved v_y of Eq. 11. See the
    module docstring for the dataset contract.

    Parameters
    ----------
    atom_files : path or iterable of paths
        ``dump custom`` files with columns ``type x y z vx vy vz radius`` in any order
        (segments in order; a repeated timestep is kept once).
    contact_files : path or iterable of paths, optional
        ``dump local`` files of ``compute pair/gran/local pos id force``; without them the
        stresses are kinetic only.
    z0 : float
        Bed top (m); ``z`` is measured from it.
    bin_width : float
        Bin width (m).
    density : float
        Bead material density (kg/m^3).
    dt : float
        Timestep (s).
    d : float, optional
        Flowing-bead diameter (m); default twice the median radius of the first snapshot.
    bed_type : int, optional
        Atom type of the bed beads, excluded from the fields; without it every atom counts.
    n_bed : int, default 0
        Number of bed beads: the contact ids ``<= n_bed`` are bed beads.
    bed_diameter : float, optional
        Bed-bead diameter lambda (m), needed for contacts with bed beads.
    steps_per_period, samples_per_period : int, optional
        Vibration period in timesteps and number of phase bins; phase bin
        ``(timestep mod steps_per_period) // (steps_per_period / samples_per_period)``.
    time_series : bool, default True
        Also compute the time series of :func:`time_series` in the same pass and merge them.
    n_slabs : int, default N_SLABS
        Number of x-slabs of ``vx_slab``.
    contact_columns : sequence of str
        Names of the contact dump columns, default :data:`granflow.engine.dump.CONTACT_COLUMNS`.
    every : int, default 1
        Use every ``every``-th snapshot only.

    Returns
    -------
    xarray.Dataset
        Profiles on ``z`` (and ``phase``), time series on ``time``.
    """
    if (steps_per_period is None) != (samples_per_period is None):
        raise ValueError("give both steps_per_period and samples_per_period, or neither")
    if steps_per_period is not None and (steps_per_period <= 0 or samples_per_period <= 0):
        raise ValueError(f"steps_per_period = {steps_per_period} and samples_per_period = "
                         f"{samples_per_period} must be positive")
    if bin_width <= 0:
        raise ValueError(f"bin_width = {bin_width!r} must be > 0 m")
    red = _Reduction(z0=z0, bin_width=bin_width, d=d, density=density, bed_type=bed_type,
                     dt=dt, n_slabs=n_slabs, steps_per_period=steps_per_period,
                     samples_per_period=samples_per_period, want_profiles=True,
                     want_series=time_series)
    for snap in iter_snapshots(atom_files, every=every):
        red.atoms(snap)
    if contact_files is not None:
        for snap in iter_snapshots(contact_files, column_names=contact_columns, every=every):
            red.contacts(snap, n_bed=n_bed, bed_diameter=bed_diameter, d=red.d)
    ds = red.profiles()
    if time_series:
        ts = red.time_series()
        ds = ds.merge(ts, combine_attrs="override")
        ds.attrs["n_slabs"] = n_slabs
    return ds


def time_series(atom_files, *, z0: float, dt: float, bed_type: int | None = None,
                n_slabs: int = N_SLABS, d: float | None = None, density: float,
                every: int = 1) -> xr.Dataset:
    """Time series of a chute flow, one value per snapshot, for steady-state tests.

    ``mean_vx``: mean v_x of the flowing beads. ``surface_vx``: mean v_x of the flowing beads
    whose centre lies within ``SURFACE_DEPTH_D`` (2) d below the free surface (the paper's v_s).
    ``kinetic_energy``: sum m v^2 / 2 of the flowing beads (J). ``free_surface``: height above
    ``z0`` where the solid fraction on bins of d/2 falls below half its median
    (:func:`free_surface_height`). ``vx_slab(time, slab)``: mean v_x in each of ``n_slabs``
    equal slabs along x (uniformity of the flow, Section 2.2).

    Parameters
    ----------
    atom_files : path or iterable of paths
        ``dump custom`` files (segments in order).
    z0 : float
        Bed top (m).
    dt : float
        Timestep (s); ``time = timestep * dt``.
    bed_type : int, optional
        Atom type of the bed beads (excluded); without it every atom counts.
    n_slabs : int, default N_SLABS
        Number of x-slabs.
    d : float, optional
        Flowing-bead diameter (m); default twice the median radius.
    density : float
        Bead density (kg/m^3), for the kinetic energy.
    every : int, default 1
        Use every ``every``-th snapshot only.

    Returns
    -------
    xarray.Dataset
        Variables on ``time`` (and ``slab``).
    """
    red = _Reduction(z0=z0, bin_width=1.0, d=d, density=density, bed_type=bed_type, dt=dt,
                     n_slabs=n_slabs, steps_per_period=None, samples_per_period=None,
                     want_profiles=False, want_series=True)
    for snap in iter_snapshots(atom_files, every=every):
        red.atoms(snap)
    return red.time_series()
