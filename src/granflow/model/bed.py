"""The rough bed: fixed spheres of diameter lambda on the flat bottom wall.

The spheres rest on the wall (centres at z = lambda/2), so no flowing bead can pass under
them; discs never overlap, periodic images included. Two readings of the paper's "a volume
fraction similar to 45%" (``bed.coverage_reading``):

* ``area`` (the default): ``bed.coverage`` is the projected area fraction of the discs,
  placed by random sequential adsorption (:func:`random_sequential_adsorption`, which jams
  near 0.547);
* ``volume``: ``bed.coverage`` is the volume fraction of the layer lambda thick that holds
  the spheres. A sphere fills pi/6 lambda^3 of that layer and its disc pi/4 lambda^2 of the
  base, so the area fraction is 3/2 of it (0.45 -> 0.675), beyond RSA's jamming: the spheres
  are placed as settled onto the plane (:func:`settled_bed`), random positions pushed apart
  until no two overlap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class BedError(ValueError):
    """The requested bed cannot be built (coverage unreachable on this base)."""


#: the area fraction at which random sequential adsorption of discs jams on a large base
RSA_JAMMING = 0.547


@dataclass(frozen=True)
class RoughBed:
    """Bed sphere centres (m) on an ``lx`` x ``ly`` periodic base."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    diameter: float
    lx: float
    ly: float
    target_coverage: float

    @property
    def n(self) -> int:
        return int(self.x.size)

    @property
    def coverage(self) -> float:
        """Achieved area coverage: projected disc area over base area."""
        return coverage_of(self.n, self.diameter, self.lx, self.ly)

    def min_periodic_distance(self) -> float:
        """Smallest centre distance between two bed spheres, periodic images included."""
        if self.n < 2:
            return math.inf
        dx = self.x[:, None] - self.x[None, :]
        dy = self.y[:, None] - self.y[None, :]
        dx -= self.lx * np.round(dx / self.lx)
        dy -= self.ly * np.round(dy / self.ly)
        dist = np.hypot(dx, dy)
        np.fill_diagonal(dist, np.inf)
        return float(dist.min())


def coverage_of(n: int, diameter: float, lx: float, ly: float) -> float:
    """Area coverage of ``n`` bed spheres of ``diameter`` on an ``lx`` x ``ly`` base: their
    projected disc area over the base area."""
    return n * math.pi * diameter**2 / 4 / (lx * ly)


def bed_count(lx: float, ly: float, diameter: float, coverage: float) -> int:
    """Number of discs whose projected area is closest to ``coverage`` of the base."""
    return max(1, int(round(coverage * lx * ly / (math.pi * diameter**2 / 4))))


def rounded_area(lx: float, ly: float, diameter: float, coverage: float) -> tuple[int, float]:
    """The discs (:func:`bed_count`) of an area fraction ``coverage`` on an ``lx`` x ``ly``
    base and the area fraction they cover: on a small base the whole number of discs moves
    it off the fraction asked for."""
    n = bed_count(lx, ly, diameter, coverage)
    return n, coverage_of(n, diameter, lx, ly)


def random_sequential_adsorption(lx: float, ly: float, diameter: float, coverage: float,
                                 seed: int, max_attempts: int = 200_000) -> RoughBed:
    """Place non-overlapping discs of ``diameter`` at random on a periodic base.

    Parameters
    ----------
    lx, ly : float
        Base lengths (m), periodic.
    diameter : float
        Bed sphere diameter lambda (m).
    coverage : float
        Target projected area fraction (the paper uses about 0.45).
    seed : int
        Random seed: the same seed gives the same bed.

    Returns
    -------
    RoughBed
        Centres at z = diameter / 2 (resting on the wall at z = 0).
    """
    n_target = bed_count(lx, ly, diameter, coverage)
    rng = np.random.default_rng(seed)
    xs: list[float] = []
    ys: list[float] = []
    attempts = 0
    while len(xs) < n_target:
        attempts += 1
        if attempts > max_attempts:
            raise BedError(
                f"bed.coverage = {coverage!r}: placed only {len(xs)} of {n_target} bed spheres "
                f"of diameter {diameter:g} m on a {lx:g} m x {ly:g} m base after "
                f"{max_attempts} attempts; lower the coverage (RSA jams near {RSA_JAMMING})")
        x, y = rng.uniform(0, lx), rng.uniform(0, ly)
        if xs:
            dx = np.asarray(xs) - x
            dy = np.asarray(ys) - y
            dx -= lx * np.round(dx / lx)
            dy -= ly * np.round(dy / ly)
            if np.min(dx * dx + dy * dy) < diameter * diameter:
                continue
        xs.append(x)
        ys.append(y)
    x_arr = np.asarray(xs)
    return RoughBed(x=x_arr, y=np.asarray(ys), z=np.full_like(x_arr, diameter / 2),
                    diameter=diameter, lx=lx, ly=ly, target_coverage=coverage)


#: the readings of ``bed.coverage`` (see the module docstring)
COVERAGE_READINGS = ("area", "volume")
#: area fraction of the discs per volume fraction of the layer lambda thick: (pi/4) / (pi/6)
VOLUME_TO_AREA = 1.5
#: the densest area fraction :func:`settled_bed` is asked for (random close packing of discs
#: is near 0.82; above it the relaxation would crystallise or never finish)
SETTLED_MAX_AREA = 0.8


