"""Look at the particles: a run's atom snapshots, ParaView/VTK files and one scene's profiles.

* :func:`last_snapshot` finds the last atom snapshot a finished run kept. The scenes dump
  LIGGGHTS binary files ``run/segNNNN.bin`` (read by :func:`granflow.engine.dump.iter_snapshots`);
  a finished run deletes the atom dumps of its transient segments, and keeps those of the
  averaging segments (``kept`` of each segment in ``run/manifest.json``, and
  ``reduced_segments``), or for an h_stop probe the last snapshot of its last segment.
* :func:`granflow.present.figures.particles.fig02` draws the paper's Fig. 2 from one.
* :func:`write_vtk` writes one snapshot as legacy VTK polydata (ASCII), which ParaView,
  VisIt and OVITO read: points with radius, type, velocity and id.
* :func:`plot_profiles` draws phi, v_x, T and the stresses of one ``profiles.nc`` against z/d.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from granflow.core import files  # noqa: E402
from granflow.core.atomic import atomic_write_text  # noqa: E402
from granflow.engine import dump  # noqa: E402
from granflow.present.figures import style  # noqa: E402


class SnapshotError(ValueError):
    """No atom snapshot to draw or export; the message says what is missing."""


def run_dir(results: str | os.PathLike, scene: str) -> Path:
    """The run directory of scene ``scene`` (``theta~../N~../gamma~../dl~..``)."""
    path = Path(results) / "scenes" / scene / "run"
    if not (path / "manifest.json").is_file():
        raise SnapshotError(f"{path / 'manifest.json'}: no finished run of scene {scene!r}")
    return path


def scenes_with_runs(results: str | os.PathLike) -> list[str]:
    """Names of the scenes under ``results/scenes`` with a finished run, vibrated first."""
    root = Path(results) / "scenes"
    names = sorted(str(m.parent.parent.relative_to(root))
                   for m in root.glob("theta~*/N~*/gamma~*/dl~*/**/run/manifest.json"))
    return sorted(names, key=lambda n: "gamma~0/" in n)


def kept_dumps(run: str | os.PathLike) -> list[Path]:
    """The atom dumps a finished run kept, in segment order (``kept`` in its manifest)."""
    run = Path(run)
    manifest = json.loads(files.require_readable(run / "manifest.json").read_text())
    out = []
    for seg in sorted(manifest.get("segments", []), key=lambda s: s["index"]):
        if seg.get("kept", "all") in ("all", "atoms", "last") and \
                files.file_kind(run / seg["atom_dump"]) != "missing":
            out.append(files.require_readable(run / seg["atom_dump"]))  # a FIFO: named
    if not out:
        raise SnapshotError(f"{run}: no kept atom dump (segments "
                            f"{[s.get('kept') for s in manifest.get('segments', [])]})")
    return out


def last_snapshot(run: str | os.PathLike) -> dump.Snapshot:
    """The last atom snapshot of the last kept dump of a run directory."""
    last = None
    for snap in dump.iter_snapshots(kept_dumps(run)[-1]):
        last = snap
    if last is None:
        raise SnapshotError(f"{kept_dumps(run)[-1]}: no snapshot in it")
    return last


def write_vtk(snap: dump.Snapshot, path: str | os.PathLike, *, title: str = "") -> Path:
    """One snapshot as legacy VTK polydata (ASCII): one vertex per sphere.

    Point data: ``radius`` (m), ``type`` (LIGGGHTS atom type; 2 = bed), ``velocity``
    (m/s vectors) and ``id``: the LIGGGHTS atom id (the scenes dump it; a bead keeps it
    over the run, so OVITO and ParaView can follow beads across snapshots), or for a dump
    without ids (runs made before they were dumped) the row in the snapshot, which is not
    stable across snapshots. ParaView: open the file, apply the *Glyph* filter with glyph type
    *Sphere*, scale array ``radius``, scale factor 2 (the glyph's radius is 0.5).
    """
    n = snap.n
    pts = np.column_stack([np.asarray(snap[c], float) for c in ("x", "y", "z")])
    vel = np.column_stack([np.asarray(snap[c], float) if c in snap else np.zeros(n)
                           for c in ("vx", "vy", "vz")])
    ids = np.asarray(snap["id"]).astype(np.int64) if "id" in snap else np.arange(1, n + 1)
    kind = "LIGGGHTS atom id" if "id" in snap else "row in the snapshot (no ids dumped)"
    header = f"{title or 'granflow snapshot'}; timestep {snap.timestep}; id = {kind}"[:255]
    lines = ["# vtk DataFile Version 3.0", header.replace("\n", " "), "ASCII",
             "DATASET POLYDATA", f"POINTS {n} double"]
    lines += [f"{a:.9g} {b:.9g} {c:.9g}" for a, b, c in pts]
    lines += [f"VERTICES {n} {2 * n}"] + [f"1 {i}" for i in range(n)]
    lines += [f"POINT_DATA {n}", "SCALARS radius double 1", "LOOKUP_TABLE default"]
    lines += [f"{v:.9g}" for v in np.asarray(snap["radius"], float)]
    lines += ["SCALARS type int 1", "LOOKUP_TABLE default"]
    lines += [str(int(t)) for t in np.asarray(snap["type"])]
    lines += ["SCALARS id int 1", "LOOKUP_TABLE default"] + [str(int(i)) for i in ids]
    lines += ["VECTORS velocity double"] + [f"{a:.9g} {b:.9g} {c:.9g}" for a, b, c in vel]
    path = Path(path)
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path


def vtk_series(run: str | os.PathLike, outdir: str | os.PathLike, *, every: int = 1,
               last_only: bool = True) -> list[Path]:
    """VTK files of a run's kept snapshots (only the last one by default), one per timestep,
    named ``snap_<timestep>.vtk`` in ``outdir``."""
    outdir = Path(outdir)
    if last_only:
        snap = last_snapshot(run)
        return [write_vtk(snap, outdir / f"snap_{snap.timestep:010d}.vtk")]
    return [write_vtk(s, outdir / f"snap_{s.timestep:010d}.vtk")
            for s in dump.iter_snapshots(kept_dumps(run), every=every)]


#: the panels of :func:`plot_profiles`: (variables, x label)
PROFILE_PANELS = (
    (("phi",), "φ"),
    (("vx",), "v_x (m/s)"),
    (("T",), "T (m²/s²)"),
    (("sigma_xx", "sigma_yy", "sigma_zz", "sigma_xz"), "σ (Pa)"),
)


def plot_profiles(profiles: str | os.PathLike, path: str | os.PathLike, *,
                  formats: Sequence[str] = ("png",), dpi: int = 300) -> list[Path]:
    """φ, v_x, T and σ of one scene's ``profiles.nc`` against z/d, four panels side by side.

    A variable the dataset lacks is named in its panel instead of drawn.
    """
    with xr.open_dataset(profiles, decode_times=False) as ds:
        ds = ds.load()
    zd = ds["z_over_d"].values if "z_over_d" in ds else ds["z"].values
    fig, axes = plt.subplots(1, 4, figsize=(7.0, 2.8), sharey=True)
    for ax, (names, label) in zip(axes, PROFILE_PANELS):
        drawn = [n for n in names if n in ds]
        for n in drawn:
            ax.plot(ds[n].values, zd, lw=1, label=n if len(names) > 1 else None)
        if len(drawn) > 1:
            ax.legend(fontsize=5, frameon=False, loc="upper right")
        missing = [n for n in names if n not in ds]
        if missing:
            ax.text(0.5, 0.5, "not in dataset: " + ", ".join(missing), ha="center",
                    transform=ax.transAxes, fontsize=6)
        ax.set_xlabel(label, fontsize=7)
        ax.tick_params(labelsize=6)
        ax.xaxis.get_offset_text().set_fontsize(6)
    axes[0].set_ylabel("z/d", fontsize=7)
    a = ds.attrs
    fig.suptitle(f"{a.get('scene_name', Path(profiles).parent.name)}: "
                 f"θ = {a.get('theta_deg', '?')}°, Γ = {a.get('gamma', '?')}, "
                 f"N = {a.get('N', '?')}, n_beads = {a.get('n_particles', '?')}"
                 f"{'' if int(a.get('steady', 1)) else ' (not steady)'}", fontsize=7)
    fig.tight_layout()
    path = Path(path)
    return style.save_figure(fig, path.parent, path.stem, formats,
                             rc={"savefig.dpi": dpi}, tight=False)
