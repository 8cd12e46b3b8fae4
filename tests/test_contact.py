"""Contact time scales and Table 1 vs LIGGGHTS' Hertz coefficients (no LIGGGHTS run)."""

from __future__ import annotations

import math

import pytest

from granflow.model import contact
from granflow.model.material import Material

PAPER = Material()  # d = 6 mm, rho = 2500, E = 5e6, nu = 0.45, e = 0.6, mu = 0.5, mu_r = 0.02
#: overlaps (m) at which both descriptions are evaluated: 1e-3 d to 5e-2 d
OVERLAPS = (6e-6, 1e-5, 2.2e-4, 3e-4)


def test_rayleigh_time_of_paper_material():
    # liggghts-facts.md: T_R = 3.78e-4 s
    assert contact.rayleigh_time(PAPER) == pytest.approx(3.78e-4, rel=0.01)


@pytest.mark.parametrize("speed, expected", [(1.0, 0.77e-3), (0.01, 1.9e-3)])
def test_hertz_collision_time_of_paper_material(speed, expected):
    # liggghts-facts.md: 0.77e-3 s at 1 m/s, 1.9e-3 s at 0.01 m/s
    assert contact.hertz_collision_time(PAPER, speed) == pytest.approx(expected, rel=0.03)


def test_hertz_collision_time_scales_as_v_to_minus_one_fifth():
    t1 = contact.hertz_collision_time(PAPER, 1.0)
    assert contact.hertz_collision_time(PAPER, 1e-5) == pytest.approx(t1 * 10, rel=1e-12)


def test_wall_collision_time_is_longer():
    # m* = m, R* = R: t_c grows by (2^2 / 2)^(1/5) = 2^(1/5)
    ratio = contact.hertz_collision_time(PAPER, 1.0, wall=True) / contact.hertz_collision_time(
        PAPER, 1.0)
    assert ratio == pytest.approx(2 ** 0.2, rel=1e-12)


def test_hertz_collision_time_rejects_nonpositive_speed():
    with pytest.raises(ValueError, match="impact_speed"):
        contact.hertz_collision_time(PAPER, 0.0)


def test_damping_ratio():
    # beta(e) = ln e / sqrt(ln^2 e + pi^2); at e = 0.6: ln 0.6 = -0.510826,
    # sqrt(0.260943 + 9.869604) = 3.182852, beta = -0.510826 / 3.182852 = -0.160493
    assert contact.damping_ratio(1.0) == 0.0  # elastic: no damping
    assert contact.damping_ratio(0.6) == pytest.approx(-0.160493, rel=1e-5)
    # more dissipation, more (negative) damping
    assert contact.damping_ratio(0.1) < contact.damping_ratio(0.6) < contact.damping_ratio(0.9)


def test_effective_parameters():
    # the paper's beads (E = 5e6 Pa, nu = 0.45, d = 6 mm, rho = 2500 kg/m^3), by hand:
    #   Y* = E / (2 (1 - nu^2))          = 5e6 / (2 x 0.7975)      = 3.13480e6 Pa
    #   G* = E / (4 (2 - nu) (1 + nu))   = 5e6 / (4 x 1.55 x 1.45) = 5.56174e5 Pa
    #   R* = R / 2 = 1.5e-3 m;  m = rho pi d^3 / 6 = 2.82743e-4 kg, m* = m / 2 = 1.41372e-4 kg
    pp = contact.effective_parameters(PAPER)
    pw = contact.effective_parameters(PAPER, wall=True)
    assert pp.y_eff == pytest.approx(3.13480e6, rel=1e-5)
    assert pp.g_eff == pytest.approx(5.56174e5, rel=1e-5)
    assert (pp.r_eff, pp.m_eff) == pytest.approx((1.5e-3, 1.41372e-4), rel=1e-5)
    # the wall: same material (same Y*, G*), R -> infinity, m -> infinity: R* = R, m* = m
    assert (pw.y_eff, pw.g_eff) == (pp.y_eff, pp.g_eff)
    assert (pw.r_eff, pw.m_eff) == pytest.approx((3e-3, 2.82743e-4), rel=1e-5)


