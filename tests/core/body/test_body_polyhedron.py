"""Polyhedron moment kernel against closed forms (cube, tetrahedron) and its own algebra."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flybyinv.core.body.polyhedron import polyhedron_moments
from flybyinv.core.multiindex import multi_indices

# unit cube [0, 1]^3, outward-oriented triangles (12 faces)
CUBE_V = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])
CUBE_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def _tet(v):
    """Outward faces of the tetrahedron v0..v3 (v must be positively oriented)."""
    return np.array([v[[0, 2, 1]], v[[0, 1, 3]], v[[0, 3, 2]], v[[1, 2, 3]]])


def test_unit_cube_raw_moments_exact():
    # integral over [0,1]^3 of x^i y^j z^k = 1 / ((i+1)(j+1)(k+1)): all 84 moments of degree
    # <= 6 to 1e-15 (rounding of a dozen products; nothing else can differ)
    T = polyhedron_moments(CUBE_V[CUBE_F], 6)
    exact = np.array([1.0 / ((i + 1) * (j + 1) * (k + 1)) for i, j, k in multi_indices(6)])
    np.testing.assert_allclose(T, exact, rtol=1e-15, atol=1e-16)


def test_cube_about_its_centre_has_the_closed_form_central_moments():
    T = polyhedron_moments((CUBE_V - 0.5)[CUBE_F], 4)
    # int_{-1/2}^{1/2} x^2 = 1/12, x^4 = 1/80; odd moments vanish (to rounding, 1e-17)
    one_d = {0: 1.0, 1: 0.0, 2: 1 / 12, 3: 0.0, 4: 1 / 80}
    exact = np.array([one_d[i] * one_d[j] * one_d[k] for i, j, k in multi_indices(4)])
    np.testing.assert_allclose(T, exact, rtol=1e-14, atol=1e-17)


def test_tetrahedron_against_the_symmetric_polynomial_closed_form():
    # integral over a tetrahedron of (l . x)^n = 6V n!/(n+3)! h_n(l.v0, ..., l.v3), h_n the
    # complete homogeneous symmetric polynomial: an identity independent of the kernel's
    # barycentric expansion. Checked for n = 0..4 on 5 random directions, to 1e-12 relative.
    rng = np.random.default_rng(3)
    v = rng.normal(size=(4, 3)) + np.array([0.3, -0.2, 0.5])
    if np.linalg.det(v[1:] - v[0]) < 0:
        v[[1, 2]] = v[[2, 1]]
    vol = np.linalg.det(v[1:] - v[0]) / 6.0
    T = polyhedron_moments(_tet(v), 4)
    idx = multi_indices(4)
    for ell in rng.normal(size=(5, 3)):
        s = v @ ell
        for n in range(5):
            h = sum(np.prod(s ** np.array(c)) for c in _compositions(n, 4))
            closed = 6.0 * vol * math.factorial(n) / math.factorial(n + 3) * h
            deg = idx.sum(axis=1) == n
            multinom = np.array([math.factorial(n) / np.prod([math.factorial(x) for x in a])
                                 for a in idx[deg]])
            ours = np.sum(multinom * np.prod(ell ** idx[deg], axis=1) * T[deg])
            assert ours == pytest.approx(closed, rel=1e-12, abs=1e-14 * abs(vol))


def _compositions(n, k):
    if k == 1:
        yield (n,)
        return
    for first in range(n + 1):
        for rest in _compositions(n - first, k - 1):
            yield (first, *rest)


def test_inside_out_mesh_gives_negative_volume_and_rotation_covariance():
    assert polyhedron_moments(CUBE_V[CUBE_F[:, ::-1]], 0)[0] == pytest.approx(-1.0, rel=1e-15)
    # second moments transform as a tensor: M2(R x) = R M2 R^T (to 1e-14)
    from scipy.spatial.transform import Rotation
    R = Rotation.from_rotvec([0.3, -1.1, 0.7]).as_matrix()
    T = polyhedron_moments((CUBE_V - 0.3)[CUBE_F], 2)
    Tr = polyhedron_moments(((CUBE_V - 0.3) @ R.T)[CUBE_F], 2)

    def m2(t):
        xx, xy, xz, yy, yz, zz = t[4:10]
        return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    np.testing.assert_allclose(m2(Tr), R @ m2(T) @ R.T, atol=1e-14)
