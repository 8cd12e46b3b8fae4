"""Single binary collisions in LIGGGHTS: measured restitution and contact duration.

Two set-ups, both without gravity and with the paper's contact model (``pair_style gran
model hertz tangential history``, plus ``rolling_friction cdt`` when mu_r > 0):

* two equal beads approaching head-on along x, each at half the impact speed;
* one bead falling normally onto a flat wall (``fix wall/gran ... primitive zplane 0``) whose
  atom type carries the beads' material;
* one bead falling onto a bed sphere of diameter lambda held fixed as in the scenes
  (``fix freeze``, so that the effective mass of the contact is the bead's own).

The input is rendered from ``templates/collision.in``; LIGGGHTS writes the overlap and the
relative normal velocity every step, from which :func:`measure_restitution` takes
e = -(v_n after) / (v_n before) and the contact duration.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from string import Template

import numpy as np

from granflow.engine import liggghts_run
from granflow.model import contact
from granflow.model.material import Material

#: steps of free flight before the beads touch (the half step puts the first contact
#: mid-step rather than exactly on a step boundary)
APPROACH_STEPS = 10.5
#: simulated time after first touch, in elastic Hertz contact times (contact lasts ~1.05)
CONTACT_TIMES_RUN = 2.5


class CollisionError(RuntimeError):
    """The recorded collision is incomplete or not a single clean contact."""


@dataclass(frozen=True)
class CollisionResult:
    """One measured collision.

    Attributes
    ----------
    restitution : -(relative normal velocity after) / (before) (dimensionless)
    contact_time : time with overlap > 0, overlap zero crossings interpolated linearly (s)
    steps_in_contact : recorded steps ending with overlap > 0
    max_overlap : largest overlap reached (m)
    impact_speed : relative normal approach speed asked for (m/s)
    dt : time step (s)
    wall : True for bead/wall and bead/bed sphere, False for bead/bead
    """

    restitution: float
    contact_time: float
    steps_in_contact: int
    max_overlap: float
    impact_speed: float
    dt: float
    wall: bool


def render_input(material: Material, dt: float, impact_speed: float, wall: bool = False,
                 trajectory: str = "collision.txt",
                 approach_steps: float = APPROACH_STEPS,
                 bed_diameter: float | None = None) -> str:
    """The LIGGGHTS input of one collision (text of ``templates/collision.in`` filled in).

    ``dt`` (s) is the time step, ``impact_speed`` (m/s) the relative normal approach speed;
    ``trajectory`` names the file LIGGGHTS writes ``step overlap vn`` to, one line a step.
    ``approach_steps`` (> 1) sets the initial gap to that many steps of free flight; its
    fractional part is the phase of the first touch within a step. ``bed_diameter`` (m), when
    given, replaces the wall by a frozen bed sphere of that diameter (type 2) under the bead.
    """
    if dt <= 0:
        raise ValueError(f"dt = {dt!r} must be > 0 s")
    if impact_speed <= 0:
        raise ValueError(f"impact_speed = {impact_speed!r} must be > 0 m/s")
    if approach_steps <= 1:
        raise ValueError(f"approach_steps = {approach_steps!r} must be > 1")
    d, r, v = material.d, material.radius, impact_speed
    gap = approach_steps * dt * v
    t_c = contact.hertz_collision_time(material, v, wall=wall)
    steps = math.ceil(approach_steps + CONTACT_TIMES_RUN * t_c / dt) + 2
    rolling = material.rolling_friction > 0
    if rolling:
        mu_r = _g(material.rolling_friction)
        rolling_property = ("fix             m5 all property/global coefficientRollingFriction "
                            f"peratomtypepair 2 {mu_r} {mu_r} {mu_r} {mu_r}")
        rolling_model = " rolling_friction cdt"
    else:
        rolling_property = "# no rolling friction (mu_r = 0)"
        rolling_model = ""
    if bed_diameter is not None:
        if bed_diameter <= 0:
            raise ValueError(f"bed_diameter = {bed_diameter!r} must be > 0 m")
        big = bed_diameter / 2
        z0 = r + big + gap
        geometry = dict(
            geometry="bead/bed sphere",
            xlo=_g(-2 * big), xhi=_g(2 * big), ylo=_g(-2 * big), yhi=_g(2 * big),
            zlo=_g(-2 * big), zhi=_g(z0 + 2 * d),
            wall_fix="# no wall: the target is a frozen bed sphere (atom 2)",
            create_atoms=(f"create_atoms    1 single 0.0 0.0 {_g(z0)} units box\n"
                          "create_atoms    2 single 0.0 0.0 0.0 units box"),
            set_velocities=(f"set             atom 2 diameter {_g(bed_diameter)}\n"
                            "group           bedsphere id 2\n"
                            "fix             frz bedsphere freeze\n"
                            f"velocity        all set 0.0 0.0 0.0 units box\n"
                            f"set             atom 1 vz {_g(-v)}"),
            overlap_expr=f"{_g(r + big)}-(z[1]-z[2])", vn_expr="vz[1]-vz[2]")
    elif wall:
        z0 = r + gap
        geometry = dict(
            geometry="bead/wall",
            xlo=_g(-d), xhi=_g(d), ylo=_g(-d), yhi=_g(d), zlo=_g(0.0), zhi=_g(z0 + 2 * d),
            wall_fix=("fix             wall all wall/gran model hertz tangential history"
                      f"{rolling_model} primitive type 2 zplane 0.0"),
            create_atoms=f"create_atoms    1 single 0.0 0.0 {_g(z0)} units box",
            set_velocities=f"velocity        all set 0.0 0.0 {_g(-v)} units box",
            overlap_expr=f"{_g(r)}-z[1]", vn_expr="vz[1]")
    else:
        x0 = r + gap / 2
        geometry = dict(
            geometry="bead/bead",
            xlo=_g(-x0 - 2 * d), xhi=_g(x0 + 2 * d), ylo=_g(-d), yhi=_g(d), zlo=_g(-d),
            zhi=_g(d),
            wall_fix="# no wall",
            create_atoms=(f"create_atoms    1 single {_g(-x0)} 0.0 0.0 units box\n"
                          f"create_atoms    1 single {_g(x0)} 0.0 0.0 units box"),
            set_velocities=(f"set             atom 1 vx {_g(v / 2)}\n"
                            f"set             atom 2 vx {_g(-v / 2)}"),
            overlap_expr=f"{_g(d)}-(x[2]-x[1])", vn_expr="vx[2]-vx[1]")
    return _template().substitute(
        impact_speed=_g(v), dt=_g(dt), skin=_g(d / 2),
        E=_g(material.youngs_modulus), nu=_g(material.poisson_ratio),
        e=_g(material.restitution), mu_pp=_g(material.friction_pp),
        mu_pw=_g(material.friction_pw), rolling_property=rolling_property,
        rolling_model=rolling_model, d=_g(d), density=_g(material.density),
        trajectory=trajectory, thermo_every=max(1, steps // 10), steps=steps, **geometry)


def measure_restitution(material: Material, dt: float, impact_speed: float,
                        wall: bool = False, workdir: str | Path | None = None,
                        approach_steps: float = APPROACH_STEPS,
                        bed_diameter: float | None = None) -> CollisionResult:
    """Run one collision in LIGGGHTS and measure it.

    ``approach_steps``: see :func:`render_input`. Runs in a fresh temporary directory (or in
    ``workdir``, which is kept, when given).
    Raises :class:`CollisionError` if the contact has not ended by the end of the run or
    the beads touch more than once, :class:`granflow.engine.liggghts_run.LiggghtsError` if
    LIGGGHTS fails.
    """
    text = render_input(material, dt, impact_speed, wall=wall, approach_steps=approach_steps,
                        bed_diameter=bed_diameter)
    against_fixed = wall or bed_diameter is not None
    if workdir is not None:
        return _run_in(Path(workdir), text, dt, impact_speed, against_fixed)
    with tempfile.TemporaryDirectory(prefix="granflow-collision-") as tmp:
        return _run_in(Path(tmp), text, dt, impact_speed, against_fixed)


def analyse(trajectory: np.ndarray, dt: float, impact_speed: float, wall: bool
            ) -> CollisionResult:
    """Restitution and contact duration from rows of (step, overlap, v_n)."""
    steps, overlap, vn = trajectory[:, 0], trajectory[:, 1], trajectory[:, 2]
    touching = overlap > 0
    if not touching.any():
        raise CollisionError("the beads never touched")
    first = int(np.argmax(touching))
    last = len(touching) - 1 - int(np.argmax(touching[::-1]))
    if not touching[first:last + 1].all():
        raise CollisionError("the beads touched more than once")
    if first == 0:
        raise CollisionError("the beads touched in the first recorded step")
    if last == len(touching) - 1:
        raise CollisionError("the contact had not ended when the run stopped; run longer")
    t = steps * dt
    t_in = _zero_crossing(t[first - 1], overlap[first - 1], t[first], overlap[first])
    t_out = _zero_crossing(t[last], overlap[last], t[last + 1], overlap[last + 1])
    v_before, v_after = vn[first - 1], vn[-1]
    return CollisionResult(restitution=float(-v_after / v_before),
                           contact_time=float(t_out - t_in),
                           steps_in_contact=int(last - first + 1),
                           max_overlap=float(overlap.max()), impact_speed=impact_speed,
                           dt=dt, wall=wall)


def _run_in(workdir: Path, text: str, dt: float, impact_speed: float, wall: bool
            ) -> CollisionResult:
    workdir.mkdir(parents=True, exist_ok=True)
    infile = workdir / "collision.in"
    infile.write_text(text)
    liggghts_run.run(infile, cwd=workdir, log_file=workdir / "log.liggghts")
    data = np.loadtxt(workdir / "collision.txt", comments=("#", "step"), ndmin=2)
    return analyse(data, dt, impact_speed, wall)


def _zero_crossing(t0: float, y0: float, t1: float, y1: float) -> float:
    """Time at which y crosses zero between (t0, y0) and (t1, y1), linearly."""
    return t0 + (t1 - t0) * y0 / (y0 - y1)


def _template() -> Template:
    return Template(resources.files("granflow").joinpath("templates", "collision.in")
                    .read_text())


def _g(x: float) -> str:
    """A number for the LIGGGHTS input, at full double precision."""
    return repr(float(x))
