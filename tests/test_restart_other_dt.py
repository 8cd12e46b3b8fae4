"""A run from a restart another scene wrote at another time step (the convergence study's
short runs from the default gravity run): its dumps fall on its own intervals.

LIGGGHTS dumps on the steps that are multiples of the dump interval, and the reducers read a
segment's first snapshot at its first step. A restart written at dt = 1e-4 s ends on a step
count that is no multiple of a dt = 1e-5 s scene's interval, so without ``reset_timestep`` the
first segment's dumps start late and miss one snapshot (the segment is refused, twice).
"""

from __future__ import annotations

import dataclasses

import pytest
from helpers import tiny_scene

from granflow.engine import verify
from granflow.engine.verify import IncompleteOutputError
from granflow.run.simulate import FixedController, simulate

pytestmark = pytest.mark.liggghts


@pytest.fixture(scope="module")
def flowing_restart(tmp_path_factory):
    """The last restart of a tiny gravity run at dt = 1e-4 s, and the step it ends on."""
    run_dir = tmp_path_factory.mktemp("source") / "run"
    scene = tiny_scene()
    manifest = simulate(scene, run_dir, controller=FixedController(0.0), log=lambda s: None,
                        keep_dumps=True)
    last = manifest["segments"][-1]
    step = verify.check_dump(run_dir / last["atom_dump"]).timesteps[-1]
    return run_dir / f"seg{last['index']:04d}.restart", step


def _short(dt: float):
    base = tiny_scene()
    timing = dataclasses.replace(base.timing, dt=dt, segment_time=0.0245,
                                 average_time=0.0245, max_time=0.0245)
    return dataclasses.replace(base, timing=timing)


def test_a_restart_of_another_time_step_starts_the_step_count_at_zero(flowing_restart,
                                                                      tmp_path):
    restart, step = flowing_restart
    scene = _short(1e-5)
    assert step % scene.sample_every, "the source must end off this scene's dump interval"
    manifest = simulate(scene, tmp_path / "run", controller=FixedController(0.0),
                        restart_from=restart, reset_timestep=True, log=lambda s: None,
                        keep_dumps=True)
    first = manifest["segments"][0]
    steps = verify.check_dump(tmp_path / "run" / first["atom_dump"], first["steps"],
                              scene.sample_every).timesteps
    assert steps[0] == 0 and steps[-1] == first["steps"]


def test_without_the_reset_the_first_segment_is_refused(flowing_restart, tmp_path):
    restart, _ = flowing_restart
    with pytest.raises(IncompleteOutputError, match="snapshot"):
        simulate(_short(1e-5), tmp_path / "run", controller=FixedController(0.0),
                 restart_from=restart, log=lambda s: None)
