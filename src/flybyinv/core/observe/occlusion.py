"""Which facets of a (non-convex) triangle mesh see a direction: a ray test from each centroid.

A facet ``j`` sees the direction ``d`` (unit, B) when it faces it (``n_j . d > 0``) and the ray
``c_j + t d``, ``t > 0``, from its centroid hits no other triangle (Möller & Trumbore 1997, "Fast,
minimum storage ray-triangle intersection", J. Graphics Tools 2, 21). A facet is then lit (``d``
toward the Sun) or visible (``d`` toward the observer) as a whole: partial shadowing of one facet
is below the mesh's own resolution. Candidate triangles come from a uniform grid over the
projection of the mesh on the plane normal to ``d`` (each triangle listed in the cells its
projected bounding box covers), so a test costs a few triangles, not all ``m``.

Used by the photometry model for non-convex shapes (self-shadowing and self-occultation) and by
the imaging simulation (landmarks hidden behind another part of the body).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, prange


@jit
def _basis(d):
    """Two unit vectors completing ``d`` to a right-handed orthonormal basis."""
    if abs(d[0]) < 0.9:
        ax, ay, az = 1.0, 0.0, 0.0
    else:
        ax, ay, az = 0.0, 1.0, 0.0
    e1 = np.array([ay * d[2] - az * d[1], az * d[0] - ax * d[2], ax * d[1] - ay * d[0]])
    e1 /= math.sqrt(e1[0] ** 2 + e1[1] ** 2 + e1[2] ** 2)
    e2 = np.array([d[1] * e1[2] - d[2] * e1[1], d[2] * e1[0] - d[0] * e1[2],
                   d[0] * e1[1] - d[1] * e1[0]])
    return e1, e2


@jit
def _ray_hits(ox, oy, oz, dx, dy, dz, tri, i, t_min):
    """Möller–Trumbore: does ``o + t d`` (t > t_min) cross the triangle ``tri[i]`` (3, 3)?"""
    ax, ay, az = tri[i, 0, 0], tri[i, 0, 1], tri[i, 0, 2]
    e1x, e1y, e1z = tri[i, 1, 0] - ax, tri[i, 1, 1] - ay, tri[i, 1, 2] - az
    e2x, e2y, e2z = tri[i, 2, 0] - ax, tri[i, 2, 1] - ay, tri[i, 2, 2] - az
    px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if abs(det) < 1e-300:
        return False
    inv = 1.0 / det
    tx, ty, tz = ox - ax, oy - ay, oz - az
    u = (tx * px + ty * py + tz * pz) * inv
    if u < 0.0 or u > 1.0:
        return False
    qx, qy, qz = ty * e1z - tz * e1y, tz * e1x - tx * e1z, tx * e1y - ty * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < 0.0 or u + v > 1.0:
        return False
    return (e2x * qx + e2y * qy + e2z * qz) * inv > t_min


@jit
def sees_direction(triangles, normals, centroids, d, out):
    """``out[j] = 1`` when facet ``j`` sees the unit direction ``d`` (module docstring), else 0.

    ``triangles`` (m, 3, 3) corners (m, B), ``normals`` (m, 3), ``centroids`` (m, 3); ``out``
    (m,) uint8, filled in place."""
    m = triangles.shape[0]
    e1, e2 = _basis(d)
    lo = np.empty((m, 2))
    hi = np.empty((m, 2))
    for j in range(m):
        for a in range(2):
            e = e1 if a == 0 else e2
            p0 = triangles[j, 0, 0] * e[0] + triangles[j, 0, 1] * e[1] + triangles[j, 0, 2] * e[2]
            p1 = triangles[j, 1, 0] * e[0] + triangles[j, 1, 1] * e[1] + triangles[j, 1, 2] * e[2]
            p2 = triangles[j, 2, 0] * e[0] + triangles[j, 2, 1] * e[1] + triangles[j, 2, 2] * e[2]
            lo[j, a] = min(p0, p1, p2)
            hi[j, a] = max(p0, p1, p2)
    x0, y0 = lo[:, 0].min(), lo[:, 1].min()
    span = max(hi[:, 0].max() - x0, hi[:, 1].max() - y0)
    g = max(1, int(math.sqrt(m)))
    h = span / g * (1.0 + 1e-9) + 1e-300
    count = np.zeros(g * g + 1, dtype=np.int64)
    for j in range(m):
        for ix in range(int((lo[j, 0] - x0) / h), int((hi[j, 0] - x0) / h) + 1):
            for iy in range(int((lo[j, 1] - y0) / h), int((hi[j, 1] - y0) / h) + 1):
                count[min(ix, g - 1) * g + min(iy, g - 1) + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    cell = np.empty(start[-1], dtype=np.int64)
    for j in range(m):
        for ix in range(int((lo[j, 0] - x0) / h), int((hi[j, 0] - x0) / h) + 1):
            for iy in range(int((lo[j, 1] - y0) / h), int((hi[j, 1] - y0) / h) + 1):
                c = min(ix, g - 1) * g + min(iy, g - 1)
                cell[fill[c]] = j
                fill[c] += 1
    t_min = 1e-9 * span
    for j in range(m):
        if normals[j, 0] * d[0] + normals[j, 1] * d[1] + normals[j, 2] * d[2] <= 0.0:
            out[j] = 0
            continue
        ox, oy, oz = centroids[j, 0], centroids[j, 1], centroids[j, 2]
        px = ox * e1[0] + oy * e1[1] + oz * e1[2]
        py = ox * e2[0] + oy * e2[1] + oz * e2[2]
        c = min(int((px - x0) / h), g - 1) * g + min(int((py - y0) / h), g - 1)
        free = True
        for i in range(start[c], start[c + 1]):
            t = cell[i]
            if t != j and _ray_hits(ox, oy, oz, d[0], d[1], d[2], triangles, t, t_min):
                free = False
                break
        out[j] = 1 if free else 0


@jit(parallel=True)
def lit_and_visible(triangles, normals, centroids, sun, obs):
    """(n, m) uint8 mask: facet ``j`` sees both ``sun[k]`` and ``obs[k]`` (unit, B)."""
    n = sun.shape[0]
    m = triangles.shape[0]
    out = np.zeros((n, m), dtype=np.uint8)
    for k in prange(n):
        a = np.empty(m, dtype=np.uint8)
        b = np.empty(m, dtype=np.uint8)
        sees_direction(triangles, normals, centroids, sun[k], a)
        sees_direction(triangles, normals, centroids, obs[k], b)
        for j in range(m):
            out[k, j] = a[j] & b[j]
    return out
