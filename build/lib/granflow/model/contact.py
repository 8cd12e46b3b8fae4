"""Contact-model time scales and coefficients (paper Appendix A, Table 1).

Two descriptions of the same Hertz-Mindlin contact live here:

* :func:`table1_coefficients` -- the paper's Table 1 as printed: stiffnesses normalised by
  sqrt(delta_n) (``k_n* = k_n / sqrt(delta_n)``) and damping coefficients normalised by
  delta_n^(1/4), written in terms of E, nu, e, d and the bead mass m.
* :func:`liggghts_hertz` -- what LIGGGHTS 3.8 (``model hertz tangential history``) computes
  for one contact at overlap delta_n, from the effective quantities Y*, G*, R*, m* of
  :func:`effective_parameters` (gran_model_hertz manual page; normal_model_hertz.h and
  global_properties.cpp in LIGGGHTS-PUBLIC).

:func:`compare_table1_liggghts` evaluates both at one overlap. What it shows (tested in
``tests/test_contact.py``):

* Particle/particle: all four coefficients agree to rounding, once Table 1's delta_n^(1/2)
  and delta_n^(1/4) are put back. (Table 1 labels the last row gamma_t/delta_t^(1/4); the
  factor is delta_n^(1/4), since k_t grows with sqrt(delta_n), not with delta_t.)
* Particle/wall: LIGGGHTS treats the wall as a body of the *same* E and nu (the wall has an
  atom type of its own whose material we set equal to the beads'), infinitely large
  (R* = R) and infinitely heavy (m* = m). Then k_n*, k_t* agree to rounding. The damping rows
  of Table 1 contain sqrt(sqrt(2) m k*): that equals LIGGGHTS' sqrt(m* k*_wall) only if the
  k* inside is the *particle/particle* one (k*_wall = sqrt(2) k*_pp). Read with the wall
  column's own k*, as the table literally says, Table 1's wall damping is 2^(1/4) = 1.189
  times LIGGGHTS'. granflow uses LIGGGHTS' value; the table's is kept as printed.
* Sign of damping: both give gamma >= 0 (beta < 0 for e < 1). LIGGGHTS applies
  F_n = k_n delta_n - gamma_n v_n with v_n = (v_i - v_j) . n_ij < 0 while approaching, so the
  damping always opposes the motion. The paper writes F_n = k_n delta_n n + gamma_n v_n, which
  dissipates only if its v_n is the approach rate; it is the same force.

Units: SI throughout (m, kg, s, Pa, N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from granflow.model.material import Material

SQRT_5_OVER_6 = math.sqrt(5.0 / 6.0)
#: Table 1 particle/wall damping over LIGGGHTS' when the table's k* is read as the wall's own
TABLE1_WALL_DAMPING_FACTOR = 2.0 ** 0.25


def rayleigh_time(material: Material) -> float:
    """Rayleigh time T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s)."""
    return (math.pi * material.radius * math.sqrt(material.density / material.shear_modulus)
            / (0.1631 * material.poisson_ratio + 0.8766))


def hertz_collision_time(material: Material, impact_speed: float, wall: bool = False) -> float:
    """Duration of an elastic Hertz collision at ``impact_speed`` (s).

    t_c = 2.87 (m*^2 / (R* Y*^2 v))^(1/5). Two equal beads (default): m* = m/2, R* = R/2,
    Y* = E / (2 (1 - nu^2)). ``wall=True``: a bead on a flat wall of the same material,
    m* = m, R* = R, same Y* (see :func:`effective_parameters`). ``impact_speed`` is the
    relative normal speed (m/s). Damping (e < 1) lengthens the contact by a few percent.
    """
    if impact_speed <= 0:
        raise ValueError(f"impact_speed = {impact_speed!r} must be > 0 m/s")
    eff = effective_parameters(material, wall=wall)
    return 2.87 * (eff.m_eff**2 / (eff.r_eff * eff.y_eff**2 * impact_speed)) ** 0.2


def damping_ratio(restitution: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) (dimensionless, <= 0), Table 1 and LIGGGHTS."""
    if not 0.0 < restitution <= 1.0:
        raise ValueError(f"restitution = {restitution!r} must be in (0, 1]")
    log_e = math.log(restitution)
    return log_e / math.sqrt(log_e**2 + math.pi**2)


