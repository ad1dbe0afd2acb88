"""Disc-integrated brightness of a faceted body and its gradient (kernels on plain arrays).

A body's surface is ``m`` flat facets with outward unit normals ``n_j`` and areas ``A_j`` (B
frame). For unit vectors toward the Sun ``s`` and the observer ``o`` (also in B), a facet
scatters when it is illuminated and visible, ``mu0 = n_j . s > 0`` and ``mu = n_j . o > 0``, with
the Lommel–Seeliger + Lambert law of lightcurve inversion (Kaasalainen, Torppa & Muinonen 2001,
Icarus 153, 37, Eq. 13; the phase function ``f(alpha)`` multiplies the sum and is applied by the
caller)::

    S(mu, mu0) = mu mu0 / (mu + mu0) + c mu mu0                          (c: Lambert weight)
    L(s, o)    = sum_j A_j S(mu_j, mu0_j) [visible and lit]               (m^2)

For a convex body "visible and lit" is exactly ``mu > 0 and mu0 > 0`` (no facet hides or shades
another). For a non-convex one the caller may pass a per-sample facet mask (``lit_visible``:
the facets whose centroid sees the Sun and the observer, :mod:`.occlusion`).

The gradient is with respect to the direction vectors themselves (``dL/ds``, ``dL/do``, in B)::

    dL/ds = sum_j A_j dS/dmu0 n_j,   dS/dmu0 = mu^2 / (mu + mu0)^2 + c mu
    dL/do = sum_j A_j dS/dmu  n_j,   dS/dmu  = mu0^2 / (mu + mu0)^2 + c mu0

S vanishes on the terminator and the limb, so L is continuous in the directions and the
facets crossing them only change its slope: the gradient is exact everywhere else. A mask is
held fixed by the gradient (a shadow's moving edge is not differentiated).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, prange


def facet_geometry(vertices, faces):
    """Outward unit normals (m, 3), areas (m,) (m^2) and centroids (m, 3) of a closed,
    outward-oriented triangle mesh (vertices (k, 3) m, faces (m, 3) indices)."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    cross = np.cross(b - a, c - a)
    twice = np.sqrt(np.sum(cross * cross, axis=1))
    normals = cross / twice[:, None]
    return (np.ascontiguousarray(normals), np.ascontiguousarray(0.5 * twice),
            np.ascontiguousarray((a + b + c) / 3.0))


@jit(parallel=True)
def scattered_area(normals, areas, sun, obs, lambert_weight, lit_visible):
    """``L`` (n,) m^2 and its gradients ``dL/ds``, ``dL/do`` (n, 3) at n geometries.

    Parameters
    ----------
    normals : ndarray (m, 3)
        Outward unit facet normals (B).
    areas : ndarray (m,)
        Facet areas (m^2).
    sun, obs : ndarray (n, 3)
        Unit vectors from the body toward the Sun and the observer, in B.
    lambert_weight : float
        ``c`` of the module docstring (0: pure Lommel–Seeliger).
    lit_visible : ndarray (n, m) of uint8, or (0, 0)
        Per-sample facet mask (1: the facet may scatter); an empty array: no mask (convex body).
    """
    n = sun.shape[0]
    m = normals.shape[0]
    use_mask = lit_visible.shape[0] == n and n > 0
    L = np.zeros(n)
    g_s = np.zeros((n, 3))
    g_o = np.zeros((n, 3))
    c = lambert_weight
    for k in prange(n):
        sx, sy, sz = sun[k, 0], sun[k, 1], sun[k, 2]
        ox, oy, oz = obs[k, 0], obs[k, 1], obs[k, 2]
        acc = 0.0
        gsx = gsy = gsz = 0.0
        gox = goy = goz = 0.0
        for j in range(m):
            nx, ny, nz = normals[j, 0], normals[j, 1], normals[j, 2]
            mu0 = nx * sx + ny * sy + nz * sz
            if mu0 <= 0.0:
                continue
            mu = nx * ox + ny * oy + nz * oz
            if mu <= 0.0:
                continue
            if use_mask and lit_visible[k, j] == 0:
                continue
            a = areas[j]
            inv = 1.0 / (mu + mu0)
            acc += a * (mu * mu0 * inv + c * mu * mu0)
            d0 = a * (mu * mu * inv * inv + c * mu)
            d1 = a * (mu0 * mu0 * inv * inv + c * mu0)
            gsx += d0 * nx
            gsy += d0 * ny
            gsz += d0 * nz
            gox += d1 * nx
            goy += d1 * ny
            goz += d1 * nz
        L[k] = acc
        g_s[k, 0], g_s[k, 1], g_s[k, 2] = gsx, gsy, gsz
        g_o[k, 0], g_o[k, 1], g_o[k, 2] = gox, goy, goz
    return L, g_s, g_o
