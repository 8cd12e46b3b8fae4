"""The bead and bed material (Section 2.1 and Table 1 of the paper), and the scene error type.

The bottom of the model layer: the contact model (:mod:`granflow.model.contact`) and the
scene (:mod:`granflow.model.scene`) both read a :class:`Material`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from granflow.core.schema import default


class SceneError(ValueError):
    """A scene parameter outside its allowed range; the message names key, value and range."""


def require(ok: bool, key: str, value: Any, allowed: str) -> None:
    if not ok:
        raise SceneError(f"{key} = {value!r} is not allowed: {allowed}")


@dataclass(frozen=True)
class Material:
    """Bead (and bed) material, Section 2.1 of the paper.

    Parameters are SI: ``d`` (m), ``density`` (kg/m^3), ``youngs_modulus`` (Pa). The
    defaults are the config schema's (``material``): the paper's glass beads.
    """

    d: float = default("material", "d")
    density: float = default("material", "density")
    youngs_modulus: float = default("material", "youngs_modulus")
    poisson_ratio: float = default("material", "poisson_ratio")
    restitution: float = default("material", "restitution")
    friction_pp: float = default("material", "friction_pp")
    friction_pw: float = default("material", "friction_pw")
    rolling_friction: float = default("material", "rolling_friction")
    #: torsionTorque of LIGGGHTS' rolling_friction cdt (its default off; Appendix A of the
    #: paper describes only the rolling torque)
    torsion_torque: bool = default("material", "torsion_torque")

    def __post_init__(self) -> None:
        require(self.d > 0, "material.d", self.d, "d > 0 m")
        require(self.density > 0, "material.density", self.density, "density > 0 kg/m^3")
        # LIGGGHTS refuses E < 5e6 Pa in SI units (gran_model_hertz restrictions)
        require(self.youngs_modulus >= 5.0e6, "material.youngs_modulus", self.youngs_modulus,
                 "E >= 5e6 Pa (LIGGGHTS' lower limit in SI units)")
        require(-1.0 < self.poisson_ratio < 0.5, "material.poisson_ratio", self.poisson_ratio,
                 "-1 < nu < 0.5")
        require(0.0 < self.restitution <= 1.0, "material.restitution", self.restitution,
                 "0 < e <= 1")
        require(self.friction_pp >= 0, "material.friction_pp", self.friction_pp, "mu >= 0")
        require(self.friction_pw >= 0, "material.friction_pw", self.friction_pw, "mu >= 0")
        require(self.rolling_friction >= 0, "material.rolling_friction",
                 self.rolling_friction, "mu_r >= 0")

    @property
    def radius(self) -> float:
        return self.d / 2

    @property
    def mass(self) -> float:
        """Mass of one bead (kg)."""
        return self.density * math.pi * self.d**3 / 6

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2 * (1 + self.poisson_ratio))
