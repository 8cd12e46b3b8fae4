"""Determinism: the same config and seed give identical results on one rank; another seed
gives another bed, another pack and another run."""

import filecmp

import numpy as np
import pytest
import xarray as xr
from helpers import tiny_scene

from granflow.engine import liggghts_input
from granflow.model.scene import Timing, Vibration
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, simulate

TIMING = Timing(dt=1e-4, settle_time=0.1, tilt_time=0.05, segment_time=0.049, max_time=0.049,
                average_time=0.049)


def scene(seed=1):
    return tiny_scene(n_particles=200, seed=seed, vibration=Vibration(gamma=2.13),
                      timing=TIMING)


def test_seed_fixes_the_bed_and_the_pack():
    a, b, c = (liggghts_input.initial_state(scene(s)) for s in (1, 1, 2))
    assert np.array_equal(a.bed.x, b.bed.x) and np.array_equal(a.pack.z, b.pack.z)
    assert not (a.bed.n == c.bed.n and np.allclose(a.bed.x, c.bed.x)
                and np.allclose(a.bed.y, c.bed.y))
    assert not np.allclose(a.pack.x, c.pack.x)


def test_data_file_identical_for_one_seed(tmp_path):
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        liggghts_input.write_scene_files(scene(seed), tmp_path / name)
    assert filecmp.cmp(tmp_path / "a/initial.data", tmp_path / "b/initial.data", shallow=False)
    assert not filecmp.cmp(tmp_path / "a/initial.data", tmp_path / "c/initial.data",
                           shallow=False)


@pytest.mark.liggghts
def test_same_seed_same_run_bit_for_bit(tmp_path):
    """Two runs of one vibrated scene on one rank: every dump byte-identical, profiles equal;
    a third with another seed differs."""
    out = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        run_dir = tmp_path / name
        manifest = simulate(scene(seed), run_dir, controller=FixedController(0.049),
                            log=lambda line: None, keep_dumps=True)
        out[name] = reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc",
                               bin_width_over_d=1.0)
        assert manifest["mpi_ranks"] == 1
    for dump in ("seg0001.bin", "seg0001.contacts", "seg0002.bin", "seg0002.contacts"):
        assert filecmp.cmp(tmp_path / "a" / dump, tmp_path / "b" / dump, shallow=False), dump
    xr.testing.assert_identical(out["a"].drop_attrs(), out["b"].drop_attrs())
    assert not filecmp.cmp(tmp_path / "a/seg0002.bin", tmp_path / "c/seg0002.bin",
                           shallow=False)
    # another bed and pack: the packing fraction profile differs bin by bin
    assert not np.allclose(out["a"]["phi"], out["c"]["phi"], equal_nan=True)