# ---- Table 1 ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Table1Coefficients:
    """Table 1 of the paper, one column (particle/particle or particle/wall).

    Attributes
    ----------
    kn_star : k_n / sqrt(delta_n) (N m^-3/2)
    kt_star : k_t / sqrt(delta_n) (N m^-3/2)
    gamma_n_star : gamma_n / delta_n^(1/4) (kg s^-1 m^-1/4), >= 0
    gamma_t_star : gamma_t / delta_n^(1/4) (kg s^-1 m^-1/4), >= 0
    """

    kn_star: float
    kt_star: float
    gamma_n_star: float
    gamma_t_star: float

    def at(self, delta_n: float) -> "ContactCoefficients":
        """The per-contact coefficients at overlap ``delta_n`` (m)."""
        _check_overlap(delta_n)
        s, q = math.sqrt(delta_n), delta_n ** 0.25
        return ContactCoefficients(delta_n=delta_n, kn=self.kn_star * s, kt=self.kt_star * s,
                                   gamma_n=self.gamma_n_star * q, gamma_t=self.gamma_t_star * q)


def table1_coefficients(material: Material, wall: bool = False,
                        wall_damping_uses_pp_stiffness: bool = False) -> Table1Coefficients:
    """Table 1 of the paper, as printed, for ``material``.

    Particle/particle: k_n* = E sqrt(d) / (3 (1 - nu^2)), k_t* = 3 (1 - nu)/(2 - nu) k_n*,
    gamma_n* = -sqrt(5/2) beta sqrt(m k_n*), gamma_t* = -sqrt(5/3) beta sqrt(m k_t*).
    Particle/wall: k_n* = 2 E sqrt(d/2) / (3 (1 - nu^2)), same k_t*/k_n*,
    gamma_n* = -sqrt(5) beta sqrt(sqrt(2) m k_n*), gamma_t* = -sqrt(10/3) beta sqrt(sqrt(2) m k_t*).

    In the wall damping rows the k* is, by default, the wall column's own (the literal
    reading, 2^(1/4) above LIGGGHTS); ``wall_damping_uses_pp_stiffness=True`` puts the
    particle/particle k* there instead, which reproduces LIGGGHTS exactly.
    Units: see :class:`Table1Coefficients`.
    """
    e_mod, nu, d, m = (material.youngs_modulus, material.poisson_ratio, material.d,
                       material.mass)
    beta = damping_ratio(material.restitution)
    kt_over_kn = 3 * (1 - nu) / (2 - nu)
    kn_pp = e_mod / (3 * (1 - nu**2)) * math.sqrt(d)
    if not wall:
        return Table1Coefficients(
            kn_star=kn_pp, kt_star=kt_over_kn * kn_pp,
            gamma_n_star=-math.sqrt(5 / 2) * beta * math.sqrt(m * kn_pp),
            gamma_t_star=-math.sqrt(5 / 3) * beta * math.sqrt(m * kt_over_kn * kn_pp))
    kn_pw = 2 * e_mod / (3 * (1 - nu**2)) * math.sqrt(d / 2)
    kn_in_damping = kn_pp if wall_damping_uses_pp_stiffness else kn_pw
    return Table1Coefficients(
        kn_star=kn_pw, kt_star=kt_over_kn * kn_pw,
        gamma_n_star=-math.sqrt(5) * beta * math.sqrt(math.sqrt(2) * m * kn_in_damping),
        gamma_t_star=-math.sqrt(10 / 3) * beta
        * math.sqrt(math.sqrt(2) * m * kt_over_kn * kn_in_damping))


# ---- LIGGGHTS' Hertz model ------------------------------------------------------------

