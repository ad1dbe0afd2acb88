"""Inside test of a closed, consistently oriented triangle mesh by casting rays along +x.

A ray parallel to the x axis through ``(y, z)`` crosses triangle ``t`` iff ``(y, z)`` lies in the
projection of ``t`` on the yz plane. Each crossing carries the sign ``s`` of the triangle's normal
x component: ``s = +1`` where an outward-oriented surface is left, ``s = -1`` where it is entered.
The winding number of a point ``p`` is ``w(p) = sum of s over the crossings beyond p (x > p_x)``;
``p`` is inside iff ``w > 0``. For a grid column (scanline) the crossings are sorted once and the
column's cells are swept in x, so filling a grid costs O(columns x crossings), not O(cells x faces).

Robustness (rays grazing edges and vertices): the 2-D edge predicates are evaluated with
*simulation of simplicity* -- the ray is perturbed symbolically to ``(y + eps, z + eps^2)`` -- and
with a canonical vertex order per edge, so the two faces sharing an edge always see that edge's
predicate with exactly opposite signs. A ray through a shared edge or vertex is therefore counted
exactly once, deterministically, with no tolerance. A ray whose crossings do not sum to zero (only
possible through float round-off within ~1e-16 of a vertex) is re-cast with a tiny shift.

Candidate faces come from a uniform 2-D bin grid over (y, z) (CSR layout): every face is listed in
each bin its yz bounding box overlaps, so a ray only looks at the faces of its bin.

All lengths in the mesh's own units (m in flybyinv); arrays are float64 / int64.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, prange


def triangle_array(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Corner coordinates of every face, shape (n_faces, 3, 3), C-contiguous float64."""
    return np.ascontiguousarray(np.asarray(vertices, np.float64)[np.asarray(faces, np.int64)])


@jit
def _orient(ay, az, by, bz, py, pz):
    """Twice the signed area of the 2-D triangle (a, b, p) in the (y, z) plane."""
    return (by - ay) * (pz - az) - (bz - az) * (py - ay)


@jit
def _edge_sign(ay, az, by, bz, py, pz):
    """Sign (+1/-1) of ``orient(a, b, p + (eps, eps^2))``; 0 only for a degenerate edge a == b.

    Evaluated with a canonical (lexicographic) vertex order, so that ``_edge_sign(b, a, p)`` is
    exactly ``-_edge_sign(a, b, p)`` in floating point.
    """
    flip = 1
    if ay > by or (ay == by and az > bz):
        ay, az, by, bz = by, bz, ay, az
        flip = -1
    d = _orient(ay, az, by, bz, py, pz)
    if d == 0.0:
        d = -(bz - az)  # coefficient of eps
        if d == 0.0:
            d = by - ay  # coefficient of eps^2
    if d > 0.0:
        return flip
    if d < 0.0:
        return -flip
    return 0


@jit
def _crossing(tri, f, py, pz):
    """Crossing of the +x ray through (py, pz) with face ``f``: ``(sign, x)``, sign 0 if none."""
    y0, z0 = tri[f, 0, 1], tri[f, 0, 2]
    y1, z1 = tri[f, 1, 1], tri[f, 1, 2]
    y2, z2 = tri[f, 2, 1], tri[f, 2, 2]
    s = _edge_sign(y0, z0, y1, z1, py, pz)
    if s == 0:
        return 0, 0.0
    if _edge_sign(y1, z1, y2, z2, py, pz) != s or _edge_sign(y2, z2, y0, z0, py, pz) != s:
        return 0, 0.0
    # barycentric weights of (py, pz); clamp round-off of the wrong sign so x stays in the face
    w0 = max(s * _orient(y1, z1, y2, z2, py, pz), 0.0)
    w1 = max(s * _orient(y2, z2, y0, z0, py, pz), 0.0)
    w2 = max(s * _orient(y0, z0, y1, z1, py, pz), 0.0)
    tot = w0 + w1 + w2
    if tot > 0.0:
        x = (w0 * tri[f, 0, 0] + w1 * tri[f, 1, 0] + w2 * tri[f, 2, 0]) / tot
    else:
        x = (tri[f, 0, 0] + tri[f, 1, 0] + tri[f, 2, 0]) / 3.0
    return s, x


@jit
def _bin_index(v, v0, width, nb):
    i = math.floor((v - v0) / width)
    return min(max(i, 0), nb - 1)


