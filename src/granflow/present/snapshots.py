"""Look at the particles: Fig. 2 of the paper, ParaView/VTK files and one scene's profiles.

* :func:`last_snapshot` finds the last atom snapshot a finished run kept. The scenes dump
  LIGGGHTS binary files ``run/segNNNN.bin`` (read by :func:`granflow.engine.dump.iter_snapshots`);
  a finished run deletes the atom dumps of its transient segments, and keeps those of the
  averaging segments (``kept`` of each segment in ``run/manifest.json``, and
  ``reduced_segments``), or for an h_stop probe the last snapshot of its last segment.
* :func:`fig02` draws the paper's Fig. 2 from one snapshot: a 3D view of the scene and a
  view of its bottom, bed spheres dark, flowing beads light (matplotlib only).
* :func:`write_vtk` writes one snapshot as legacy VTK polydata (ASCII), which ParaView,
  VisIt and OVITO read: points with radius, type, velocity and id.
* :func:`plot_profiles` draws phi, v_x, T and the stresses of one ``profiles.nc`` against z/d.
"""

from __future__ import annotations

import json
import math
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
from granflow.core.atomic import atomic_write_text, replacing  # noqa: E402
from granflow.engine import dump  # noqa: E402
from granflow.engine.liggghts_input import BED_TYPE  # noqa: E402

#: colours of Fig. 2: bed spheres dark, flowing beads light
BED_COLOR, BEAD_COLOR = "#2b2b2b", "#d9c48c"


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


def fig02_scene(points: Sequence[tuple[str, int, float]]) -> str:
    """The scene Fig. 2 is drawn from: (name, Table 2 N, Gamma) nearest the paper's figure.

    The paper's snapshot is N = 62500 (H/d ~ 25); among the scenes of that N (else the
    nearest N) the smallest Gamma > 0 (else Gamma = 0). '' without scenes.
    """
    if not points:
        return ""

    def key(p: tuple[str, int, float]) -> tuple[float, int, float, str]:
        name, n, gamma = p
        return (abs(math.log(max(n, 1) / 62500)), 0 if gamma > 0 else 1, gamma, name)

    return min(points, key=key)[0]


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


def _marker_area(ax: plt.Axes, fig: plt.Figure, span: float, radius: np.ndarray
                 ) -> np.ndarray:
    """Scatter marker areas (points^2) of spheres of ``radius`` on an axis ``span`` wide."""
    width_pt = ax.get_position().width * fig.get_figwidth() * 72.0
    return (2.0 * radius * width_pt / span) ** 2


#: tick labels in mm (the data are in m): "20" where "0.02" would crowd a 3D corner
_MM = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v * 1e3:.3g}")


def _ticks_3d(ax, xr: tuple[float, float], yr: tuple[float, float],
              zr: tuple[float, float]) -> None:
    """Readable ticks of a 3D panel viewed at azim = -60: labels in mm, at most three an
    axis, none at the corner where the x axis ends and the y axis starts (x = xhi, y = ylo:
    their labels would print over each other)."""
    for axis, (lo, hi), label, pad, keep in (
            (ax.xaxis, xr, "x (mm)", -7, lambda t, lo, hi: t < hi - 0.2 * (hi - lo)),
            (ax.yaxis, yr, "y (mm)", -7, lambda t, lo, hi: t > lo + 0.2 * (hi - lo)),
            (ax.zaxis, zr, "z (mm)", -2, lambda t, lo, hi: True)):
        ticks = matplotlib.ticker.MaxNLocator(3).tick_values(lo, hi)
        axis.set_ticks([t for t in ticks if lo - 1e-12 <= t <= hi + 1e-12 and keep(t, lo, hi)])
        axis.set_major_formatter(_MM)
        axis.set_label_text(label, fontsize=6)
        axis.labelpad = pad
    ax.tick_params(labelsize=5, pad=-1)


