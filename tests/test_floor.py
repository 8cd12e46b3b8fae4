"""The flat floor under the bed: the STL plane and one bead on the moving floor."""

import math

import numpy as np
import pytest

from granflow.engine import floor_bead
from granflow.model import floor
from granflow.model.material import Material
from granflow.model.scene import Vibration

D = 0.006


def test_stl_tiles_the_base_with_upward_triangles():
    text = floor.stl_text(10 * D, 20 * D, D)
    assert text.count("facet normal 0 0 1") == 2 * 2 * 4  # cells of <= 5d, at least 2
    xyz = np.array([[float(v) for v in line.split()[1:]]
                    for line in text.splitlines() if line.strip().startswith("vertex")])
    assert xyz[:, 0].min() == 0 and xyz[:, 0].max() == pytest.approx(10 * D)
    assert xyz[:, 1].max() == pytest.approx(20 * D) and not xyz[:, 2].any()
    tri = xyz.reshape(-1, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    assert (cross[:, 2] > 0).all()  # counter-clockwise from above: the normal points up
    assert cross[:, 2].sum() / 2 == pytest.approx(10 * D * 20 * D)  # no gap, no overlap


def test_floor_mode_is_checked():
    assert floor.uses_mesh("moving", True) and not floor.uses_mesh("moving", False)
    assert not floor.uses_mesh("still", True)
    with pytest.raises(ValueError, match="vibration.floor"):
        floor.uses_mesh("wobbly", True)


def _bead(gamma: float, x0: float, y0: float):
    return floor_bead.run(Material(), Vibration(gamma=gamma), lx=5 * D, ly=5 * D, x0=x0, y0=y0)


@pytest.mark.liggghts
@pytest.mark.parametrize("where", ["middle", "periodic corner"])
def test_bead_rolls_without_slipping_at_small_gamma(liggghts_available, where):
    # mu g = 4.9 m/s^2 >> (2/7) A omega^2 = 0.28 m/s^2 at Gamma = 0.1: it rolls
    x0, y0 = (2.5 * D, 2.5 * D) if where == "middle" else (1e-4 * D, 5 * D - 1e-4 * D)
    res = _bead(0.1, x0, y0)
    assert res.ratio == pytest.approx(1.0, abs=0.02)


@pytest.mark.liggghts
def test_bead_slips_when_friction_cannot_hold_it(liggghts_available):
    vib = Vibration(gamma=6.4)
    assert 0.5 * 9.81 < 2 / 7 * vib.amplitude * vib.omega**2  # mu g < (2/7) A omega^2
    res = _bead(6.4, 2.5 * D, 2.5 * D)
    assert res.ratio < 0.8


@pytest.mark.liggghts
def test_nothing_moves_on_a_still_floor(liggghts_available):
    res = _bead(0.0, 2.5 * D, 2.5 * D)
    assert res.max_speed < 1e-9 and math.isnan(res.ratio)


def test_the_bead_deck_follows_the_reading():
    kw = dict(lx=5 * D, ly=5 * D, x0=2.5 * D, y0=2.5 * D)
    moving = floor_bead.render_input(Material(), Vibration(gamma=2.13), **kw)
    still = floor_bead.render_input(Material(), Vibration(gamma=2.13, floor="still"), **kw)
    assert "move/mesh mesh floormesh wiggle" in moving and "zplane" not in moving
    assert "move/mesh" not in still and "zplane 0.0" in still


@pytest.mark.liggghts
def test_the_still_reading_keeps_the_floor_still_under_a_vibrated_scene(liggghts_available):
    vib = Vibration(gamma=2.13, floor="still")
    res = floor_bead.run(Material(), vib, lx=5 * D, ly=5 * D, x0=2.5 * D, y0=2.5 * D)
    assert res.max_speed < 1e-9 and res.amplitude < 1e-9
