"""The flat floor under the rough bed, still or moving with it.

The paper vibrates "the xy-plane" (Section 2.1) with the rough bed fixed to it (Fig. 2). The
bed spheres follow ``fix move wiggle``; the floor under them, reachable by beads that fall
into the gaps between bed spheres, can be

* ``"moving"`` (the paper's reading, the default): a mesh plane spanning the periodic base
  (``fix mesh/surface`` from an STL written here, contact by ``fix wall/gran ... mesh``),
  moved by ``fix move/mesh ... wiggle`` with the bed's amplitude, period and phase;
* ``"still"``: LIGGGHTS' primitive plane ``zplane 0`` (primitive walls cannot oscillate
  tangentially), the set-up before the floor moved, kept for comparison.

A scene without vibration always gets the primitive plane (model only what a scene needs).
The mesh is tiled into squares no larger than ``MAX_CELL_OVER_D`` bead diameters and no larger
than half the base, so that LIGGGHTS' ghosting of mesh elements across the periodic x and y
boundaries sees small elements (checked by ``tests/test_floor.py``: a bead resting across a
periodic edge moves like one in the middle).
"""

from __future__ import annotations

import math

from granflow.model.scene import BED_TYPE

FLOOR_MODES = ("moving", "still")
#: largest side of a mesh cell, in bead diameters
MAX_CELL_OVER_D = 5.0
#: id of the floor mesh fix (also the STL's file stem)
MESH_ID = "floormesh"
STL_NAME = "floor.stl"


def uses_mesh(floor: str, vibrated: bool) -> bool:
    """True when the floor is a mesh plane: a moving floor under a vibrated bed."""
    if floor not in FLOOR_MODES:
        raise ValueError(f"vibration.floor = {floor!r} is not allowed: one of {FLOOR_MODES}")
    return vibrated and floor == "moving"


def cells(length: float, d: float) -> int:
    """Number of mesh cells along a base edge of ``length`` (m): at least 2, each <= 5d."""
    return max(2, math.ceil(length / (MAX_CELL_OVER_D * d) - 1e-9))


def stl_text(lx: float, ly: float, d: float) -> str:
    """ASCII STL of the plane z = 0 over [0, lx] x [0, ly], two triangles per square cell.

    Normals point up (+z), into the granular pile.
    """
    nx, ny = cells(lx, d), cells(ly, d)
    xs = [lx * i / nx for i in range(nx + 1)]
    ys = [ly * j / ny for j in range(ny + 1)]
    out = [f"solid {MESH_ID}"]

    def facet(a, b, c) -> None:
        out.append("  facet normal 0 0 1\n    outer loop")
        out.extend(f"      vertex {x:.12g} {y:.12g} 0" for x, y in (a, b, c))
        out.append("    endloop\n  endfacet")

    for i in range(nx):
        for j in range(ny):
            p00, p10 = (xs[i], ys[j]), (xs[i + 1], ys[j])
            p01, p11 = (xs[i], ys[j + 1]), (xs[i + 1], ys[j + 1])
            facet(p00, p10, p11)  # counter-clockwise seen from above: normal +z
            facet(p00, p11, p01)
    out.append(f"endsolid {MESH_ID}")
    return "\n".join(out) + "\n"


def wall_lines(mesh: bool, model: str, rolling_keywords: str) -> str:
    """The LIGGGHTS lines of the floor contact: a mesh plane or the primitive ``zplane 0``.

    ``model`` is the wall's contact model (``model hertz tangential history ...``),
    ``rolling_keywords`` what follows the geometry (``torsionTorque on`` or nothing).
    """
    if not mesh:
        return (f"fix             floor flow wall/gran {model} primitive type {BED_TYPE} "
                f"zplane 0.0{rolling_keywords}")
    return (f"fix             {MESH_ID} all mesh/surface file {STL_NAME} type {BED_TYPE}\n"
            f"fix             floor flow wall/gran {model} mesh n_meshes 1 meshes {MESH_ID}"
            f"{rolling_keywords}")


def move_line(amplitude: float, period: float) -> str:
    """``fix move/mesh`` wiggling the floor along y like the bed spheres (same A, T, phase)."""
    return (f"fix             floormove all move/mesh mesh {MESH_ID} wiggle amplitude "
            f"0.0 {amplitude:.10g} 0.0 period {period:.12g}")
