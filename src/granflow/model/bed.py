"""The rough bed: fixed spheres of diameter lambda placed by random sequential adsorption.

The spheres rest on the flat bottom wall (centres at z = lambda/2), so no flowing bead can
pass under them; discs never overlap, periodic images included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class BedError(ValueError):
    """The requested bed cannot be built (coverage unreachable on this base)."""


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
                f"{max_attempts} attempts; lower the coverage (RSA jams near 0.547)")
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
