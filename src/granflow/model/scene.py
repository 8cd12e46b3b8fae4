"""The typed description of one simulated scene, built from the validated config.

Every physical parameter of a run lives in one frozen dataclass tree (``Scene``): material,
base box, rough bed, tilt, particle count, vibration and timing. SI units throughout; the
``*_over_d`` fields are the paper's dimensionless inputs and are converted here, once.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from typing import Any, Mapping

from granflow.core.schema import default, node
from granflow.model import bed as bed_model
from granflow.model import contact
from granflow.model.material import Material, require

G = 9.81  # m/s^2, gravitational acceleration used everywhere in granflow
#: LIGGGHTS atom types of a scene: the flowing beads and the bed spheres (the floor wall
#: takes the bed's material)
FLOW_TYPE = 1
BED_TYPE = 2

#: beads per d^3 of pile height and base area implied by the paper's Fig. 2 caption
#: (N = 62500 <-> H/d = 25 on a 20d x 100d base), see docs/reference/table2.md
BEADS_PER_D3 = 62500 / (25 * 20 * 100)
#: the paper's base, in units of d^2, on which the N of Table 2 are given
PAPER_BASE_AREA_D2 = 20 * 100


def steps_in_period(period: float, dt: float, samples_per_period: int) -> int:
    """Time steps in one vibration ``period`` (s) at a requested step ``dt`` (s): the
    fewest, a multiple of ``samples_per_period``, whose step is at most ``dt``."""
    k = samples_per_period
    return k * max(1, math.ceil(period / (k * dt) - 1e-9))


@dataclass(frozen=True)
class Box:
    """Periodic base of the chute, ``lx`` along the flow and ``ly`` along the vibration."""

    lx_over_d: float
    ly_over_d: float

    def lx(self, d: float) -> float:
        return self.lx_over_d * d

    def ly(self, d: float) -> float:
        return self.ly_over_d * d

    def area_d2(self) -> float:
        return self.lx_over_d * self.ly_over_d


@dataclass(frozen=True)
class Bed:
    """Rough bed of fixed spheres of diameter lambda resting on a flat wall at z = 0.

    ``lambda_over_d`` is a grid row's (the 3.0 here is not a config default: the paper's
    d/lambda = 1/3 for a hand-built bed); ``coverage`` defaults to the schema's and
    ``coverage_reading`` to ``area`` (projected area fraction, RSA; ``volume``: volume
    fraction of the layer lambda thick, settled; :mod:`granflow.model.bed`).
    """

    lambda_over_d: float = 3.0
    coverage: float = default("bed", "coverage")
    #: no schema default: an absent ``bed.coverage_reading`` is "area" (granflow.model.bed)
    coverage_reading: str = "area"

    def __post_init__(self) -> None:
        require(self.lambda_over_d > 0, "bed.lambda_over_d", self.lambda_over_d,
                 "lambda/d > 0")
        require(0.0 < self.coverage <= 0.5, "bed.coverage", self.coverage,
                 "0 < coverage <= 0.5 (random sequential adsorption jams at "
                 f"{bed_model.RSA_JAMMING})")
        require(self.coverage_reading in ("area", "volume"), "bed.coverage_reading",
                 self.coverage_reading, "'area' or 'volume'")

    @property
    def roughness(self) -> float:
        """The paper's relative roughness d/lambda."""
        return 1.0 / self.lambda_over_d


@dataclass(frozen=True)
class Vibration:
    """Transverse (y) sinusoidal vibration of the bed: Gamma = A (2 pi f)^2 / g."""

    #: a grid point's (0, no vibration, for a hand-built scene: not a config default)
    gamma: float = 0.0
    frequency: float = default("vibration", "frequency")
    #: "moving": the flat floor under the bed spheres vibrates with them (Section 2.1);
    #: "still": only the bed spheres move (see granflow.model.floor)
    floor: str = default("vibration", "floor")

    def __post_init__(self) -> None:
        require(self.gamma >= 0, "vibration.gamma", self.gamma, "Gamma >= 0")
        require(self.frequency > 0, "vibration.frequency", self.frequency, "f > 0 Hz")
        require(self.floor in ("moving", "still"), "vibration.floor", self.floor,
                 "'moving' or 'still'")

    @property
    def active(self) -> bool:
        return self.gamma > 0

    @property
    def period(self) -> float:
        return 1.0 / self.frequency

    @property
    def omega(self) -> float:
        return 2 * math.pi * self.frequency

    @property
    def amplitude(self) -> float:
        """A = Gamma g / (2 pi f)^2 (m)."""
        return self.gamma * G / self.omega**2


