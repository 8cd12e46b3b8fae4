"""Binary collisions: the generated LIGGGHTS input, and measured restitution/contact time."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from granflow.engine import collision
from granflow.model import contact
from granflow.model.material import Material

PAPER = Material()


# ---- input generation (no LIGGGHTS) ----------------------------------------------------

def test_input_two_beads_has_paper_contact_model():
    text = collision.render_input(PAPER, 1e-6, 1.0)
    assert "atom_style      granular" in text
    assert "pair_style      gran model hertz tangential history rolling_friction cdt" in text
    assert "youngsModulus peratomtype 5000000.0 5000000.0" in text
    assert "poissonsRatio peratomtype 0.45 0.45" in text
    assert "coefficientRestitution peratomtypepair 2 0.6 0.6 0.6 0.6" in text
    assert "coefficientFriction peratomtypepair 2 0.5 0.5 0.5 0.5" in text
    assert "coefficientRollingFriction peratomtypepair 2 0.02" in text
    assert "timestep        1e-06" in text
    assert "fix             gravity" not in text and "wall/gran" not in text
    assert text.count("create_atoms") == 2
    assert "$" not in text.replace("${", "")  # every template field filled


def test_input_without_rolling_friction():
    text = collision.render_input(dataclasses.replace(PAPER, rolling_friction=0.0), 1e-6, 1.0)
    assert "rolling_friction" not in text
    assert "coefficientRollingFriction" not in text


def test_input_wall():
    text = collision.render_input(PAPER, 1e-5, 0.5, wall=True)
    assert ("fix             wall all wall/gran model hertz tangential history "
            "rolling_friction cdt primitive type 2 zplane 0.0") in text
    assert text.count("create_atoms") == 1
    assert "velocity        all set 0.0 0.0 -0.5 units box" in text


def test_input_rejects_bad_arguments():
    with pytest.raises(ValueError, match="dt"):
        collision.render_input(PAPER, 0.0, 1.0)
    with pytest.raises(ValueError, match="impact_speed"):
        collision.render_input(PAPER, 1e-6, -1.0)


def test_analyse_synthetic_trajectory():
    # overlap rises and falls linearly: in contact in steps 3..6, crossings at 2.5 and 6.5
    steps = np.arange(10.0)
    overlap = np.array([-2.5, -1.5, -0.5, 0.5, 1.5, 1.5, 0.5, -0.5, -1.5, -2.5])
    vn = np.array([-1.0, -1, -1, -1, 0, 0, 0.5, 0.5, 0.5, 0.5])
    res = collision.analyse(np.column_stack([steps, overlap, vn]), 0.1, 1.0, False)
    assert res.restitution == pytest.approx(0.5)
    assert res.steps_in_contact == 4
    assert res.contact_time == pytest.approx(0.4)


def test_analyse_refuses_unfinished_contact():
    data = np.array([[0, -1.0, -1.0], [1, 0.5, -0.5], [2, 1.0, 0.0]])
    with pytest.raises(collision.CollisionError, match="not ended"):
        collision.analyse(data, 1e-6, 1.0, False)


# ---- LIGGGHTS runs ---------------------------------------------------------------------

@pytest.mark.liggghts
@pytest.mark.parametrize("wall", [False, True], ids=["bead-bead", "bead-wall"])
@pytest.mark.parametrize("dt, speed", [(1e-6, 1.0), (5e-6, 0.5)])
def test_restitution_at_resolved_time_step(liggghts_available, dt, speed, wall):
    res = collision.measure_restitution(PAPER, dt, speed, wall=wall)
    assert res.restitution == pytest.approx(0.60, abs=0.01)
    # damping lengthens the elastic Hertz contact by 6.3 % at e = 0.6 (the damped ODE of
    # contact.damped_hertz_collision gives 1.0634 at every speed), hence the loose bound on
    # the elastic time and the tight one on the damped reference
    elastic = contact.hertz_collision_time(PAPER, speed, wall=wall)
    assert 1.0 < res.contact_time / elastic < 1.08
    damped = contact.damped_hertz_collision(PAPER, speed, wall=wall)
    assert res.contact_time == pytest.approx(damped.contact_time, rel=0.01)
    assert res.max_overlap == pytest.approx(damped.max_overlap, rel=0.01)
    assert res.steps_in_contact == pytest.approx(res.contact_time / dt, abs=1.5)


@pytest.mark.liggghts
def test_workdir_is_kept(liggghts_available, tmp_path):
    res = collision.measure_restitution(PAPER, 5e-6, 1.0, workdir=tmp_path / "run")
    assert (tmp_path / "run" / "collision.in").exists()
    assert (tmp_path / "run" / "collision.txt").exists()
    assert res.steps_in_contact > 100


@pytest.mark.liggghts
@pytest.mark.parametrize("wall", [False, True], ids=["bead-bead", "bead-wall"])
def test_restitution_at_coarse_time_step(liggghts_available, wall):
    # dt = 1e-4 s (0.26 T_R, ~8 steps per contact at 1 m/s): the restitution depends on where
    # in a step the beads first touch; benchmarks/restitution_vs_dt.py found e = 0.57-0.62
    # over four phases (mean 0.595). Here: two phases, within 0.05 of the input.
    for approach in (10.125, 10.625):
        res = collision.measure_restitution(PAPER, 1e-4, 1.0, wall=wall,
                                            approach_steps=approach)
        assert res.restitution == pytest.approx(0.60, abs=0.05)
        assert 6 <= res.steps_in_contact <= 11


def test_input_rejects_too_short_approach():
    with pytest.raises(ValueError, match="approach_steps"):
        collision.render_input(PAPER, 1e-6, 1.0, approach_steps=0.5)


@pytest.mark.liggghts
def test_bead_on_frozen_bed_sphere_has_the_input_restitution(liggghts_available):
    # the scenes freeze the bed (fix freeze): the contact's effective mass is the bead's, as
    # for an immovable sphere, so the damped Hertz law gives back e = 0.6 exactly (up to dt)
    res = collision.measure_restitution(PAPER, 1e-6, 1.0, bed_diameter=3 * PAPER.d)
    assert res.restitution == pytest.approx(0.60, abs=0.005)
    # R* = R r / (R + r) = 3/8 d instead of the wall's d/2: a softer contact, a longer one
    wall = collision.measure_restitution(PAPER, 1e-6, 1.0, wall=True)
    assert res.contact_time > wall.contact_time
    assert res.contact_time / wall.contact_time == pytest.approx((0.375 / 0.5) ** -0.2,
                                                                 rel=0.01)
