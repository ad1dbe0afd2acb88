"""Graded multi-index tables for Cartesian mass moments (inertia integrals).

A multi-index ``alpha = (i, j, k)`` labels the inertia integral
``T_alpha = sum_m m x^i y^j z^k`` of a body about its centre of mass, in body axes B.
Indices are ordered by degree ``n = i + j + k`` and, within a degree, lexicographically
descending in ``(i, j)``::

    0: (0,0,0)   1: (1,0,0) (0,1,0) (0,0,1)   2: (2,0,0) (1,1,0) (1,0,1) (0,2,0) (0,1,1) (0,0,2) ...

This ordering is the contract between ``body`` (which computes ``T``) and ``dynamics`` (which
evaluates force and torque from it). ``MAX_DEGREE`` is the largest moment degree the gravity model
uses; the derivative tables reach one degree higher because the force needs it.
"""

from __future__ import annotations

import numpy as np

MAX_DEGREE = 4


def multi_indices(max_degree: int) -> np.ndarray:
    """All multi-indices of degree <= ``max_degree`` in graded order, shape (N, 3), int64."""
    rows = []
    for n in range(max_degree + 1):
        for i in range(n, -1, -1):
            for j in range(n - i, -1, -1):
                rows.append((i, j, n - i - j))
    return np.array(rows, dtype=np.int64)


def n_indices(max_degree: int) -> int:
    """Number of multi-indices of degree <= ``max_degree``: C(max_degree + 3, 3)."""
    return (max_degree + 1) * (max_degree + 2) * (max_degree + 3) // 6


def index_table(max_degree: int) -> np.ndarray:
    """Dense lookup ``table[i, j, k] -> position`` in the graded order (-1 where i+j+k > max)."""
    table = -np.ones((max_degree + 1,) * 3, dtype=np.int64)
    for pos, (i, j, k) in enumerate(multi_indices(max_degree)):
        table[i, j, k] = pos
    return table


def index_of(i: int, j: int, k: int) -> int:
    """Position of ``(i, j, k)`` in the graded order."""
    n = i + j + k
    before = n_indices(n - 1) if n > 0 else 0
    # within degree n: i descending, then j descending
    offset = 0
    for ii in range(n, i, -1):
        offset += n - ii + 1
    return before + offset + (n - i - j)


def inertia_integrals(points: np.ndarray, masses: np.ndarray, max_degree: int = MAX_DEGREE,
                      ) -> np.ndarray:
    """Inertia integrals ``T_alpha = sum m x^i y^j z^k`` of a point cloud, graded order.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Point positions relative to the expansion centre (normally the centre of mass), in B (m).
    masses : ndarray, shape (n,)
        Point masses (kg).

    Returns
    -------
    ndarray, shape (n_indices(max_degree),)
        Integrals in kg m^|alpha|. Summed with ``math.fsum``-grade accuracy via float64
        accumulation of per-degree power products (``np.dot``).
    """
    pts = np.asarray(points, dtype=np.float64)
    m = np.asarray(masses, dtype=np.float64)
    powers = [np.ones_like(pts)]
    for _ in range(max_degree):
        powers.append(powers[-1] * pts)
    out = np.empty(n_indices(max_degree))
    for pos, (i, j, k) in enumerate(multi_indices(max_degree)):
        out[pos] = np.dot(m, powers[i][:, 0] * powers[j][:, 1] * powers[k][:, 2])
    return out


def inertia_tensor_from_integrals(T: np.ndarray) -> np.ndarray:
    """Inertia tensor (3, 3) in kg m^2 from the degree-2 integrals about the centre of mass.

    ``Ixx = T_020 + T_002``, ``Ixy = -T_110`` and cyclic (docs/design.md §5 convention).
    """
    xx, xy, xz = T[index_of(2, 0, 0)], T[index_of(1, 1, 0)], T[index_of(1, 0, 1)]
    yy, yz, zz = T[index_of(0, 2, 0)], T[index_of(0, 1, 1)], T[index_of(0, 0, 2)]
    return np.array([[yy + zz, -xy, -xz], [-xy, xx + zz, -yz], [-xz, -yz, xx + yy]])