@pytest.mark.parametrize("delta, force", [
    # F = 4/3 Y* sqrt(R*) delta^(3/2); 4/3 x 3.13480e6 x sqrt(1.5e-3) = 1.61880e5 N m^-3/2
    (1e-5, 5.11910e-3),   # x (1e-5)^1.5 = 3.16228e-8
    (3e-4, 0.841154),     # x (3e-4)^1.5 = 5.19615e-6
])
def test_liggghts_force_is_hertz(delta, force):
    c = contact.liggghts_hertz(PAPER, delta)
    assert c.kn * delta == pytest.approx(force, rel=1e-5)
    # Hertz: four times the overlap, eight times the force
    assert contact.liggghts_hertz(PAPER, 4 * delta).kn * 4 * delta == pytest.approx(
        8 * force, rel=1e-5)
    assert c.gamma_n > 0 and c.gamma_t > 0  # >= 0 as in the manual; F_d = -gamma_n v_n


@pytest.mark.parametrize("delta", OVERLAPS)
def test_table1_equals_liggghts_particle_particle(delta):
    ratio = contact.compare_table1_liggghts(PAPER, delta)["particle/particle"].ratio
    assert ratio == pytest.approx({"kn": 1, "kt": 1, "gamma_n": 1, "gamma_t": 1}, rel=1e-12)


@pytest.mark.parametrize("delta", OVERLAPS)
def test_table1_vs_liggghts_particle_wall(delta):
    ratio = contact.compare_table1_liggghts(PAPER, delta)["particle/wall"].ratio
    # Stiffnesses agree to rounding (the wall has the beads' E and nu, R* = R).
    assert ratio["kn"] == pytest.approx(1, rel=1e-12)
    assert ratio["kt"] == pytest.approx(1, rel=1e-12)
    # Damping: Table 1 prints sqrt(sqrt(2) m k*). With the wall column's own k* (which is
    # sqrt(2) times the particle/particle k*) that is 2^(1/4) = 1.189 times LIGGGHTS'
    # sqrt(m* k*_wall), m* = m. The printed formula is right only if its k* is the
    # particle/particle one -- see the next test. granflow simulates LIGGGHTS' value.
    assert ratio["gamma_n"] == pytest.approx(2 ** 0.25, rel=1e-12)
    assert ratio["gamma_t"] == pytest.approx(2 ** 0.25, rel=1e-12)


@pytest.mark.parametrize("delta", OVERLAPS)
def test_table1_wall_damping_with_particle_stiffness_equals_liggghts(delta):
    comparison = contact.compare_table1_liggghts(PAPER, delta,
                                                 wall_damping_uses_pp_stiffness=True)
    for name in ("particle/particle", "particle/wall"):
        assert comparison[name].ratio == pytest.approx(
            {"kn": 1, "kt": 1, "gamma_n": 1, "gamma_t": 1}, rel=1e-12)


def test_table1_stiffness_ratio_and_wall_stiffness():
    pp = contact.table1_coefficients(PAPER)
    pw = contact.table1_coefficients(PAPER, wall=True)
    # k_t / k_n = 3 (1 - nu) / (2 - nu) = 3 x 0.55 / 1.55 = 1.064516 at nu = 0.45
    assert pp.kt_star / pp.kn_star == pytest.approx(1.064516, rel=1e-6)
    assert pw.kn_star / pp.kn_star == pytest.approx(math.sqrt(2))


def test_table1_normalisation_by_overlap():
    t1 = contact.table1_coefficients(PAPER)
    c1, c16 = t1.at(1e-5), t1.at(16e-5)
    assert c16.kn / c1.kn == pytest.approx(4)  # k ~ sqrt(delta_n)
    assert c16.gamma_n / c1.gamma_n == pytest.approx(2)  # gamma ~ delta_n^(1/4)
    assert c16.gamma_t / c1.gamma_t == pytest.approx(2)


def test_overlap_must_be_positive():
    with pytest.raises(ValueError, match="delta_n"):
        contact.liggghts_hertz(PAPER, 0.0)


@pytest.mark.parametrize("wall", [False, True])
@pytest.mark.parametrize("speed", [0.01, 1.0])
def test_damped_hertz_collision(speed, wall):
    # LIGGGHTS' beta makes e exact and speed independent; damping lengthens the elastic
    # contact by a constant factor (1.063 at e = 0.6)
    ref = contact.damped_hertz_collision(PAPER, speed, wall=wall)
    assert ref.restitution == pytest.approx(0.6, abs=1e-6)
    elastic = contact.hertz_collision_time(PAPER, speed, wall=wall)
    assert ref.contact_time / elastic == pytest.approx(1.0634, abs=5e-4)