@jit
def build_yz_bins(tri, nby, nbz):
    """CSR lists of the faces whose yz bounding box overlaps each bin of an nby x nbz grid.

    Returns
    -------
    lo : ndarray (2,)
        (y, z) of the grid's lower corner (the mesh's yz minimum).
    width : ndarray (2,)
        Bin widths in y and z.
    start : ndarray (nby * nbz + 1,) int64
        Faces of bin ``b = iy * nbz + iz`` are ``items[start[b]:start[b + 1]]``.
    items : ndarray int64
        Face indices.
    """
    nf = tri.shape[0]
    lo = np.empty(2)
    hi = np.empty(2)
    for a in range(2):
        lo[a] = np.min(tri[:, :, a + 1])
        hi[a] = np.max(tri[:, :, a + 1])
    width = np.empty(2)
    width[0] = (hi[0] - lo[0]) / nby if hi[0] > lo[0] else 1.0
    width[1] = (hi[1] - lo[1]) / nbz if hi[1] > lo[1] else 1.0
    rng = np.empty((nf, 4), dtype=np.int64)
    count = np.zeros(nby * nbz + 1, dtype=np.int64)
    for f in range(nf):
        rng[f, 0] = _bin_index(min(tri[f, 0, 1], tri[f, 1, 1], tri[f, 2, 1]), lo[0], width[0], nby)
        rng[f, 1] = _bin_index(max(tri[f, 0, 1], tri[f, 1, 1], tri[f, 2, 1]), lo[0], width[0], nby)
        rng[f, 2] = _bin_index(min(tri[f, 0, 2], tri[f, 1, 2], tri[f, 2, 2]), lo[1], width[1], nbz)
        rng[f, 3] = _bin_index(max(tri[f, 0, 2], tri[f, 1, 2], tri[f, 2, 2]), lo[1], width[1], nbz)
        for iy in range(rng[f, 0], rng[f, 1] + 1):
            for iz in range(rng[f, 2], rng[f, 3] + 1):
                count[iy * nbz + iz + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for f in range(nf):
        for iy in range(rng[f, 0], rng[f, 1] + 1):
            for iz in range(rng[f, 2], rng[f, 3] + 1):
                b = iy * nbz + iz
                items[fill[b]] = f
                fill[b] += 1
    return lo, width, start, items


@jit
def _ray_crossings(tri, lo, width, start, items, nby, nbz, py, pz, xc, sc):
    """Crossings of the ray through (py, pz) into ``xc``/``sc``; returns (count, sum of signs)."""
    n = 0
    total = 0
    if py < lo[0] or pz < lo[1]:
        return 0, 0
    b = _bin_index(py, lo[0], width[0], nby) * nbz + _bin_index(pz, lo[1], width[1], nbz)
    for m in range(start[b], start[b + 1]):
        s, x = _crossing(tri, items[m], py, pz)
        if s != 0:
            xc[n] = x
            sc[n] = s
            total += s
            n += 1
    return n, total


@jit
def _robust_crossings(tri, lo, width, start, items, nby, nbz, py, pz, xc, sc):
    """As :func:`_ray_crossings`, re-casting a shifted ray if the signs do not sum to zero.

    Returns (count, status): status 0 = consistent, 1 = consistent after a shift, 2 = failed.
    """
    n, total = _ray_crossings(tri, lo, width, start, items, nby, nbz, py, pz, xc, sc)
    if total == 0:
        return n, 0
    step = 1e-9 * max(width[0], width[1])
    for attempt in range(1, 4):
        d = step * attempt
        n, total = _ray_crossings(tri, lo, width, start, items, nby, nbz,
                                  py + d, pz + 0.7071 * d, xc, sc)
        if total == 0:
            return n, 1
    return n, 2


@jit(parallel=True)
def points_inside_mesh(tri, lo, width, start, items, nby, nbz, points):
    """Inside test of arbitrary points (n, 3); returns (inside bool (n,), status int8 (n,))."""
    n = points.shape[0]
    inside = np.zeros(n, dtype=np.bool_)
    status = np.zeros(n, dtype=np.int8)
    maxbin = 0
    for b in range(start.shape[0] - 1):
        maxbin = max(maxbin, start[b + 1] - start[b])
    for i in prange(n):
        xc = np.empty(maxbin)
        sc = np.empty(maxbin, dtype=np.int64)
        nc, st = _robust_crossings(tri, lo, width, start, items, nby, nbz,
                                   points[i, 1], points[i, 2], xc, sc)
        w = 0
        for m in range(nc):
            if xc[m] > points[i, 0]:
                w += sc[m]
        inside[i] = w > 0
        status[i] = st
    return inside, status


@jit(parallel=True)
def grid_inside_mesh(tri, lo, width, start, items, nby, nbz, xs, ys, zs):
    """Scanline fill: which nodes of the grid ``xs x ys x zs`` (each sorted ascending) are inside.

    Returns (inside bool (nx, ny, nz), status int8 (ny, nz)) with status as in
    :func:`_robust_crossings` per (y, z) column.
    """
    nx, ny, nz = xs.shape[0], ys.shape[0], zs.shape[0]
    inside = np.zeros((nx, ny, nz), dtype=np.bool_)
    status = np.zeros((ny, nz), dtype=np.int8)
    maxbin = 0
    for b in range(start.shape[0] - 1):
        maxbin = max(maxbin, start[b + 1] - start[b])
    for col in prange(ny * nz):
        j = col // nz
        k = col - j * nz
        xc = np.empty(maxbin)
        sc = np.empty(maxbin, dtype=np.int64)
        nc, st = _robust_crossings(tri, lo, width, start, items, nby, nbz, ys[j], zs[k], xc, sc)
        status[j, k] = st
        # insertion sort of the (few) crossings by x
        for a in range(1, nc):
            xa, sa = xc[a], sc[a]
            m = a - 1
            while m >= 0 and xc[m] > xa:
                xc[m + 1] = xc[m]
                sc[m + 1] = sc[m]
                m -= 1
            xc[m + 1] = xa
            sc[m + 1] = sa
        # sweep: winding behind x is minus the signs of the crossings already passed
        w = 0
        c = 0
        for i in range(nx):
            while c < nc and xc[c] < xs[i]:
                w -= sc[c]
                c += 1
            if c == nc:
                break
            inside[i, j, k] = w > 0
    return inside, status
