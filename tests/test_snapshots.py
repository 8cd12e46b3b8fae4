"""Look at the particles: the last kept snapshot of a run, Fig. 2, VTK export and
one scene's profile plot, on synthetic binary dumps."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import synthetic_profiles

from granflow.cli import main
from granflow.engine import dump
from granflow.engine.liggghts_input import BED_TYPE
from granflow.present import snapshots
from granflow.present.figures import particles, style

SCENE = "theta~20/N~9/gamma~4.26/dl~0.333"
BOX = [0.0, 0.03, 0.0, 0.03, -0.006, 0.05]


def columns(step: int, n_bed: int = 2, n: int = 7) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(step)
    m = n_bed + n
    return {"type": np.r_[np.full(n_bed, 2.0), np.ones(n)],
            "x": rng.uniform(0, 0.03, m), "y": rng.uniform(0, 0.03, m),
            "z": np.r_[np.full(n_bed, 0.009), rng.uniform(0.01, 0.04, n)],
            "vx": np.full(m, 0.1 * step), "vy": np.zeros(m), "vz": np.zeros(m),
            "radius": np.r_[np.full(n_bed, 0.009), np.full(n, 0.003)]}


@pytest.fixture
def results(tmp_path):
    """A finished run: segment 1 transient (pruned), 2 and 3 averaging (kept), 4 kept none."""
    run = tmp_path / "results" / "scenes" / SCENE / "run"
    run.mkdir(parents=True)
    segments = []
    for k, kept in ((1, "none"), (2, "all"), (3, "all"), (4, "none")):
        name = f"seg{k:04d}.bin"
        if kept != "none":
            (run / name).write_bytes(b"".join(dump.binary_snapshot(100 * k + j, columns(
                100 * k + j), BOX) for j in range(3)))
        segments.append({"index": k, "atom_dump": name, "contact_dump": f"seg{k:04d}.contacts",
                         "kept": kept, "phase": "average" if kept == "all" else "transient"})
    (run / "manifest.json").write_text(json.dumps({"segments": segments,
                                                   "reduced_segments": [2, 3]}))
    return tmp_path / "results"


def test_last_kept_snapshot_is_the_last_of_the_last_kept_dump(results):
    run = snapshots.run_dir(results, SCENE)
    assert [p.name for p in snapshots.kept_dumps(run)] == ["seg0002.bin", "seg0003.bin"]
    snap = snapshots.last_snapshot(run)
    assert snap.timestep == 302 and snap.n == 9


def test_no_kept_dump_is_an_error(results):
    run = snapshots.run_dir(results, SCENE)
    for p in run.glob("*.bin"):
        p.unlink()
    with pytest.raises(snapshots.SnapshotError, match="no kept atom dump"):
        snapshots.last_snapshot(run)
    with pytest.raises(snapshots.SnapshotError, match="no finished run"):
        snapshots.run_dir(results, "theta~1/N~1/gamma~0/dl~0.333")


def test_fig02_colours_bed_dark_and_beads_light(results, tmp_path, monkeypatch):
    import matplotlib.collections

    seen = []
    real = matplotlib.collections.PathCollection.set_facecolor

    def spy(self, c):
        seen.append(np.asarray(matplotlib.colors.to_rgba_array(c)))
        return real(self, c)

    monkeypatch.setattr(matplotlib.collections.PathCollection, "set_facecolor", spy)
    snap = snapshots.last_snapshot(snapshots.run_dir(results, SCENE))
    out = particles.fig02(snap, tmp_path / "fig02.png", formats=("png", "pdf"), dpi=60)
    assert [p.suffix for p in out] == [".png", ".pdf"]
    assert out[0].read_bytes()[:4] == b"\x89PNG" and out[1].read_bytes()[:4] == b"%PDF"
    dark = matplotlib.colors.to_rgba(style.BED_COLOR)
    light = matplotlib.colors.to_rgba(style.BEAD_COLOR)
    full = [c for c in seen if len(c) == 9]
    assert full, [len(c) for c in seen]
    n_dark = sum(np.allclose(row, dark) for row in full[0])
    n_light = sum(np.allclose(row, light) for row in full[0])
    assert (n_dark, n_light) == (2, 7)


def test_vtk_round_trip(results, tmp_path):
    snap = snapshots.last_snapshot(snapshots.run_dir(results, SCENE))
    path = snapshots.write_vtk(snap, tmp_path / "s.vtk")
    lines = path.read_text().splitlines()
    assert lines[0] == "# vtk DataFile Version 3.0" and lines[3] == "DATASET POLYDATA"
    assert lines[4] == "POINTS 9 double"
    pts = np.array([[float(v) for v in line.split()] for line in lines[5:14]])
    assert np.allclose(pts[:, 0], snap["x"]) and np.allclose(pts[:, 2], snap["z"])
    i = lines.index("SCALARS type int 1")
    assert [int(v) for v in lines[i + 2:i + 11]] == [2, 2] + [1] * 7
    i = lines.index("SCALARS id int 1")
    assert [int(v) for v in lines[i + 2:i + 11]] == list(range(1, 10))
    i = lines.index("VECTORS velocity double")
    assert float(lines[i + 1].split()[0]) == pytest.approx(30.2)
    assert "no ids dumped" in lines[1]


def test_vtk_uses_dumped_ids(tmp_path):
    cols = columns(5)
    cols = {"id": np.arange(101.0, 110.0), **cols}
    snap = dump.Snapshot(timestep=5, box=np.array(BOX).reshape(3, 2),
                         boundary=("pp", "pp", "fm"), columns=cols)
    lines = snapshots.write_vtk(snap, tmp_path / "s.vtk").read_text().splitlines()
    i = lines.index("SCALARS id int 1")
    assert int(lines[i + 2]) == 101 and "LIGGGHTS atom id" in lines[1]


@pytest.mark.liggghts
def test_a_runs_dump_carries_the_atom_ids_into_the_vtk_file(tmp_path):
    """A tiny LIGGGHTS run: its atom dump has the ids 1..N of bed and beads (each once), the
    same in every snapshot, and the VTK file carries them next to their positions."""
    from helpers import tiny_scene

    from granflow.model.scene import Timing
    from granflow.run.simulate import FixedController, simulate

    timing = Timing(dt=1e-4, settle_time=0.05, tilt_time=0.02, segment_time=0.049,
                    max_time=0.049, average_time=0.049)
    run = tmp_path / "run"
    simulate(tiny_scene(n_particles=100, timing=timing), run,
             controller=FixedController(0.049), log=lambda line: None, keep_dumps=True)
    snaps = list(dump.iter_snapshots(snapshots.kept_dumps(run)))
    assert len(snaps) >= 2 and tuple(snaps[-1].columns) == dump.ATOM_COLUMNS
    n = snaps[-1].n
    n_bed = int(np.sum(snaps[-1]["type"] == BED_TYPE))
    assert n - n_bed == 100 and n_bed > 0
    for snap in snaps:
        assert sorted(snap["id"].astype(int)) == list(range(1, n + 1))
    first, last = snaps[0], snaps[-1]
    at = {int(i): k for k, i in enumerate(first["id"])}  # a bed sphere does not move
    bed = [int(i) for i, t in zip(last["id"], last["type"]) if t == BED_TYPE]
    assert all(first["x"][at[i]] == last["x"][list(last["id"].astype(int)).index(i)]
               for i in bed[:5])
    lines = snapshots.write_vtk(last, tmp_path / "s.vtk").read_text().splitlines()
    assert "LIGGGHTS atom id" in lines[1]
    i = lines.index("SCALARS id int 1")
    assert [int(v) for v in lines[i + 2:i + 2 + n]] == last["id"].astype(int).tolist()
    pts = np.array([[float(v) for v in line.split()] for line in lines[5:5 + n]])
    assert np.allclose(pts[:, 2], last["z"], rtol=1e-8)


def test_cli_fig02_vtk_plot(results, tmp_path, capsys):
    from granflow.core import provenance

    assert main(["fig02", "--results", str(results), "-o", str(tmp_path / "f" / "fig02.png")]) == 0
    assert (tmp_path / "f" / "fig02.png").is_file() and (tmp_path / "f" / "fig02.pdf").is_file()
    assert SCENE in capsys.readouterr().out  # the only scene: chosen by default
    assert main(["vtk", SCENE, "--results", str(results), "--all"]) == 0
    vtk = sorted((results / "scenes" / SCENE / "vtk").glob("*.vtk"))
    assert [p.name for p in vtk] == [f"snap_{t:010d}.vtk" for t in (200, 201, 202, 300, 301, 302)]
    assert main(["plot", SCENE, "--results", str(results)]) == 2  # not reduced yet
    assert "no such file" in capsys.readouterr().err
    provenance.write_dataset(synthetic_profiles(20.0, 62500, 4.26, kind="exponential"),
                             results / "scenes" / SCENE / "profiles.nc")
    assert main(["plot", SCENE, "--results", str(results)]) == 0
    png = results / "scenes" / SCENE / "profiles.png"
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_fig02_scene_nearest_the_papers():
    pts = [("a", 37500, 2.13), ("b", 62500, 0.0), ("c", 62500, 4.26), ("d", 62500, 2.13)]
    assert particles.fig02_scene(pts) == "d"
    assert particles.fig02_scene([("b", 62500, 0.0), ("e", 12500, 0.0)]) == "b"
    assert particles.fig02_scene([]) == ""


def test_fig02_rule_plans_from_the_chosen_scene(root, tmp_path):
    import shutil
    import subprocess
    import sys

    shutil.copytree(root / "config", tmp_path / "config")
    out = subprocess.run([sys.executable, "-m", "snakemake", "-s", str(root / "Snakefile"),
                          "-d", str(tmp_path), "-n", "--cores", "1", "fig02"],
                         capture_output=True, text=True, timeout=600)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text[-2000:]
    assert "rule fig02" in text and "results/figures/fig02.png" in text
    assert "theta~20/N~62500/gamma~2.13/dl~0.333/seed~1/run/manifest.json" in text
