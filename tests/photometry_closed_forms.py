"""Closed forms of disc-integrated brightness the photometry tests compare with, written
independently of the package, and a sphere mesh aligned with the lit-and-visible lune (its
discretisation error is then a smooth power series in the mesh spacing, so Richardson
extrapolation removes it). Not a test module.

Geometry: unit vectors ``o`` (to the observer) and ``s`` (to the Sun) at phase angle ``alpha``.
On the unit sphere, photometric coordinates (latitude ``b`` from the pole ``P = o × s``,
longitude ``l`` from ``o`` toward ``s``): ``mu = cos b cos l``, ``mu0 = cos b cos(l - alpha)``;
lit and visible is the lune ``alpha - pi/2 <= l <= pi/2``.

* Lommel–Seeliger sphere of radius R (Hapke 1993; Muinonen & Lumme 2015, A&A 584, A23):
  ``int mu mu0 / (mu + mu0) dA = (pi R^2 / 2) [1 - sin(a/2) tan(a/2) ln cot(a/4)]``;
* Lambert sphere (Russell 1916): ``int mu mu0 dA = (2 R^2 / 3) [sin a + (pi - a) cos a]``;
* Lommel–Seeliger ellipsoid ``x = A y`` (A = diag(a, b, c), |y| = 1), any geometry: with
  ``w_o = A^-1 o``, ``w_s = A^-1 s`` (Nanson: ``n dA = det(A) A^-1 y dOmega``) the integrand
  becomes ``det(A) (w_o.y)(w_s.y) / ((w_o + w_s).y) dOmega``: a weighted L-S sphere,

      L = det(A) (pi / 2) p q G,  G = int_{a'-pi/2}^{pi/2} cos l cos(l - a') / (p cos l + q cos(l - a')) dl

  with ``p = |w_o|``, ``q = |w_s|``, ``a'`` the angle between them, and ``G`` elementary
  (``p cos l + q cos(l - a') = K cos(l - d)``), :func:`ls_weighted_sphere`. At zero phase
  ``L = (pi/2) abc |A^-1 u|``: half the projected area (the same result as Muinonen & Lumme's).
* Lambert ellipsoid: ``det(A) int (w_o.y)(w_s.y) / |A^-1 y| dOmega`` over the lune is not
  elementary; :func:`lambert_ellipsoid` integrates it by Gauss–Legendre in photometric
  coordinates (smooth integrand, exponential convergence: 1e-13 at 200 x 200 nodes).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss


def ls_sphere(alpha, radius=1.0):
    a = float(alpha)
    if a == 0.0:
        return np.pi / 2 * radius ** 2
    return np.pi / 2 * radius ** 2 * (1.0 - np.sin(a / 2) * np.tan(a / 2)
                                      * np.log(1.0 / np.tan(a / 4)))


def lambert_sphere(alpha, radius=1.0):
    a = float(alpha)
    return 2.0 / 3.0 * radius ** 2 * (np.sin(a) + (np.pi - a) * np.cos(a))


def _g(p, q, a):
    """``G(p, q, a)`` of the module docstring, elementary: with ``l -> -l`` the lune is
    ``[-pi/2, pi/2 - a]`` and the denominator ``p cos l + q cos(l + a) = k cos(l + d)``; in
    ``th = l + d`` the integrand is ``(2 cos th cos g - 2 sin th sin g + (cos a - cos g) sec th)
    / (2 k)`` with ``g = a - 2 d``."""
    if a < 1e-12:
        return 2.0 / (p + q)
    k = np.sqrt(p * p + q * q + 2 * p * q * np.cos(a))
    d = np.arctan2(q * np.sin(a), p + q * np.cos(a))
    g = a - 2 * d

    def F(th):
        return (2 * np.sin(th) * np.cos(g) + 2 * np.cos(th) * np.sin(g)
                + (np.cos(a) - np.cos(g)) * np.log(1.0 / np.cos(th) + np.tan(th)))

    return (F(np.pi / 2 - a + d) - F(-np.pi / 2 + d)) / (2 * k)


def ls_ellipsoid(axes, o, s):
    """Lommel–Seeliger brightness of the ellipsoid of semi-axes ``axes`` (module docstring)."""
    A = np.asarray(axes, float)
    wo, ws = np.asarray(o) / A, np.asarray(s) / A
    p, q = np.linalg.norm(wo), np.linalg.norm(ws)
    a = np.arccos(np.clip(wo @ ws / (p * q), -1.0, 1.0))
    return np.prod(A) * np.pi / 2 * p * q * _g(p, q, a)


def _frame(o, s):
    """``(e1, e2, P, alpha)``: e1 along o, e2 in the (o, s) plane toward s, P = e1 × e2."""
    e1 = o / np.linalg.norm(o)
    e2 = s - (s @ e1) * e1
    if np.linalg.norm(e2) < 1e-12 * np.linalg.norm(s):
        e2 = np.cross(e1, [0.3, 0.5, 0.7])
    e2 = e2 / np.linalg.norm(e2)
    alpha = np.arccos(np.clip(s @ e1 / np.linalg.norm(s), -1.0, 1.0))
    return e1, e2, np.cross(e1, e2), alpha


def lambert_ellipsoid(axes, o, s, nodes=200):
    """Lambert brightness of the ellipsoid (module docstring), Gauss–Legendre."""
    A = np.asarray(axes, float)
    wo, ws = np.asarray(o) / A, np.asarray(s) / A
    e1, e2, P, a = _frame(wo, ws)
    xb, wb = leggauss(nodes)
    b, wb = xb * np.pi / 2, wb * np.pi / 2
    lo, hi = a - np.pi / 2, np.pi / 2
    xl, wl = leggauss(nodes)
    lam, wl = lo + (xl + 1) / 2 * (hi - lo), wl * (hi - lo) / 2
    B, L = np.meshgrid(b, lam, indexing="ij")
    y = (np.cos(B)[..., None] * (np.cos(L)[..., None] * e1 + np.sin(L)[..., None] * e2)
         + np.sin(B)[..., None] * P)
    f = (y @ wo) * (y @ ws) / np.linalg.norm(y / A, axis=-1) * np.cos(B)
    return np.prod(A) * np.einsum("i,j,ij->", wb, wl, f)


def lune_mesh(axes, o, s, n):
    """A closed triangle mesh of the ellipsoid ``axes`` (an affine image of a latitude-longitude
    sphere) whose meridians include the lune's edges (in the directions ``A^-1 o``, ``A^-1 s``:
    every facet is then wholly inside or outside the lune): ``n`` longitude steps across the
    lune, ``n`` around the rest, ``n`` latitude steps. Returns ``(vertices, faces)``."""
    A = np.asarray(axes, float)
    e1, e2, P, a = _frame(np.asarray(o) / A, np.asarray(s) / A)
    lam = np.r_[np.linspace(a - np.pi / 2, np.pi / 2, n + 1)[:-1],
                np.linspace(np.pi / 2, a + 3 * np.pi / 2, n + 1)[:-1]]
    beta = np.linspace(-np.pi / 2, np.pi / 2, n + 1)[1:-1]
    B, L = np.meshgrid(beta, lam, indexing="ij")
    ring = (np.cos(B)[..., None] * (np.cos(L)[..., None] * e1 + np.sin(L)[..., None] * e2)
            + np.sin(B)[..., None] * P)
    V = np.vstack([-P, P, ring.reshape(-1, 3)]) * A
    nb, nl = beta.size, lam.size

    def idx(i, j):
        return 2 + i * nl + (j % nl)

    F = []
    for j in range(nl):
        F.append((0, idx(0, j + 1), idx(0, j)))
        F.append((1, idx(nb - 1, j), idx(nb - 1, j + 1)))
        for i in range(nb - 1):
            p00, p01, p10, p11 = idx(i, j), idx(i, j + 1), idx(i + 1, j), idx(i + 1, j + 1)
            F.append((p00, p01, p11))
            F.append((p00, p11, p10))
    return V, np.array(F)