def area_fraction(coverage: float, reading: str = "area") -> float:
    """The projected area fraction of the bed discs that ``bed.coverage`` asks for."""
    if reading not in COVERAGE_READINGS:
        raise BedError(f"bed.coverage_reading = {reading!r}: allowed values are "
                       f"{list(COVERAGE_READINGS)}")
    return coverage * VOLUME_TO_AREA if reading == "volume" else coverage


def settled_bed(lx: float, ly: float, diameter: float, area: float, seed: int,
                max_sweeps: int = 20_000) -> RoughBed:
    """Discs of ``diameter`` at area fraction ``area`` settled onto a periodic base.

    The :func:`bed_count` discs start at uniform random positions (the same seed, the same
    positions) and every overlapping pair (periodic images included) is pushed apart along
    its line of centres, each disc by half the overlap plus a margin of 1e-6 ``diameter``,
    until no pair overlaps: a random monolayer denser than random sequential adsorption
    reaches (up to :data:`SETTLED_MAX_AREA`).

    ``lx``, ``ly``, ``diameter`` and ``seed`` as in :func:`random_sequential_adsorption`;
    ``area`` is the target projected area fraction, 0 < area <= SETTLED_MAX_AREA. The same
    seed gives the same bed, byte for byte.

    Returns
    -------
    RoughBed
        Centres at z = diameter / 2 (resting on the wall at z = 0).
    """
    if not 0 < area <= SETTLED_MAX_AREA:
        raise BedError(f"bed area fraction {area!r} (bed.coverage x {VOLUME_TO_AREA:g} with "
                       f"bed.coverage_reading volume): a settled bed allows 0 < area "
                       f"<= {SETTLED_MAX_AREA}")
    n = bed_count(lx, ly, diameter, area)
    rng = np.random.default_rng(seed)
    pos = np.c_[rng.uniform(0, lx, n), rng.uniform(0, ly, n)]
    size = np.array([lx, ly])
    target = diameter * (1 + 1e-6)
    for _ in range(max_sweeps):
        delta = pos[:, None, :] - pos[None, :, :]
        delta -= size * np.round(delta / size)
        dist = np.hypot(delta[..., 0], delta[..., 1])
        np.fill_diagonal(dist, np.inf)
        overlap = np.clip(target - dist, 0.0, None)
        if not (dist < diameter).any():
            break
        with np.errstate(invalid="ignore", divide="ignore"):
            unit = np.where(dist[..., None] > 0, delta / dist[..., None], 0.0)
        pos = np.mod(pos + 0.5 * (overlap[..., None] * unit).sum(axis=1), size)
    else:
        raise BedError(f"bed area fraction {area!r}: {n} discs of diameter {diameter:g} m on "
                       f"a {lx:g} m x {ly:g} m base still overlap after {max_sweeps} "
                       "relaxation sweeps; lower bed.coverage")
    return RoughBed(x=pos[:, 0].copy(), y=pos[:, 1].copy(),
                    z=np.full(n, diameter / 2), diameter=diameter, lx=lx, ly=ly,
                    target_coverage=area)


def rough_bed(lx: float, ly: float, diameter: float, coverage: float, seed: int,
              reading: str = "area") -> RoughBed:
    """The bed ``bed.coverage`` and ``bed.coverage_reading`` ask for: RSA at the area
    fraction ``coverage`` (``area``), or settled at 3/2 ``coverage`` (``volume``)."""
    area = area_fraction(coverage, reading)
    if reading == "volume":
        return settled_bed(lx, ly, diameter, area, seed)
    return random_sequential_adsorption(lx, ly, diameter, area, seed)


@dataclass(frozen=True)
class InitialPack:
    """Loose lattice of flowing beads above the bed (m), jittered, before settling."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    top: float


def loose_lattice(n: int, lx: float, ly: float, d: float, z_start: float, seed: int,
                  spacing: float = 1.15, jitter: float = 0.05) -> InitialPack:
    """``n`` beads on a square lattice of ``spacing`` d above ``z_start``, randomly jittered.

    The jitter (fraction of d) breaks the lattice symmetry; beads never overlap each other
    or periodic images because spacing - 2 jitter > 1.
    """
    if spacing - 2 * jitter <= 1.0:
        raise ValueError(f"spacing {spacing} and jitter {jitter} would let beads overlap")
    a = spacing * d
    nx, ny = max(1, int(lx // a)), max(1, int(ly // a))
    ax, ay = lx / nx, ly / ny  # stretch to fill the periodic base exactly
    per_layer = nx * ny
    layers = math.ceil(n / per_layer)
    idx = np.arange(n)
    layer, rest = np.divmod(idx, per_layer)
    iy, ix = np.divmod(rest, nx)
    rng = np.random.default_rng(seed + 7919)
    jit = rng.uniform(-jitter * d, jitter * d, size=(3, n))
    x = (ix + 0.5) * ax + jit[0]
    y = (iy + 0.5) * ay + jit[1]
    z = z_start + (layer + 0.5) * a + jit[2]
    return InitialPack(x=np.mod(x, lx), y=np.mod(y, ly), z=z, top=z_start + layers * a)
