"""A scene on 2 MPI ranks (processors 2 1 1, split along x) gives the same bulk
profiles as on 1 rank, within the statistical tolerance of a chaotic flow (the ranks sum
forces in another order, so the runs part ways bead by bead).

Tolerances: benchmarks/mpi_ranks.py measured, on N = 1500, the 1-rank scatter between seeds
and the 1-vs-2-rank difference; the bounds below are a few times that scatter, and a wrong
decomposition (beads lost at a boundary, a domain missing its ghosts) is far outside them.
"""


import numpy as np
import pytest
from helpers import tiny_scene

from granflow.engine import liggghts_run
from granflow.model.scene import Timing
from granflow.run.reduction import reduce_run
from granflow.run.simulate import FixedController, simulate

TIMING = Timing(dt=1e-4, settle_time=0.15, tilt_time=0.1, segment_time=0.098,
                max_time=0.8, average_time=0.196)


def bulk(ds):
    phi = np.nan_to_num(ds["phi"].values)
    vx = np.nan_to_num(ds["vx"].values)
    core = phi > 0.5 * phi.max()
    return float(phi[core].mean()), float((phi * vx).sum() / phi.sum())


@pytest.mark.liggghts
def test_two_ranks_match_one_rank(tmp_path):
    out = {}
    for ranks in (1, 2):
        scene = tiny_scene(n_particles=400, theta_deg=28.0, timing=TIMING, mpi_ranks=ranks)
        run_dir = tmp_path / f"r{ranks}"
        manifest = simulate(scene, run_dir, controller=FixedController(0.294),
                            log=lambda line: None)
        assert manifest["mpi_ranks"] == ranks
        out[ranks] = bulk(reduce_run(run_dir / "manifest.json", run_dir / "profiles.nc",
                                     bin_width_over_d=1.0))
    settle_log = (tmp_path / "r2" / "settle.log").read_text()
    assert "2 by 1 by 1 MPI processor grid" in settle_log
    (phi1, vx1), (phi2, vx2) = out[1], out[2]
    assert phi1 > 0.4 and vx1 > 0.05, out  # a flowing pile, or the comparison means nothing
    assert abs(phi2 - phi1) < 0.03, out
    assert abs(vx2 - vx1) < 0.15 * vx1 + 0.02, out


@pytest.mark.parametrize("stdbuf", ["/usr/bin/stdbuf", None], ids=["stdbuf", "no stdbuf"])
def test_launcher_command_line(monkeypatch, stdbuf):
    """-n is understood by mpirun, mpiexec and srun (srun has no -np); mpirun run as root
    needs --allow-run-as-root; LIGGGHTS is line-buffered through stdbuf where there is one
    (progress lines arrive when printed) and run directly where there is none."""
    monkeypatch.setenv("GRANFLOW_LIGGGHTS", "liggghts")
    monkeypatch.setattr(liggghts_run.shutil, "which",
                        lambda name: stdbuf if name == "stdbuf" else None)
    monkeypatch.setattr(liggghts_run.os, "geteuid", lambda: 1000)
    run = ([stdbuf, "-oL"] if stdbuf else []) + [
        "liggghts", "-in", "a.in", "-log", "a.log", "-nocite", "-echo", "none"]
    assert liggghts_run.command("a.in", "a.log", ranks=1) == run
    monkeypatch.setenv("GRANFLOW_MPIRUN", "srun")
    assert liggghts_run.command("a.in", "a.log", ranks=2) == ["srun", "-n", "2"] + run
    monkeypatch.setenv("GRANFLOW_MPIRUN", "mpirun")
    assert liggghts_run.command("a.in", "a.log", ranks=4) == ["mpirun", "-n", "4"] + run
    monkeypatch.setattr(liggghts_run.os, "geteuid", lambda: 0)
    assert liggghts_run.command("a.in", "a.log", ranks=2) == [
        "mpirun", "-n", "2", "--allow-run-as-root"] + run
    assert liggghts_run.command("a.in", "a.log", ranks=1, variables={"seed": 7}) == run + [
        "-var", "seed", "7"]
