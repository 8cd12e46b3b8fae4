"""The rough bed as a triangulated surface: bed spheres as icospheres for ``fix mesh/surface``.

An alternative representation of the bed of fixed spheres (diameter lambda, Section 2.1 of the
paper) for LIGGGHTS: instead of frozen type-2 atoms, whose radius sets the neighbour cutoff of
every pair (2 lambda/2 + skin), each bed sphere becomes a closed-enough triangulated sphere
(an icosahedron subdivided ``subdivisions`` times, vertices projected onto the sphere) read by
``fix mesh/surface`` and touched through ``fix wall/gran ... mesh``.

What LIGGGHTS (3.8, ``multi_node_mesh_parallel_I.h``) does with mesh elements and periodic
boxes, read in its source:

* at set-up every element is owned by the process whose sub-domain holds the element's
  **centre** (``deleteUnowned``: ``domain->is_in_subdomain(center)``); an element whose centre
  lies outside the box is deleted and the run stops with "mesh elements have been lost /
  left the domain";
* elements whose bounding sphere comes within half the neighbour cutoff of a periodic face are
  copied as ghosts, shifted by the period (``borders`` / ``checkBorderElement``), so that a
  triangle sticking out of the box is met from the other side;
* a moving mesh is wrapped element by element, again by its centre (``pbc``).

So the STL written here holds every triangle of every bed sphere once, each shifted by whole
periods so that its centroid lies in ``[0, lx) x [0, ly)`` (:func:`wrap_periodic`): a sphere
that crosses the x or y boundary appears as pieces on both sides, and LIGGGHTS' ghosting
completes it. The part of a sphere that no bead can reach (below the lowest point a bead
resting on the floor touches, :func:`lowest_contact_z`) can be left out.

Fidelity (a choice, not a free speed-up): a bead-wall contact in LIGGGHTS' Hertz model uses
the bead's radius as effective radius, R* = R_b, where a bead-sphere contact uses
R* = R_b R_lambda / (R_b + R_lambda) (:func:`effective_radius_ratio`); the facets are flat
(the surface lies up to :func:`facet_depth` inside the sphere) and a bead near an edge can
touch two or three facets at once.
"""

from __future__ import annotations

import math

import numpy as np

#: id of the bed mesh fix (also the STL's stem)
MESH_ID = "bedmesh"
STL_NAME = "bed.stl"

_PHI = (1.0 + math.sqrt(5.0)) / 2.0


def icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """Unit icosahedron: 12 vertices on the unit sphere and 20 faces, counter-clockwise seen
    from outside (right-hand normals point outward)."""
    v = np.array([[-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0],
                  [0, -1, _PHI], [0, 1, _PHI], [0, -1, -_PHI], [0, 1, -_PHI],
                  [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1]], dtype=float)
    v /= np.linalg.norm(v, axis=1)[:, None]
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                  [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                  [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                  [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=int)
    return v, f


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit icosphere: the icosahedron with every triangle split into four ``subdivisions``
    times, new vertices projected onto the unit sphere; 20 * 4**subdivisions faces, outward
    orientation kept, shared vertices shared (a closed, watertight surface)."""
    if subdivisions < 0:
        raise ValueError(f"subdivisions = {subdivisions!r} must be >= 0")
    v, f = icosahedron()
    verts = [tuple(p) for p in v]
    for _ in range(subdivisions):
        cache: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int) -> int:
            key = (a, b) if a < b else (b, a)
            if key not in cache:
                p = (np.asarray(verts[a]) + np.asarray(verts[b])) / 2.0
                verts.append(tuple(p / np.linalg.norm(p)))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new.extend([(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)])
        f = np.asarray(new, dtype=int)
    return np.asarray(verts), f


def facet_depth(subdivisions: int) -> float:
    """Largest depth of a facet below the unit sphere (1 - smallest distance from the centre
    to a face plane): how far the faceted surface lies inside the sphere, in radii."""
    v, f = icosphere(subdivisions)
    tri = v[f]
    n = triangle_normals(tri)
    return float(1.0 - np.min(np.einsum("ij,ij->i", n, tri[:, 0])))


def sphere_triangles(centre, radius: float, subdivisions: int,
                     z_min: float | None = None) -> np.ndarray:
    """Triangles (F, 3, 3) of one bed sphere, outward normals; with ``z_min``, only the
    triangles with at least one vertex at z >= z_min (m) are kept."""
    v, f = icosphere(subdivisions)
    tri = np.asarray(centre, dtype=float)[None, None, :] + radius * v[f]
    if z_min is not None:
        tri = tri[tri[:, :, 2].max(axis=1) >= z_min]
    return tri


def triangle_normals(tri: np.ndarray) -> np.ndarray:
    """Unit right-hand normals (F, 3) of triangles (F, 3, 3): (b - a) x (c - a)."""
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n / np.linalg.norm(n, axis=1)[:, None]


def triangle_areas(tri: np.ndarray) -> np.ndarray:
    """Areas (F,) of triangles (F, 3, 3)."""
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def wrap_periodic(tri: np.ndarray, lx: float, ly: float) -> np.ndarray:
    """Each triangle shifted by whole periods so that its centroid lies in [0, lx) x [0, ly):
    the form LIGGGHTS accepts (an element is owned where its centre is; elements near a
    periodic face are ghosted across it)."""
    c = tri.mean(axis=1)
    shift = np.zeros_like(c)
    shift[:, 0] = -lx * np.floor(c[:, 0] / lx)
    shift[:, 1] = -ly * np.floor(c[:, 1] / ly)
    return tri + shift[:, None, :]


def lowest_contact_z(z_centre: float, bed_radius: float, bead_radius: float,
                     z_floor: float = 0.0) -> float:
    """Lowest point of a bed sphere a bead can touch: the bead resting on the floor
    (centre at z_floor + R_b) against the sphere, contact on the line of centres.

    For lambda = 3d resting on the floor (z_c = R_lambda) this is z_c - R_lambda (R_lambda -
    R_b) / (R_lambda + R_b) = 1.5 d - 0.75 d = 0.75 d, 30 degrees below the equator.
    """
    dz = z_centre - (z_floor + bead_radius)
    return z_centre - bed_radius * dz / (bed_radius + bead_radius)


def bed_triangles(x, y, z, bed_radius: float, lx: float, ly: float, subdivisions: int,
                  z_min: float | None = None) -> np.ndarray:
    """All triangles of the bed spheres centred at (x, y, z), wrapped into the periodic base."""
    parts = [sphere_triangles((xi, yi, zi), bed_radius, subdivisions, z_min)
             for xi, yi, zi in zip(np.atleast_1d(x), np.atleast_1d(y), np.atleast_1d(z))]
    return wrap_periodic(np.concatenate(parts), lx, ly)


def stl_text(tri: np.ndarray, name: str = MESH_ID) -> str:
    """ASCII STL of triangles (F, 3, 3) with their right-hand (outward) normals."""
    out = [f"solid {name}"]
    for t, n in zip(tri, triangle_normals(tri)):
        out.append(f"  facet normal {n[0]:.9g} {n[1]:.9g} {n[2]:.9g}\n    outer loop")
        out.extend(f"      vertex {p[0]:.15g} {p[1]:.15g} {p[2]:.15g}" for p in t)
        out.append("    endloop\n  endfacet")
    out.append(f"endsolid {name}")
    return "\n".join(out) + "\n"


def wall_lines(model: str, rolling_keywords: str = "", group: str = "flow",
               mesh_type: int = 2) -> str:
    """LIGGGHTS lines of the bed mesh: ``fix mesh/surface`` of :data:`STL_NAME` (material
    ``mesh_type``) and the ``fix wall/gran`` contact of ``group`` with it."""
    return (f"fix             {MESH_ID} all mesh/surface file {STL_NAME} type {mesh_type}\n"
            f"fix             bedwall {group} wall/gran {model} mesh n_meshes 1 meshes "
            f"{MESH_ID}{rolling_keywords}")


def effective_radius_ratio(bead_radius: float, bed_radius: float) -> float:
    """R* of a bead-wall contact over R* of a bead-sphere contact: R_b / (R_b R_l / (R_b +
    R_l)) = 1 + R_b / R_l (4/3 for lambda = 3d). Hertz: k_n ~ sqrt(R*), so the mesh contact
    is sqrt of this stiffer, and its contact time (~ R*^(-1/5)) this^(-1/5) times as long."""
    return 1.0 + bead_radius / bed_radius


def closest_points(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Closest point of each triangle to each point: ``p`` (..., 3) against ``tri``
    (..., 3, 3), broadcast; face, edge or vertex (Ericson, Real-Time Collision Detection,
    Sec. 5.1.5). What LIGGGHTS' ``resolveTriSphereContact`` measures a bead's overlap to."""
    p = np.asarray(p, float)
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    ab, ac = b - a, c - a

    def dot(u, v):
        return np.sum(u * v, axis=-1)

    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        out = a + ab * (vb / denom)[..., None] + ac * (vc / denom)[..., None]
        # regions in reverse priority, so that the first of Ericson's tests wins
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        m = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        out = np.where(m[..., None], b + (c - b) * t[..., None], out)
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        out = np.where(m[..., None], a + ac * (d2 / (d2 - d6))[..., None], out)
        m = (d6 >= 0) & (d5 <= d6)
        out = np.where(m[..., None], c, out)
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        out = np.where(m[..., None], a + ab * (d1 / (d1 - d3))[..., None], out)
        m = (d3 >= 0) & (d4 <= d3)
        out = np.where(m[..., None], b, out)
        m = (d1 <= 0) & (d2 <= 0)
        out = np.where(m[..., None], a, out)
    return out


def distance_to_mesh(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distance (N,) of points (N, 3) to the nearest of triangles (F, 3, 3)."""
    p = np.asarray(p, float)
    q = closest_points(p[:, None, :], tri[None, :, :, :])
    return np.linalg.norm(q - p[:, None, :], axis=-1).min(axis=1)
