"""Scanline / ray-casting inside test of meshes (flybyinv.core.body.mesh_inside).

Checked against an independent method -- the generalised winding number (sum of the solid angles
of the faces, Van Oosterom & Strackee 1983) -- and on rays that run exactly through edges and
vertices, where a naive crossing count double-counts or misses faces.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flybyinv.core.body import build_yz_bins, grid_inside_mesh, points_inside_mesh, triangle_array

DATA = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"

CUBE_V = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
CUBE_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
OCTA_V = np.array([[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]])
OCTA_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                   [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def winding_number(vertices, faces, points, chunk=200):
    """Generalised winding number of closed outward mesh at points: 1 inside, 0 outside."""
    tri = vertices[faces]
    out = np.empty(len(points))
    for s in range(0, len(points), chunk):
        p = points[s:s + chunk, None, None, :]
        a, b, c = (tri[None, :, k, :] - p[:, :, 0, :] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        det = np.einsum("pfi,pfi->pf", a, np.cross(b, c))
        den = (la * lb * lc + np.einsum("pfi,pfi->pf", a, b) * lc
               + np.einsum("pfi,pfi->pf", b, c) * la + np.einsum("pfi,pfi->pf", c, a) * lb)
        out[s:s + chunk] = np.sum(2.0 * np.arctan2(det, den), axis=1) / (4.0 * np.pi)
    return out


def _kernel_args(vertices, faces, nb=4):
    tri = triangle_array(vertices, faces)
    return (tri, *build_yz_bins(tri, nb, nb), nb, nb)


def test_cube_rays_through_edges_and_vertices():
    """Grid rows at y, z in {-1, -0.5, 0, 0.5, 1} hit the cube's edges, vertices and diagonals.

    The symbolic perturbation moves each ray to (y + eps, z + eps^2): it is inside exactly for
    -1 <= y < 1 and -1 <= z < 1, whatever bins the faces fall in.
    """
    xs = np.array([-1.5, -0.75, -0.25, 0.25, 0.75, 1.5])
    ys = zs = np.array([-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5])
    for nb in (1, 3, 4):
        inside, status = grid_inside_mesh(*_kernel_args(CUBE_V, CUBE_F, nb), xs, ys, zs)
        expect = ((np.abs(xs) < 1)[:, None, None] & ((ys >= -1) & (ys < 1))[None, :, None]
                  & ((zs >= -1) & (zs < 1))[None, None, :])
        np.testing.assert_array_equal(inside, expect)
        assert np.all(status == 0)  # every ray consistent without a retry


def test_octahedron_ray_through_two_vertices():
    """The x axis runs through the apexes (+-1, 0, 0), where four faces meet."""
    args = _kernel_args(OCTA_V, OCTA_F, 2)
    xs = np.array([-2.0, -0.999, -0.5, 0.0, 0.5, 0.999, 2.0])
    inside, status = grid_inside_mesh(*args, xs, np.array([0.0]), np.array([0.0]))
    np.testing.assert_array_equal(inside[:, 0, 0], np.abs(xs) < 1)
    assert status[0, 0] == 0
    pts = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])
    pin, pstatus = points_inside_mesh(*args, pts)
    np.testing.assert_array_equal(pin, np.abs(xs) < 1)
    assert np.all(pstatus == 0)


@pytest.fixture(scope="module")
def radar(shared_data):
    from flybyinv.body import load_shape
    return load_shape(DATA / "apophis_radar_v233s7.obj", units="km")


def test_points_agree_with_winding_number_on_radar_model(radar):
    rng = np.random.default_rng(42)
    lo, hi = radar.bounds
    pts = rng.uniform(lo - 5.0, hi + 5.0, size=(3000, 3))
    inside = radar.contains(pts)
    w = winding_number(radar.vertices, radar.faces, pts)
    # the winding number is 0 or 1 to ~1e-9 away from the surface; the classifications agree
    # exactly (a random point lies within round-off of the surface with probability ~1e-12)
    np.testing.assert_array_equal(inside, w > 0.5)
    assert 0.2 < inside.mean() < 0.8  # the sample is not trivially all in or all out


def test_grid_agrees_with_point_test_and_winding_number(radar):
    from flybyinv.body import lattice_axes
    xs, ys, zs = lattice_axes(radar, 9.7)
    grid = radar.inside_grid(xs, ys, zs)
    nodes = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    # the scanline and the per-point ray test are the same predicate: identical everywhere
    np.testing.assert_array_equal(grid.ravel(), radar.contains(nodes))
    sample = np.random.default_rng(1).choice(len(nodes), 2000, replace=False)
    w = winding_number(radar.vertices, radar.faces, nodes[sample])
    np.testing.assert_array_equal(grid.ravel()[sample], w > 0.5)


def test_points_agree_with_trimesh_contains(radar, rtree):
    # trimesh's ray queries need rtree (the `rtree` fixture: fails under CI if missing)
    pts = np.random.default_rng(3).uniform(*radar.bounds, size=(3000, 3))
    np.testing.assert_array_equal(radar.contains(pts), radar.mesh.contains(pts))
