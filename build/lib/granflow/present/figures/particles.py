"""Fig. 2 of the paper from one atom snapshot: a 3D view of the scene and a view of its
bottom, bed spheres dark, flowing beads light (matplotlib only); :func:`fig02_scene` picks
the scene it is drawn from."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402

from granflow.engine import dump  # noqa: E402
from granflow.model.scene import BED_TYPE  # noqa: E402
from granflow.present.figures import style  # noqa: E402
from granflow.present.figures.style import BEAD_COLOR, BED_COLOR  # noqa: E402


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
    path = Path(path)
    return style.save_figure(fig, path.parent, path.stem, formats,
                             rc={"savefig.dpi": dpi}, tight=False)