@dataclass(frozen=True)
class Timing:
    """Requested time step and durations (s). ``dt`` is resolved in :class:`Scene`.

    The defaults are the config schema's (``timing``); ``dt`` has none there (every preset
    sets it): the 5e-5 s here serves hand-built scenes.
    """

    dt: float = 5.0e-5
    settle_time: float = default("timing", "settle_time")
    tilt_time: float = default("timing", "tilt_time")
    segment_time: float = default("timing", "segment_time")
    max_time: float = default("timing", "max_time")
    average_time: float = default("timing", "average_time")
    samples_per_period: int = default("timing", "samples_per_period")
    contact_samples_per_period: int = default("timing", "contact_samples_per_period")
    thermo_every: int = default("timing", "thermo_every")
    #: largest allowed dt as a fraction of the Rayleigh time and of the Hertz contact time
    max_dt_rayleigh_fraction: float = default("timing", "max_dt_rayleigh_fraction")
    max_dt_collision_fraction: float = default("timing", "max_dt_collision_fraction")
    impact_speed: float = default("timing", "impact_speed")
    allow_unstable_dt: bool = default("timing", "allow_unstable_dt")
    #: tilt first to this steeper angle (deg) and hold it for launch_time, so that the pile
    #: flows before it is brought down to theta; 0 (or <= theta) means no launch
    launch_theta: float = default("timing", "launch_theta")
    launch_time: float = default("timing", "launch_time")

    def __post_init__(self) -> None:
        require(self.dt > 0, "timing.dt", self.dt, "dt > 0 s")
        require(0.0 <= self.launch_theta < 90.0, "timing.launch_theta", self.launch_theta,
                 "0 <= launch_theta < 90 deg")
        for key in ("settle_time", "tilt_time", "segment_time", "max_time", "average_time",
                    "launch_time"):
            value = getattr(self, key)
            require(value >= 0, f"timing.{key}", value, ">= 0 s")
        require(self.segment_time > 0, "timing.segment_time", self.segment_time, "> 0 s")
        require(self.samples_per_period >= 1, "timing.samples_per_period",
                 self.samples_per_period, ">= 1")
        require(self.contact_samples_per_period >= 1, "timing.contact_samples_per_period",
                 self.contact_samples_per_period, ">= 1")