def fig02(snap: dump.Snapshot, path: str | os.PathLike, *, bed_type: int = BED_TYPE,
          title: str = "", formats: Sequence[str] = ("png", "pdf"), dpi: int = 300
          ) -> list[Path]:
    """Fig. 2 of the paper from one snapshot: a 3D view and the bottom view of the scene.

    As the paper's figure, the filled and the empty box: (a) the periodic cell seen
    obliquely (x down the slope), (b) the same cell with the bed spheres alone, (c) its base
    seen from below (x, y), the sphere reaching lowest (smallest z - radius) on top. Bed
    spheres (``type == bed_type``) are dark, flowing beads light, each drawn at its radius.
    Writes ``path`` with each suffix of ``formats`` and returns the files.
    """
    x, y, z, r = (np.asarray(snap[c], float) for c in ("x", "y", "z", "radius"))
    bed = np.asarray(snap["type"]).astype(int) == bed_type
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = snap.box
    ztop = float(np.max(z + r)) if z.size else zhi
    fig = plt.figure(figsize=(7.2, 2.9))
    colors = np.where(bed, BED_COLOR, BEAD_COLOR)
    for k, (which, tag) in enumerate(((np.ones_like(bed), "(a) filled box, 3D view"),
                                      (bed, "(b) empty box: the rough bed"))):
        ax3 = fig.add_subplot(1, 3, k + 1, projection="3d")
        sel = np.flatnonzero(which)
        order = sel[np.argsort((x - y + z)[sel])]  # far spheres first
        area = _marker_area(ax3, fig, 1.6 * max(xhi - xlo, yhi - ylo, ztop - zlo), r)
        ax3.scatter(x[order], y[order], z[order], s=area[order], c=colors[order],
                    edgecolors="k", linewidths=0.1, depthshade=False, alpha=1.0)
        ax3.set_xlim(xlo, xhi)
        ax3.set_ylim(ylo, yhi)
        ax3.set_zlim(zlo, ztop)
        ax3.set_box_aspect((xhi - xlo, yhi - ylo, ztop - zlo))
        ax3.view_init(elev=20, azim=-60)
        _ticks_3d(ax3, (xlo, xhi), (ylo, yhi), (zlo, ztop))
        ax3.set_title(tag, fontsize=7)
    ax2 = fig.add_subplot(1, 3, 3)
    # seen from below: the sphere reaching lowest last, on top (bed spheres on a tie)
    below = np.lexsort((bed.astype(int), -np.round((z - r) / (1e-3 * r.max()))))
    ax2.set_xlim(xlo, xhi)
    ax2.set_ylim(ylo, yhi)
    ax2.set_aspect("equal")
    fig.canvas.draw()  # the axes' final size, for the marker areas
    area2 = _marker_area(ax2, fig, xhi - xlo, r)
    ax2.scatter(x[below], y[below], s=area2[below], c=colors[below], edgecolors="k",
                linewidths=0.1)
    ax2.set_xlabel("x (mm), down the slope", fontsize=6)
    ax2.set_ylabel("y (mm)", fontsize=6, labelpad=1)
    for axis in (ax2.xaxis, ax2.yaxis):
        axis.set_major_formatter(_MM)
    ax2.tick_params(labelsize=5)
    ax2.set_title("(c) bottom view (from below)", fontsize=7)
    n_bed = int(bed.sum())
    fig.suptitle((title + "\n" if title else "") +
                 f"timestep {snap.timestep}: {n_bed} bed spheres (dark), "
                 f"{int((~bed).sum())} flowing beads (light)", fontsize=7)
    fig.subplots_adjust(left=0.0, right=0.98, bottom=0.17, top=0.82, wspace=0.3)
    return _save(fig, path, formats, dpi)


def _save(fig, path: str | os.PathLike, formats: Sequence[str], dpi: int) -> list[Path]:
    """Write ``fig`` as ``path`` with each suffix of ``formats``, then close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for ext in formats:
        target = path.with_suffix("." + ext)
        with replacing(target) as tmp:
            fig.savefig(tmp, format=ext, dpi=dpi)
        out.append(target)
    plt.close(fig)
    return out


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
    with xr.open_dataset(profiles) as ds:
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
                 f"N = {a.get('n_particles', '?')}"
                 f"{'' if int(a.get('steady', 1)) else ' (not steady)'}", fontsize=7)
    fig.tight_layout()
    return _save(fig, path, formats, dpi)
