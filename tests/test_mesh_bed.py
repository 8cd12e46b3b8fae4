"""Known answers of the triangulated bed (granflow.studies.mesh_bed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granflow.studies import mesh_bed


@pytest.mark.parametrize("sub", [0, 1, 2, 3])
def test_icosphere_counts_and_vertices_on_sphere(sub):
    v, f = mesh_bed.icosphere(sub)
    assert f.shape == (20 * 4**sub, 3)
    assert v.shape[0] == 10 * 4**sub + 2  # Euler: V - E + F = 2, E = 3F/2
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0, rtol=0, atol=1e-12)
    edges = {tuple(sorted((a, b))) for t in f for a, b in ((t[0], t[1]), (t[1], t[2]),
                                                            (t[2], t[0]))}
    assert len(edges) == 3 * f.shape[0] // 2  # every edge shared by exactly two faces


@pytest.mark.parametrize("sub", [0, 2, 3])
def test_normals_point_outward(sub):
    centre = np.array([0.01, -0.02, 0.009])
    tri = mesh_bed.sphere_triangles(centre, 0.009, sub)
    n = mesh_bed.triangle_normals(tri)
    outward = tri.mean(axis=1) - centre
    cosines = np.einsum("ij,ij->i", n, outward) / np.linalg.norm(outward, axis=1)
    assert cosines.min() > 0.79  # icosahedron: cos(37.4 deg) between face and vertex dirs


def test_area_tends_to_sphere_and_hemisphere():
    r = 0.009
    errs_full, errs_half = [], []
    for sub in range(1, 6):
        tri = mesh_bed.sphere_triangles((0, 0, 0), r, sub)
        a = mesh_bed.triangle_areas(tri)
        errs_full.append(abs(a.sum() / (4 * math.pi * r**2) - 1))
        upper = tri.mean(axis=1)[:, 2] > 0
        errs_half.append(abs(a[upper].sum() / (2 * math.pi * r**2) - 1))
    assert all(b < a for a, b in zip(errs_full, errs_full[1:]))
    assert errs_full[-1] < 1e-3
    assert errs_half[-1] < 2e-2 and errs_half[-1] < errs_half[0]


def test_facet_depth_matches_area_deficit_scale():
    d3 = mesh_bed.facet_depth(3)
    assert 0 < d3 < mesh_bed.facet_depth(2) < mesh_bed.facet_depth(1)
    # inscribed sphere of the icosahedron: r_in / r_out = 0.7947
    assert mesh_bed.facet_depth(0) == pytest.approx(1 - 0.794654, abs=1e-5)


def test_z_min_keeps_only_reachable_part():
    tri = mesh_bed.sphere_triangles((0, 0, 0.009), 0.009, 3, z_min=0.0045)
    assert tri[:, :, 2].max(axis=1).min() >= 0.0045
    full = mesh_bed.sphere_triangles((0, 0, 0.009), 0.009, 3)
    assert 0.5 * len(full) < len(tri) < len(full)


def test_lowest_contact_z_lambda_3d():
    d = 0.006
    z = mesh_bed.lowest_contact_z(1.5 * d, 1.5 * d, 0.5 * d)
    assert z == pytest.approx(0.75 * d)
    # the point is on the sphere, on the line to a bead resting on the floor and touching it
    bead = np.array([math.sqrt((2 * d) ** 2 - d**2), 0.0, 0.5 * d])
    c = np.array([0.0, 0.0, 1.5 * d])
    p = c + 1.5 * d * (bead - c) / np.linalg.norm(bead - c)
    assert p[2] == pytest.approx(z)


def test_periodic_images_centroids_inside_and_surface_complete():
    lx, ly, r = 0.06, 0.05, 0.009
    x, y, z = np.array([0.002, 0.03]), np.array([0.049, 0.02]), np.array([r, r])
    tri = mesh_bed.bed_triangles(x, y, z, r, lx, ly, 2)
    c = tri.mean(axis=1)
    assert (c[:, 0] >= 0).all() and (c[:, 0] < lx).all()
    assert (c[:, 1] >= 0).all() and (c[:, 1] < ly).all()
    assert len(tri) == 2 * 320
    # the sphere across the corner is split: triangles on both sides of x = 0 and y = 0
    corner = tri[:320]
    assert (corner.mean(axis=1)[:, 0] > lx / 2).any() and (corner.mean(axis=1)[:, 0] < r).any()
    assert (corner.mean(axis=1)[:, 1] < ly / 2).any()
    # shifting every piece back by whole periods restores the sphere: vertices at distance r
    # from the centre's nearest image
    dx = corner[..., 0] - x[0]
    dy = corner[..., 1] - y[0]
    dx -= lx * np.round(dx / lx)
    dy -= ly * np.round(dy / ly)
    dist = np.sqrt(dx**2 + dy**2 + (corner[..., 2] - r) ** 2)
    np.testing.assert_allclose(dist, r, rtol=1e-12)
    # total area unchanged by the wrap
    area = mesh_bed.triangle_areas(tri).sum()
    assert area == pytest.approx(2 * mesh_bed.triangle_areas(
        mesh_bed.sphere_triangles((0, 0, 0), r, 2)).sum())
    # the sphere in the middle is untouched
    inner = tri[320:]
    np.testing.assert_allclose(inner, mesh_bed.sphere_triangles((x[1], y[1], r), r, 2))


def test_stl_text_round_trip():
    tri = mesh_bed.sphere_triangles((0.01, 0.01, 0.009), 0.009, 1)
    text = mesh_bed.stl_text(tri)
    assert text.startswith(f"solid {mesh_bed.MESH_ID}\n")
    assert text.count("facet normal") == len(tri)
    verts = np.array([[float(w) for w in line.split()[1:]] for line in text.splitlines()
                      if line.strip().startswith("vertex")])
    np.testing.assert_allclose(verts.reshape(-1, 3, 3), tri, rtol=0, atol=1e-15)
    normals = np.array([[float(w) for w in line.split()[2:]] for line in text.splitlines()
                        if line.strip().startswith("facet")])
    np.testing.assert_allclose(normals, mesh_bed.triangle_normals(tri), atol=1e-8)


def test_effective_radius_ratio_lambda_3d():
    assert mesh_bed.effective_radius_ratio(0.003, 0.009) == pytest.approx(4 / 3)


def test_wall_lines_name_the_stl_and_mesh():
    text = mesh_bed.wall_lines("model hertz tangential history")
    assert f"file {mesh_bed.STL_NAME} type 2" in text
    assert f"meshes {mesh_bed.MESH_ID}" in text and "wall/gran model hertz" in text


def test_closest_points_regions():
    tri = np.array([[[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    pts = np.array([[0.2, 0.2, 0.5],   # above the face
                    [-1, -1, 0.3],     # beyond vertex a
                    [2, -0.5, 0],      # beyond vertex b
                    [-0.5, 3, 0],      # beyond vertex c
                    [0.5, -1, 1],      # beside edge ab
                    [-2, 0.5, 0],      # beside edge ca
                    [1, 1, 0]])        # beside edge bc
    want = np.array([[0.2, 0.2, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0.5, 0, 0],
                     [0, 0.5, 0], [0.5, 0.5, 0]])
    np.testing.assert_allclose(mesh_bed.closest_points(pts, tri[[0] * 7]), want, atol=1e-15)


def test_distance_to_icosphere_between_inscribed_and_circumscribed():
    r = 0.009
    tri = mesh_bed.sphere_triangles((0, 0, 0), r, 2)
    rng = np.random.default_rng(3)
    u = rng.normal(size=(200, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    dist = mesh_bed.distance_to_mesh(2 * r * u, tri)
    assert (dist >= r - 1e-15).all()
    assert (dist <= r + mesh_bed.facet_depth(2) * r + 1e-15).all()
    # along a vertex direction the distance is exactly 2r - r
    v, _ = mesh_bed.icosphere(2)
    assert mesh_bed.distance_to_mesh(2 * r * v[:1], tri)[0] == pytest.approx(r)