@dataclass(frozen=True)
class EffectiveParameters:
    """Effective contact quantities of LIGGGHTS' Hertz model.

    Attributes
    ----------
    y_eff : Y* = 1 / ((1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2) (Pa)
    g_eff : G* = 1 / (2 (2 - nu_1)(1 + nu_1)/E_1 + 2 (2 - nu_2)(1 + nu_2)/E_2) (Pa)
    r_eff : R* = R_1 R_2 / (R_1 + R_2) (m); R for a wall
    m_eff : m* = m_1 m_2 / (m_1 + m_2) (kg); m for a wall
    beta : ln e / sqrt(ln^2 e + pi^2) (dimensionless, <= 0)
    """

    y_eff: float
    g_eff: float
    r_eff: float
    m_eff: float
    beta: float


def effective_parameters(material: Material, wall: bool = False) -> EffectiveParameters:
    """Y*, G*, R*, m*, beta for two equal beads, or a bead and a wall (``wall=True``).

    The wall (``fix wall/gran``) carries an atom type whose E and nu granflow sets equal to the
    beads' (as Table 1 assumes), so Y* and G* are the same for both contacts; it enters as
    R -> infinity (R* = R, LIGGGHTS uses the bead radius) and m -> infinity (m* = m).
    """
    e_mod, nu = material.youngs_modulus, material.poisson_ratio
    y_eff = 1.0 / (2 * (1 - nu**2) / e_mod)
    g_eff = 1.0 / (2 * 2 * (2 - nu) * (1 + nu) / e_mod)
    if wall:
        r_eff, m_eff = material.radius, material.mass
    else:
        r_eff, m_eff = material.radius / 2, material.mass / 2
    return EffectiveParameters(y_eff=y_eff, g_eff=g_eff, r_eff=r_eff, m_eff=m_eff,
                               beta=damping_ratio(material.restitution))


@dataclass(frozen=True)
class ContactCoefficients:
    """Per-contact coefficients at overlap ``delta_n`` (m).

    Attributes
    ----------
    kn, kt : normal and tangential stiffness (N/m); F_n,elastic = kn delta_n
    gamma_n, gamma_t : normal and tangential damping (kg/s), >= 0; F_n,damping = -gamma_n v_n
    """

    delta_n: float
    kn: float
    kt: float
    gamma_n: float
    gamma_t: float


def liggghts_hertz(material: Material, delta_n: float, wall: bool = False) -> ContactCoefficients:
    """Coefficients LIGGGHTS 3.8 ``model hertz tangential history`` uses at overlap ``delta_n``.

    S_n = 2 Y* sqrt(R* delta_n), S_t = 8 G* sqrt(R* delta_n), k_n = 4/3 Y* sqrt(R* delta_n),
    k_t = S_t, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
    (``tangential_damping on``, the default). ``delta_n`` in m; results in N/m and kg/s.
    """
    _check_overlap(delta_n)
    eff = effective_parameters(material, wall=wall)
    root = math.sqrt(eff.r_eff * delta_n)
    s_n = 2 * eff.y_eff * root
    s_t = 8 * eff.g_eff * root
    return ContactCoefficients(
        delta_n=delta_n, kn=4.0 / 3.0 * eff.y_eff * root, kt=s_t,
        gamma_n=-2 * SQRT_5_OVER_6 * eff.beta * math.sqrt(s_n * eff.m_eff),
        gamma_t=-2 * SQRT_5_OVER_6 * eff.beta * math.sqrt(s_t * eff.m_eff))


@dataclass(frozen=True)
class DampedCollision:
    """A damped Hertz collision integrated from LIGGGHTS' force law (no time step error).

    Attributes
    ----------
    restitution : -(normal velocity after) / (before) (dimensionless)
    contact_time : time with delta_n > 0 (s)
    max_overlap : largest delta_n (m)
    """

    restitution: float
    contact_time: float
    max_overlap: float


