"""Ball cut by a closed mesh: sphere tables, closed forms (ball, cap), orientation, Monte Carlo."""

from __future__ import annotations

import math

import numpy as np
import pytest
from closed_forms import MI4, ball_monomials, cap_monomials
from monte_carlo import ball_convex_moments, ball_region_moments

from flybyinv.core.body.ball_polyhedron import ball_polyhedron_moments
from flybyinv.core.body.polyhedron import polyhedron_moments
from flybyinv.core.body.sphere_tables import C0, VFIELD, _graded, harmonic_parts, sphere_mean

# cube [-L, L]^3, outward triangles
_CV = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
_CF = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def _cube(half: float, centre=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Triangles (12, 3, 3) of the cube of half-side ``half`` relative to ``centre``."""
    return (half * _CV - np.asarray(centre))[_CF]


def test_harmonic_parts_are_harmonic_and_restore_the_monomial():
    """Each part h_j of u^alpha is harmonic (its Laplacian, by the package's own matrix, is 0)
    and they add up to u^alpha on the unit sphere (checked at 50 random unit vectors: 1e-14,
    rounding of a 15-term sum of O(1) numbers); C0 is the sphere mean (Gamma closed form)."""
    rng = np.random.default_rng(1)
    u = rng.normal(size=(50, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    for alpha in _graded(4):
        m = sum(alpha)
        basis = [a for a in _graded(m) if sum(a) == m]
        p = np.zeros(len(basis))
        p[basis.index(alpha)] = 1.0
        total = np.zeros(len(u))
        for j, h in harmonic_parts(p, m):
            hb = [a for a in _graded(j) if sum(a) == j]
            vals = sum(c * np.prod(u ** np.array(a), axis=1) for c, a in zip(h, hb, strict=True))
            total += vals
            if j >= 2:   # Laplacian by finite differences of the polynomial (independent)
                x0 = rng.normal(size=3)
                lap = 0.0
                for ax in range(3):
                    e = np.eye(3)[ax] * 1e-3
                    f = [sum(c * np.prod((x0 + s * e) ** np.array(a)) for c, a in
                             zip(h, hb, strict=True)) for s in (-1, 0, 1)]
                    lap += (f[0] - 2 * f[1] + f[2]) / 1e-6
                assert abs(lap) < 1e-5 * (1 + np.abs(h).max() * (1 + np.abs(x0).max()) ** j)
        np.testing.assert_allclose(total, np.prod(u ** np.array(alpha), axis=1), atol=1e-14)
    np.testing.assert_allclose(C0, [sphere_mean(a) for a in _graded(4)], atol=1e-15)
    assert VFIELD.shape == (35, 3, 20)


def test_ball_inside_a_cube_is_the_ball():
    """No face meets the ball: the winding number (1) times the closed form; 1e-15 relative."""
    m, w, hit = ball_polyhedron_moments(_cube(10.0, (0.3, -0.2, 0.1)), 2.0)
    assert (w, hit) == (1.0, 0)
    np.testing.assert_allclose(m, ball_monomials(2.0), rtol=1e-15, atol=1e-15 * 2.0 ** 7)
    m, w, hit = ball_polyhedron_moments(_cube(10.0, (30.0, 0.0, 0.0)), 2.0)   # outside
    assert (w, hit) == (0.0, 0) and not np.any(m)


@pytest.mark.parametrize("depth", [-1.7, -0.6, 0.0, 0.4, 1.9])
def test_ball_crossing_one_face_of_a_large_cube_is_a_cap(depth):
    """A ball of radius 2 whose centre is ``depth`` m above the face z = 10 of a cube of side 40
    (inside for depth < 0, outside for depth > 0, on the face for 0 -- there the winding number
    is 1/2 and the package's region layer handles it, here only the off-surface cases) keeps
    the cap z <= 10 of the ball: the test's closed form about the centre. Tolerance 1e-14 of
    the ball's largest moment (rounding; the formula has no truncation)."""
    if depth == 0.0:
        pytest.skip("centre on the surface: see tests/body/test_regions.py")
    m, w, hit = ball_polyhedron_moments(_cube(20.0, (0.3, -0.4, 20.0 + depth)), 2.0)
    assert hit == 2 and w == pytest.approx(1.0 if depth < 0 else 0.0, abs=1e-12)
    ref = ball_monomials(2.0) - cap_monomials(2.0, -depth)     # the part below the face
    np.testing.assert_allclose(m, ref, rtol=0, atol=1e-14 * np.abs(ball_monomials(2.0)).max())


def test_ball_holding_the_mesh_and_the_complement_agree():
    """A ball holding every vertex gives the mesh's own moments; with the mesh's moments given,
    a ball holding most faces subtracts those outside: both forms agree to 1e-14."""
    tri = _cube(1.0, (0.1, 0.2, 0.3))
    whole = polyhedron_moments(tri, 4)
    m, _, _ = ball_polyhedron_moments(tri, 5.0, mesh_moments=whole)
    np.testing.assert_array_equal(m, whole)
    a, _, _ = ball_polyhedron_moments(tri, 1.6)
    b, _, _ = ball_polyhedron_moments(tri, 1.6, mesh_moments=whole)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-14 * np.abs(a).max())


# cube [-1, 1]^3 with its corner (1, 1, 1) cut off by x + y + z <= 2.2: convex, 7 planes
_PLANES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1],
                    [1, 1, 1]], float)
