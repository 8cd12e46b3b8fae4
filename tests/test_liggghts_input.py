import re

import pytest
from helpers import tiny_scene

from granflow.engine import liggghts_input as li
from granflow.model.material import Material
from granflow.model.scene import Timing, Vibration


def _segment(scene, **kw):
    return li.segment_input(scene, segment=1, restart_in="in.restart", restart_out="out.restart",
                            atom_dump="a.dump", contact_dump="c.contacts",
                            segment_steps=2 * scene.steps_per_period, **kw)


def test_rolling_friction_only_when_mu_r_positive():
    with_rf = _segment(tiny_scene())
    assert "rolling_friction cdt" in with_rf and "coefficientRollingFriction" in with_rf
    without = _segment(tiny_scene(material=Material(rolling_friction=0.0)))
    assert "rolling_friction" not in without.replace("# no rolling friction", "")
    assert "coefficientRollingFriction" not in without


def test_vibration_fix_only_when_gamma_positive():
    still = _segment(tiny_scene())
    assert "fix move" not in still and "wiggle" not in still
    scene = tiny_scene(vibration=Vibration(gamma=2.13))
    vib = _segment(scene)
    m = re.search(r"fix\s+vibrate bed move wiggle 0.0 (\S+) 0.0 (\S+)", vib)
    assert m, vib
    assert float(m.group(1)) == pytest.approx(scene.vibration.amplitude, rel=1e-9)
    assert float(m.group(2)) == pytest.approx(0.0245, rel=1e-9)
    assert "NULL" not in vib


def test_tilted_gravity_and_periodic_box():
    scene = tiny_scene(theta_deg=30)
    text = _segment(scene)
    assert "boundary        p p fm" in text
    m = re.search(r"gravity 9.81 vector (\S+) 0.0 (\S+)", text)
    assert float(m.group(1)) == pytest.approx(0.5)
    assert float(m.group(2)) == pytest.approx(-(3**0.5) / 2)


def test_dumps_only_the_reduced_columns():
    scene = tiny_scene()
    text = _segment(scene)
    m = re.search(r"dump\s+atoms all custom (\d+) a.dump (.*)", text)
    assert int(m.group(1)) == scene.sample_every
    assert m.group(2).split() == ["id", "type", "x", "y", "z", "vx", "vy", "vz", "radius"]
    assert "pair/gran/local pos id force" in text


def test_segment_must_be_whole_periods():
    scene = tiny_scene()
    with pytest.raises(ValueError, match="not a multiple"):
        li.segment_input(scene, segment=1, restart_in="a", restart_out="b", atom_dump="c",
                         contact_dump="d", segment_steps=scene.steps_per_period + 1)


def test_settle_then_tilt_and_data_file(tmp_path):
    scene = tiny_scene()
    info = li.write_scene_files(scene, tmp_path)
    settle = (tmp_path / "settle.in").read_text()
    assert settle.index("vector 0.0 0.0 -1.0") < settle.index("v_gx")
    assert f"run             {scene.steps(scene.timing.settle_time)}" in settle
    data = (tmp_path / "initial.data").read_text().splitlines()
    n_atoms = int(data[2].split()[0])
    assert n_atoms == info["n_bed"] + scene.n_particles
    atoms = [l.split() for l in data[data.index("Atoms") + 2:] if l.strip()]
    assert len(atoms) == n_atoms
    bed = [a for a in atoms if a[1] == "2"]
    assert len(bed) == info["n_bed"] and all(int(a[0]) <= info["n_bed"] for a in bed)


def test_delete_block_for_probes():
    text = _segment(tiny_scene(), delete_above=0.05)
    assert "region          cut block INF INF INF INF 0.05 INF" in text
    assert "delete_atoms    region cut compress no" in text


def test_launch_through_a_steeper_angle_only_when_asked():
    plain = li.settle_input(tiny_scene(theta_deg=22), "d", "r")
    assert plain.count("run ") == 2 and "hold theta" not in plain
    scene = tiny_scene(theta_deg=22, timing=Timing(dt=1e-4, launch_theta=30, launch_time=0.5))
    text = li.settle_input(scene, "d", "r")
    i_up, i_hold, i_down = (text.index("from 0.0 to 30"), text.index("hold theta = 30"),
                            text.index("from 30 to 22"))
    assert i_up < i_hold < i_down
    assert scene.preparation_steps() == (scene.steps(scene.timing.settle_time)
                                         + 2 * scene.steps(scene.timing.tilt_time)
                                         + scene.steps(0.5))
    steeper = tiny_scene(theta_deg=35, timing=Timing(dt=1e-4, launch_theta=30))
    assert not steeper.launched


@pytest.mark.parametrize("box, ranks, grid", [
    ((10, 10), 1, "1 1 1"), ((10, 10), 2, "2 1 1"), ((20, 100), 30, "3 10 1"),
    ((20, 100), 4, "1 4 1"), ((100, 20), 4, "4 1 1")])
def test_processor_grid_splits_x_and_y_never_z(box, ranks, grid):
    from granflow.model.scene import Box
    scene = tiny_scene(box=Box(*box), n_particles=4000, mpi_ranks=ranks)
    assert li.processors(scene) == grid


def test_floor_moves_with_the_bed_only_when_vibrated_and_asked():
    still = _segment(tiny_scene())
    assert "primitive type 2 zplane 0.0" in still and "mesh/surface" not in still
    scene = tiny_scene(vibration=Vibration(gamma=2.13))
    moving = _segment(scene)
    assert "mesh/surface file floor.stl type 2" in moving and "zplane" not in moving
    m = re.search(r"move/mesh mesh floormesh wiggle amplitude 0.0 (\S+) 0.0 period (\S+)", moving)
    w = re.search(r"fix\s+vibrate bed move wiggle 0.0 (\S+) 0.0 (\S+)", moving)
    assert m and w and m.groups() == w.groups()  # same amplitude, period (and phase 0)
    old = _segment(tiny_scene(vibration=Vibration(gamma=2.13, floor="still")))
    assert "zplane 0.0" in old and "move/mesh" not in old and "move wiggle" in old


def test_torsion_torque_is_a_knob_off_by_default():
    assert "torsionTorque" not in _segment(tiny_scene())
    on = _segment(tiny_scene(material=Material(torsion_torque=True)))
    assert on.count("torsionTorque on") == 2  # the pair style and the floor
    none = _segment(tiny_scene(material=Material(rolling_friction=0.0, torsion_torque=True)))
    assert "torsionTorque" not in none  # no rolling model, no torsion keyword


def test_bed_is_frozen_so_neighbour_lists_skip_bed_pairs():
    text = _segment(tiny_scene())
    assert re.search(r"^fix\s+frz bed freeze$", text, flags=re.M)
    assert re.search(r"^neighbor\s+\S+ bin$", text, flags=re.M)  # never 'multi' (no pairs)
