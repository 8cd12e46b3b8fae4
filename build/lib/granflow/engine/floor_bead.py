"""One bead resting on the vibrated floor: the known answer that checks the moving floor.

A solid sphere on a plane that oscillates along y as A sin(omega t) rolls without slipping
while friction can hold it: its contact point moves with the plane, so its centre moves at
(2/7) A omega cos(omega t) (the sphere's moment of inertia 2/5 m R^2). When the friction
needed, (2/7) m A omega^2, exceeds mu m g, it slips and its centre lags behind that.

The floor lines are those of the scenes (:func:`granflow.model.floor.wall_lines`,
:func:`granflow.model.floor.move_line`), without rolling resistance.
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
from granflow.model import floor
from granflow.model.material import Material
from granflow.model.scene import G, Vibration

#: vibration periods of rest before the floor moves, and periods recorded
REST_PERIODS = 4
RECORD_PERIODS = 4


@dataclass(frozen=True)
class FloorBeadResult:
    """The first harmonic of a bead's v_y over the last two recorded periods.

    Attributes
    ----------
    amplitude : fitted amplitude of v_y at the vibration frequency (m/s)
    rolling_amplitude : (2/7) A omega, the amplitude if it rolls without slipping (m/s)
    max_speed : largest |v| component along y recorded (m/s)
    """

    amplitude: float
    rolling_amplitude: float
    max_speed: float

    @property
    def ratio(self) -> float:
        """amplitude / rolling_amplitude (NaN at Gamma = 0)."""
        return self.amplitude / self.rolling_amplitude if self.rolling_amplitude else math.nan


def render_input(material: Material, vibration: Vibration, *, lx: float, ly: float,
                 x0: float, y0: float, steps_per_period: int = 248,
                 trajectory: str = "vy.txt") -> str:
    """LIGGGHTS input of a bead at (x0, y0) on the floor of an ``lx`` x ``ly`` base (m)."""
    d = material.d
    dt = vibration.period / steps_per_period
    # the scenes' choice: a moving mesh plane, or the still primitive plane (Gamma = 0 or
    # vibration.floor = "still", where only the bed spheres would move)
    mesh = floor.uses_mesh(vibration.floor, vibration.active)
    if mesh:
        move = floor.move_line(vibration.amplitude, vibration.period)
    else:
        move = f"# Gamma = {vibration.gamma:g}, floor {vibration.floor}: the floor stays still"
    text = Template(resources.files("granflow").joinpath("templates", "floor_bead.in")
                    .read_text())
    return text.substitute(
        floor_kind="moving" if mesh else "still", lx=_g(lx), ly=_g(ly), gamma=_g(vibration.gamma),
        zlo=_g(-d), zhi=_g(4 * d), skin=_g(d / 2), E=_g(material.youngs_modulus),
        nu=_g(material.poisson_ratio), e=_g(material.restitution), mu=_g(material.friction_pw),
        dt=_g(dt), x0=_g(x0), y0=_g(y0), z0=_g(0.499 * d), d=_g(d),
        density=_g(material.density), g=_g(G),
        floor_wall=floor.wall_lines(mesh, "model hertz tangential history", ""),
        rest_steps=REST_PERIODS * steps_per_period, move_line=move, trajectory=trajectory,
        steps=RECORD_PERIODS * steps_per_period)


def run(material: Material, vibration: Vibration, *, lx: float, ly: float, x0: float,
        y0: float, steps_per_period: int = 248, workdir: str | Path | None = None
        ) -> FloorBeadResult:
    """Run the bead in LIGGGHTS (in ``workdir`` or a temporary directory) and measure it."""
    material = Material(**{**material.__dict__, "rolling_friction": 0.0})
    text = render_input(material, vibration, lx=lx, ly=ly, x0=x0, y0=y0,
                        steps_per_period=steps_per_period)
    if workdir is not None:
        return _run_in(Path(workdir), text, material, vibration, lx, ly, steps_per_period)
    with tempfile.TemporaryDirectory(prefix="granflow-floor-bead-") as tmp:
        return _run_in(Path(tmp), text, material, vibration, lx, ly, steps_per_period)


def first_harmonic(v: np.ndarray, omega: float, dt: float) -> float:
    """Amplitude of the cos/sin(omega t) part of ``v`` sampled every ``dt`` (a mean apart)."""
    t = np.arange(v.size) * dt
    design = np.c_[np.cos(omega * t), np.sin(omega * t), np.ones_like(t)]
    coef, *_ = np.linalg.lstsq(design, v, rcond=None)
    return float(math.hypot(coef[0], coef[1]))


def _run_in(workdir: Path, text: str, material: Material, vibration: Vibration, lx: float,
            ly: float, steps_per_period: int) -> FloorBeadResult:
    workdir.mkdir(parents=True, exist_ok=True)
    if floor.uses_mesh(vibration.floor, vibration.active):
        (workdir / floor.STL_NAME).write_text(floor.stl_text(lx, ly, material.d))
    (workdir / "floor_bead.in").write_text(text)
    liggghts_run.run(workdir / "floor_bead.in", cwd=workdir, log_file=workdir / "log.liggghts")
    vy = np.loadtxt(workdir / "vy.txt", comments=("#", "vy"), ndmin=1)
    last = vy[-2 * steps_per_period:]  # the start-up transient has died out by then
    dt = vibration.period / steps_per_period
    return FloorBeadResult(amplitude=first_harmonic(last, vibration.omega, dt),
                           rolling_amplitude=2 / 7 * vibration.amplitude * vibration.omega,
                           max_speed=float(np.abs(vy).max()))


def _g(x: float) -> str:
    return repr(float(x))
