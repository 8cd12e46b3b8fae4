"""Contact-model time scales and coefficients (paper Appendix A, Table 1).

The time scales bound the stable time step; see ``Scene`` validation.
"""

from __future__ import annotations

import math

from granflow.scene import Material


def rayleigh_time(material: Material) -> float:
    """Rayleigh time T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s)."""
    return (math.pi * material.radius * math.sqrt(material.density / material.shear_modulus)
            / (0.1631 * material.poisson_ratio + 0.8766))


def hertz_collision_time(material: Material, impact_speed: float) -> float:
    """Duration of an elastic Hertz collision of two equal beads at ``impact_speed`` (s).

    t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5), with m* = m/2, R* = R/2, E* = E / (2 (1 - nu^2)).
    """
    if impact_speed <= 0:
        raise ValueError(f"impact_speed = {impact_speed!r} must be > 0 m/s")
    m_eff = material.mass / 2
    r_eff = material.radius / 2
    e_eff = material.youngs_modulus / (2 * (1 - material.poisson_ratio**2))
    return 2.87 * (m_eff**2 / (r_eff * e_eff**2 * impact_speed)) ** 0.2