@dataclass(frozen=True)
class Scene:
    """One chute-flow scene: everything a LIGGGHTS run needs, in SI units.

    ``n_particles`` is the number of flowing beads. The time step actually used
    (``dt``) is the requested one lowered so that one vibration period is an exact
    multiple of ``samples_per_period`` steps; ``dt`` divides the period exactly.
    """

    material: Material
    box: Box
    bed: Bed
    theta_deg: float
    n_particles: int
    vibration: Vibration
    timing: Timing
    seed: int = default("", "seed")
    mpi_ranks: int = 1
    neighbor_skin_over_d: float = default("parallel", "neighbor_skin_over_d")

    def __post_init__(self) -> None:
        require(0.0 <= self.theta_deg < 90.0, "theta", self.theta_deg, "0 <= theta < 90 deg")
        lam = self.bed.lambda_over_d
        require(self.box.lx_over_d >= 2 * lam, "box.lx_over_d", self.box.lx_over_d,
                 f">= 2 lambda/d = {2 * lam:g} (a base narrower than 2 lambda)")
        require(self.box.ly_over_d >= 2 * lam, "box.ly_over_d", self.box.ly_over_d,
                 f">= 2 lambda/d = {2 * lam:g} (a base narrower than 2 lambda)")
        require(self.box.lx_over_d >= 1 and self.box.ly_over_d >= 1, "box",
                 (self.box.lx_over_d, self.box.ly_over_d),
                 "a base at least one bead wide along x and y")
        if self.bed.coverage_reading == "area":  # random sequential adsorption (model.bed)
            n_bed, area = bed_model.rounded_area(self.box.lx_over_d, self.box.ly_over_d, lam,
                                                 self.bed.coverage)
            require(area <= bed_model.RSA_JAMMING, "bed.coverage", self.bed.coverage,
                    f"a coverage whose whole number of bed spheres on the "
                    f"{self.box.lx_over_d:g}d x {self.box.ly_over_d:g}d base covers at most "
                    f"{bed_model.RSA_JAMMING} of it, where random sequential adsorption "
                    f"jams ({n_bed} spheres of diameter {lam:g}d would cover {area:.3f}; "
                    "lower bed.coverage or widen the base)")
        n_layer = max(1, self.one_layer())
        require(self.n_particles >= n_layer, "n_beads", self.n_particles,
                 f"n_beads >= {n_layer} (one layer of beads on the {self.box.lx_over_d:g}d x "
                 f"{self.box.ly_over_d:g}d base)")
        seed_max = node("seed")["maximum"]
        require(1 <= self.seed <= seed_max, "seed", self.seed,
                f"an integer from 1 to {seed_max} (the schema's range)")
        require(self.mpi_ranks >= 1, "mpi_ranks", self.mpi_ranks, ">= 1")
        if not self.timing.allow_unstable_dt:
            t_r = contact.rayleigh_time(self.material)
            t_c = contact.hertz_collision_time(self.material, self.timing.impact_speed)
            f_r = self.timing.max_dt_rayleigh_fraction
            f_c = self.timing.max_dt_collision_fraction
            require(self.dt <= f_r * t_r, "timing.dt", self.timing.dt,
                     f"dt <= {f_r:g} x Rayleigh time = {f_r * t_r:.3g} s (unstable above; "
                     "set timing.allow_unstable_dt: true to override)")
            require(self.dt <= f_c * t_c, "timing.dt", self.timing.dt,
                     f"dt <= {f_c:g} x Hertz contact time at {self.timing.impact_speed:g} m/s "
                     f"= {f_c * t_c:.3g} s (collisions unresolved above; set "
                     "timing.allow_unstable_dt: true to override)")

    # ---- geometry ---------------------------------------------------------------------
    @property
    def d(self) -> float:
        return self.material.d

    @property
    def lx(self) -> float:
        return self.box.lx(self.d)

    @property
    def ly(self) -> float:
        return self.box.ly(self.d)

    @property
    def bed_diameter(self) -> float:
        return self.bed.lambda_over_d * self.d

    @property
    def bed_top(self) -> float:
        """Top of the bed spheres (m): depth profiles measure z from here."""
        return self.bed_diameter

    def one_layer(self) -> int:
        """Beads in one square-packed layer on the base (the smallest allowed N)."""
        return int(math.floor(self.box.lx_over_d) * math.floor(self.box.ly_over_d))

    def nominal_height_over_d(self) -> float:
        """Pile height h/d implied by N on this base, with the paper's N <-> H/d relation."""
        return self.n_particles / (BEADS_PER_D3 * self.box.area_d2())

    # ---- time -------------------------------------------------------------------------
    @property
    def steps_per_period(self) -> int:
        """Time steps in one vibration period: a multiple of samples_per_period."""
        return steps_in_period(self.vibration.period, self.timing.dt,
                               self.timing.samples_per_period)

    @property
    def dt(self) -> float:
        """The time step used: the vibration period divided by an integer."""
        return self.vibration.period / self.steps_per_period

    @property
    def sample_every(self) -> int:
        return self.steps_per_period // self.timing.samples_per_period

    @property
    def contact_sample_every(self) -> int:
        return self.steps_per_period // min(self.timing.contact_samples_per_period,
                                            self.steps_per_period)

    @property
    def launched(self) -> bool:
        """Whether the scene passes through a flowing launch at a steeper angle."""
        return self.timing.launch_theta > self.theta_deg

    def preparation_steps(self) -> int:
        """Steps of the settle-and-tilt stage (settle, tilt, and the launch if any)."""
        t = self.timing
        steps = self.steps(t.settle_time) + self.steps(t.tilt_time)
        if self.launched:
            steps += self.steps(t.launch_time) + self.steps(t.tilt_time)
        return steps

    def steps(self, seconds: float) -> int:
        """Whole vibration periods' worth of steps covering ``seconds`` (at least 0)."""
        periods = math.ceil(seconds / self.vibration.period - 1e-9)
        return max(0, periods) * self.steps_per_period

    # ---- identity ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        if data["bed"]["coverage_reading"] == "area":  # the default leaves the identity as
            del data["bed"]["coverage_reading"]        # it was before the key existed
        return data

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, indent=1)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Scene":
        return cls(
            material=Material(**data["material"]),
            box=Box(**data["box"]),
            bed=Bed(**data["bed"]),
            theta_deg=float(data["theta_deg"]),
            n_particles=int(data["n_particles"]),
            vibration=Vibration(**data["vibration"]),
            timing=Timing(**data["timing"]),
            seed=int(data.get("seed", cls.seed)),
            mpi_ranks=int(data.get("mpi_ranks", cls.mpi_ranks)),
            neighbor_skin_over_d=float(data.get("neighbor_skin_over_d",
                                                cls.neighbor_skin_over_d)),
        )


def n_for_height(h_over_d: float, box: Box) -> int:
    """Flowing beads giving a pile of height h/d on ``box`` (paper's N <-> H/d relation)."""
    return int(round(BEADS_PER_D3 * box.area_d2() * h_over_d))


def scale_paper_n(n_paper: int, box: Box) -> int:
    """Scale a Table 2 particle count (20d x 100d base) to ``box`` at the same h/d."""
    return int(round(n_paper * box.area_d2() / PAPER_BASE_AREA_D2))


def paper_n(n: int, box: Box) -> int:
    """Table 2's N of ``n`` beads on ``box`` (the inverse of :func:`scale_paper_n`), rounded
    to the paper's multiples of 2500 when within 2 % of one."""
    raw = n * PAPER_BASE_AREA_D2 / box.area_d2()
    near = 2500 * round(raw / 2500)
    return int(near) if near and abs(raw - near) <= 0.02 * near else int(round(raw))
