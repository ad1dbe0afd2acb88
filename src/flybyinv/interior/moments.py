"""Degree-3 moments of interior pieces (from :mod:`flybyinv.body.regions`) and the observables.

A *raw moment vector* ``R`` (20,) holds ``R_alpha = integral of x^i y^j z^k dV`` over a region,
in B about the reference point (B origin), in the graded order of
:mod:`flybyinv.core.multiindex` (000; 100, 010, 001; 200, 110, ...; 300, ..., 003), units
m^(3+|alpha|). A piecewise-uniform body with densities ``rho_k`` on regions ``k`` has mass
moments ``sum_k rho_k R_k``. The pieces are computed by the body stage's exact region moments
(:func:`flybyinv.body.regions.region_moments`, degree 4, of which the interior uses the first 20
entries): the whole mesh (polyhedron integration), the mesh clipped by half-spaces
(:mod:`flybyinv.body.clip`), balls and ellipsoids cut by the mesh where they cross its surface,
scaled copies of the shape. The simulated body (:func:`flybyinv.body.build_body`) sums the same
region moments, so a hypothesis at the true parameters predicts the simulated body to rounding.

:func:`observables` turns a mass-moment vector into the project's quantities: the centre-of-mass
offset ``c`` (m, B; docs/design.md §5), the five ratios ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` of the inertia
tensor about the centre of mass, and the ten ``T3 / Ixx`` (m) of
:mod:`flybyinv.invert.common.moments3` (``T_gamma = int rho d^gamma``, ``d = x - c``).
"""

from __future__ import annotations

import numpy as np

from ..body import clip as _clip
from ..body.moment_maps import ball_moments as _ball_moments
from ..body.polyhedron import mesh_moments as _polyhedron_moments
from ..core.multiindex import multi_indices

MI3 = multi_indices(3)
"""(20, 3) exponents of the raw moments, graded order."""
N3 = MI3.shape[0]

mesh_tetrahedra = _clip.mesh_tetrahedra
clip_tetrahedra = _clip.clip_tetrahedra
clip_to_box = _clip.clip_to_box


def tetra_moments(tets, signs=None) -> np.ndarray:
    """Raw moments (20,) of signed tetrahedra (:func:`flybyinv.body.clip.tetra_moments`)."""
    return _clip.tetra_moments(tets, signs, degree=3)


def mesh_moments(vertices, faces) -> np.ndarray:
    """Exact raw moments (20,) of the solid bounded by a closed, outward-oriented mesh (m), about
    the B origin (:func:`flybyinv.body.polyhedron.mesh_moments` to degree 3)."""
    return _polyhedron_moments(vertices, faces, degree=3)


def ball_moments(centre, radius) -> np.ndarray:
    """Exact raw moments (20,) of a ball of ``radius`` (m) at ``centre`` (3,) (m, B)."""
    return _ball_moments(centre, radius)[:N3]


def _tables():
    """Index tables of the degree-2 and degree-3 rows: the axes of each monomial and the rows
    of its degree-2 factors (used by :func:`central_moments`)."""
    pos = {tuple(a): i for i, a in enumerate(MI3.tolist())}
    axes3 = np.array([[ax for ax in range(3) for _ in range(a[ax])] for a in MI3[10:20]])
    r2 = np.zeros((3, 3), dtype=np.int64)
    for i in range(3):
        for j in range(3):
            e = [0, 0, 0]
            e[i] += 1
            e[j] += 1
            r2[i, j] = pos[tuple(e)]
    return axes3, r2


_AXES3, _R2 = _tables()


def central_moments(raw) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Mass, offset ``c`` (3,), central second moments ``J`` (3, 3) and central third moments
    ``T3`` (10,) (graded order) from mass moments ``raw`` (20,) about the B origin."""
    R = np.asarray(raw, dtype=float)
    M = R[0]
    c = R[1:4] / M
    S2 = R[_R2]                                              # (3, 3) raw second moments
    J = S2 - M * np.outer(c, c)
    i, j, k = _AXES3.T
    T3 = (R[10:20] - c[i] * S2[j, k] - c[j] * S2[i, k] - c[k] * S2[i, j]
          + 2.0 * M * c[i] * c[j] * c[k])
    return M, c, J, T3


def observables(raw) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(c (3,) m, ratios (5,), T3/Ixx (10,) m)`` of a body with mass moments ``raw`` (20,)."""
    _, c, J, T3 = central_moments(raw)
    inertia = np.trace(J) * np.eye(3) - J                  # I = int rho (|d|^2 E - d d^T)
    ixx = inertia[0, 0]
    ratios = np.array([inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2],
                       inertia[1, 2]]) / ixx
    return c, ratios, T3 / ixx
