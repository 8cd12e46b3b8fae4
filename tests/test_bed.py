import math

import numpy as np
import pytest

from granflow.model.bed import BedError, RoughBed, loose_lattice, random_sequential_adsorption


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
