import math

import numpy as np
import pytest

from granflow.model.bed import (
    RSA_JAMMING,
    BedError,
    RoughBed,
    loose_lattice,
    random_sequential_adsorption,
    rounded_area,
)


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("side", [12, 20])
def test_rsa_coverage_and_no_overlap(seed, side):
    d = 0.006
    bed = random_sequential_adsorption(side * d, side * d, 3 * d, 0.45, seed=seed)
    assert abs(bed.coverage - 0.45) <= 0.02 * 0.45  # within 2 % of the target
    assert bed.min_periodic_distance() >= 3 * d * (1 - 1e-12)  # periodic images included
    assert np.allclose(bed.z, 1.5 * d)  # resting on the wall: nothing passes under


def test_periodic_distance_sees_images_across_faces():
    d = 0.006
    bed = RoughBed(x=np.array([0.2 * d, 9.9 * d]), y=np.array([5 * d, 5 * d]),
                   z=np.full(2, 1.5 * d), diameter=3 * d, lx=10 * d, ly=10 * d,
                   target_coverage=0.1)
    assert bed.min_periodic_distance() == pytest.approx(0.3 * d)  # not 9.7 d


def test_rsa_same_seed_same_bed_other_seed_other_bed():
    d = 0.006
    a = random_sequential_adsorption(20 * d, 20 * d, 3 * d, 0.45, seed=1)
    b = random_sequential_adsorption(20 * d, 20 * d, 3 * d, 0.45, seed=1)
    c = random_sequential_adsorption(20 * d, 20 * d, 3 * d, 0.45, seed=2)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)
    assert not np.array_equal(a.x, c.x)


def test_rsa_unreachable_coverage_is_refused():
    d = 0.006
    with pytest.raises(BedError, match="bed.coverage = 0.7"):
        random_sequential_adsorption(10 * d, 10 * d, 3 * d, 0.7, seed=1, max_attempts=2000)


def test_the_rounded_bed_that_the_scene_refuses_is_one_rsa_cannot_place():
    """The plan-time check (granflow.model.scene.Bed on its base) against the placement
    itself: 5 discs of 3d on an 8d x 8d base (area 0.552) jam, 4 (0.442) are placed."""
    d = 0.006
    assert rounded_area(8, 8, 3, 0.5) == (5, pytest.approx(5 * math.pi * 9 / 4 / 64))
    assert rounded_area(8, 8, 3, 0.5)[1] > RSA_JAMMING > rounded_area(8, 8, 3, 0.45)[1]
    with pytest.raises(BedError, match="placed only 4 of 5"):
        random_sequential_adsorption(8 * d, 8 * d, 3 * d, 0.5, seed=1)
    assert random_sequential_adsorption(8 * d, 8 * d, 3 * d, 0.45, seed=1).n == 4


def test_loose_lattice_no_overlap_and_above_bed():
    d = 0.006
    pack = loose_lattice(500, 8 * d, 8 * d, d, z_start=3.1 * d, seed=1)
    pts = np.c_[pack.x, pack.y, pack.z]
    diff = pts[:, None, :] - pts[None, :, :]
    diff[..., 0] -= 8 * d * np.round(diff[..., 0] / (8 * d))
    diff[..., 1] -= 8 * d * np.round(diff[..., 1] / (8 * d))
    dist = np.sqrt((diff**2).sum(-1))
    np.fill_diagonal(dist, np.inf)
    assert dist.min() > d
    assert pack.z.min() - d / 2 > 3 * d  # above the bed top (lambda = 3d)
    assert math.isclose(pack.top, 3.1 * d + math.ceil(500 / 36) * 8 * d / 6, rel_tol=0.2)


# ---- bed.coverage_reading: volume (the settled bed) ---------------------------------------

from granflow.model.bed import (SETTLED_MAX_AREA, area_fraction, rough_bed,  # noqa: E402
                                settled_bed)


def test_volume_reading_is_three_halves_the_area_fraction():
    assert area_fraction(0.45, "area") == 0.45
    assert area_fraction(0.45, "volume") == pytest.approx(0.675)  # (pi/4) / (pi/6) = 3/2
    with pytest.raises(BedError, match="bed.coverage_reading = 'mass'"):
        area_fraction(0.45, "mass")


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("lx, ly", [(20, 20), (20, 100)])
def test_settled_bed_reaches_what_rsa_cannot(seed, lx, ly):
    d = 0.006
    bed = rough_bed(lx * d, ly * d, 3 * d, 0.45, seed=seed, reading="volume")
    assert abs(bed.coverage - 0.675) <= 0.01  # the nearest whole count of discs
    assert bed.coverage > 0.547  # above RSA's jamming limit
    assert bed.min_periodic_distance() >= 3 * d  # no overlap, periodic images included
    assert np.allclose(bed.z, 1.5 * d)
    assert ((bed.x >= 0) & (bed.x < lx * d) & (bed.y >= 0) & (bed.y < ly * d)).all()


def test_settled_bed_same_seed_same_bytes_other_seed_other_bed():
    d = 0.006
    a = settled_bed(20 * d, 20 * d, 3 * d, 0.675, seed=1)
    b = settled_bed(20 * d, 20 * d, 3 * d, 0.675, seed=1)
    c = settled_bed(20 * d, 20 * d, 3 * d, 0.675, seed=2)
    assert a.x.tobytes() == b.x.tobytes() and a.y.tobytes() == b.y.tobytes()
    assert a.n == c.n and not np.allclose(np.sort(a.x), np.sort(c.x))


def test_settled_bed_refuses_an_area_it_cannot_settle():
    d = 0.006
    with pytest.raises(BedError, match="settled bed allows"):
        settled_bed(20 * d, 20 * d, 3 * d, SETTLED_MAX_AREA + 0.05, seed=1)


def test_area_reading_is_the_rsa_bed_unchanged():
    d = 0.006
    a = rough_bed(20 * d, 20 * d, 3 * d, 0.45, seed=4)
    b = random_sequential_adsorption(20 * d, 20 * d, 3 * d, 0.45, seed=4)
    assert a.x.tobytes() == b.x.tobytes() and a.y.tobytes() == b.y.tobytes()


def test_scene_data_file_per_reading_and_seed():
    """The scene's data file: same seed same bytes; the volume reading another, denser bed;
    the default reading leaves the scene's identity (its params) as before the key."""
    from granflow.engine import liggghts_input
    from granflow.model.material import Material
    from granflow.model.scene import Bed, Box, Scene, Timing, Vibration

    def text(seed, reading):
        scene = Scene(material=Material(), box=Box(10, 10),
                      bed=Bed(coverage=0.45, coverage_reading=reading), theta_deg=24.0,
                      n_particles=200, vibration=Vibration(), timing=Timing(dt=1e-4),
                      seed=seed)
        return liggghts_input.data_file_text(scene, liggghts_input.initial_state(scene)), scene

    same, scene = text(1, "volume")
    assert same == text(1, "volume")[0]
    assert same != text(2, "volume")[0]
    area, default_scene = text(1, "area")
    assert area != same
    assert "coverage_reading" not in default_scene.to_dict()["bed"]
    assert scene.to_dict()["bed"]["coverage_reading"] == "volume"
    assert Scene.from_dict(scene.to_dict()) == scene
    assert Scene.from_dict(default_scene.to_dict()) == default_scene
    n_bed = lambda t: int(t.split("rough bed (")[1].split()[0])  # noqa: E731
    assert n_bed(same) > n_bed(area)