_OFFSETS = np.array([1, 1, 1, 1, 1, 1, 2.2])


def _cut_cube_triangles():
    from scipy.spatial import ConvexHull
    verts = [v for v in _CV if v.sum() <= 2.2] + [[0.2, 1, 1], [1, 0.2, 1], [1, 1, 0.2]]
    verts = np.array(verts, float)
    hull = ConvexHull(verts)
    tri = verts[hull.simplices]
    centre = verts.mean(axis=0)
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.einsum("ij,ij->i", n, tri.mean(axis=1) - centre) < 0
    tri[flip] = tri[flip][:, [0, 2, 1]]
    return tri


@pytest.mark.slow
def test_ball_crossing_four_faces_against_1e8_point_monte_carlo():
    """A ball (radius 0.5 at (0.75, 0.8, 0.7), its centre just outside the cut face: winding
    number 0, so the whole result comes from the clipped faces) crossing the cut face and the
    faces x, y, z = 1 of the cut cube, and the edges between them, against 1e8 Monte Carlo
    points uniform in the
    ball (seeded, numba, ~35 s): every one of the 35 moments (degree-4 included) within 5
    standard errors (SE < 5e-4 of the largest moment of each degree, checked; a 5 sigma bound
    fails by chance with probability ~2e-5 over 35 entries)."""
    tri = _cut_cube_triangles()
    centre = np.array([0.75, 0.8, 0.7])
    m, w, hit = ball_polyhedron_moments(tri - centre, 0.5)
    assert w == pytest.approx(0.0, abs=1e-12) and hit >= 4
    mc, se = ball_convex_moments(centre, 0.5, _PLANES, _OFFSETS, 100_000_000, seed=24)
    degree = MI4.sum(axis=1)
    scale = np.array([np.abs(mc[degree == n]).max() for n in degree])
    assert np.all(se < 5e-4 * scale)
    z = (m - mc) / se
    assert np.all(np.abs(z) < 5.0), np.abs(z).max()


def test_ball_crossing_a_nonconvex_mesh_against_monte_carlo():
    """A ball of radius 90 m at x = 170 m across the surface of the built-in non-convex shape
    (its ray-casting inside test), 3e6 points: all 35 moments within 5 standard errors (SE
    ~2e-3 of each moment)."""
    from flybyinv.body import apophis_like

    shape = apophis_like()
    centre = np.array([170.0, 20.0, 10.0])
    m, w, hit = ball_polyhedron_moments(np.asarray(shape.triangles) - centre, 90.0)
    assert w == pytest.approx(1.0, abs=1e-12) and hit > 100
    mc, se = ball_region_moments(centre, 90.0, shape.contains, 3_000_000, seed=24)
    z = (m - mc) / se
    assert np.all(np.abs(z) < 5.0), np.abs(z).max()
    assert 0.2 < m[0] / (4 / 3 * math.pi * 90.0 ** 3) < 0.9     # really crossing