def damped_hertz_collision(material: Material, impact_speed: float,
                           wall: bool = False) -> DampedCollision:
    """Integrate m* delta'' = -k_n delta - gamma_n delta' (coefficients of :func:`liggghts_hertz`).

    A reference for the LIGGGHTS measurements of :mod:`granflow.engine.collision`: normal impact at
    ``impact_speed`` (m/s), no tangential motion, contact over when delta_n returns to 0
    (LIGGGHTS' default ``limitForce off``, so the force may turn slightly attractive first).
    """
    from scipy.integrate import solve_ivp  # local: the rest of the module needs only math

    if impact_speed <= 0:
        raise ValueError(f"impact_speed = {impact_speed!r} must be > 0 m/s")
    eff = effective_parameters(material, wall=wall)
    kn_star = 4.0 / 3.0 * eff.y_eff * math.sqrt(eff.r_eff)  # k_n / sqrt(delta_n)
    gn_star = (-2 * SQRT_5_OVER_6 * eff.beta
               * math.sqrt(2 * eff.y_eff * math.sqrt(eff.r_eff) * eff.m_eff))  # / delta^(1/4)

    def rhs(_t: float, y: list[float]) -> list[float]:
        delta, rate = max(y[0], 0.0), y[1]
        force = kn_star * delta**1.5 + gn_star * delta**0.25 * rate
        return [rate, -force / eff.m_eff]

    def separated(_t: float, y: list[float]) -> float:
        return y[0]

    separated.terminal = True  # type: ignore[attr-defined]
    separated.direction = -1  # type: ignore[attr-defined]
    t_end = 10 * hertz_collision_time(material, impact_speed, wall=wall)
    sol = solve_ivp(rhs, (0.0, t_end), [0.0, impact_speed], events=separated,
                    rtol=1e-10, atol=[1e-16, 1e-12], dense_output=True)
    if not sol.t_events[0].size:
        raise RuntimeError("damped Hertz collision did not end within 10 elastic contact times")
    t_c = float(sol.t_events[0][0])
    v_out = float(sol.y_events[0][0][1])
    return DampedCollision(restitution=-v_out / impact_speed, contact_time=t_c,
                           max_overlap=float(sol.y[0].max()))


# ---- comparison -----------------------------------------------------------------------

@dataclass(frozen=True)
class ContactComparison:
    """Table 1 and LIGGGHTS evaluated at one overlap, for one kind of contact.

    ``ratio`` maps 'kn', 'kt', 'gamma_n', 'gamma_t' to Table 1 / LIGGGHTS (dimensionless).
    """

    contact: str
    table1: ContactCoefficients
    liggghts: ContactCoefficients

    @property
    def ratio(self) -> dict[str, float]:
        return {key: getattr(self.table1, key) / getattr(self.liggghts, key)
                for key in ("kn", "kt", "gamma_n", "gamma_t")}


def compare_table1_liggghts(material: Material, delta_n: float,
                            wall_damping_uses_pp_stiffness: bool = False
                            ) -> dict[str, ContactComparison]:
    """Table 1 (as printed) vs LIGGGHTS at overlap ``delta_n`` (m).

    Returns {'particle/particle': ..., 'particle/wall': ...}. Expected ratios: 1 everywhere
    except the wall damping rows, 2^(1/4) (:data:`TABLE1_WALL_DAMPING_FACTOR`) unless
    ``wall_damping_uses_pp_stiffness`` (see the module docstring).
    """
    out = {}
    for name, wall in (("particle/particle", False), ("particle/wall", True)):
        t1 = table1_coefficients(material, wall=wall,
                                 wall_damping_uses_pp_stiffness=wall_damping_uses_pp_stiffness)
        out[name] = ContactComparison(contact=name, table1=t1.at(delta_n),
                                      liggghts=liggghts_hertz(material, delta_n, wall=wall))
    return out


def _check_overlap(delta_n: float) -> None:
    if delta_n <= 0:
        raise ValueError(f"delta_n = {delta_n!r} must be > 0 m (an overlapping contact)")
