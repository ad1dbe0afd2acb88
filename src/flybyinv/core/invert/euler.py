"""Euler-equation residual kernels (paper Sec. 2.4.1, Eqs. 7 and 12).

Residual at sample k for a trial inertia tensor ``I`` (B axes, about the centre of mass)::

    e_k(I) = I omega_dot_k + omega_k × (I omega_k) - tau_k(I),
    tau_k(I) = 3 GM / |r_k|^5  (r_Bk × I r_Bk)                 (MacCullagh, docs/design.md §7)

with ``omega`` in B (rad/s), ``omega_dot`` in B (rad/s^2) and ``r_B`` the Earth->body vector in
B (m). The paper's Eq. 12 writes the first term as ``omega_dot``; that is a typo, the Euler
equation it comes from (Eq. 7) has ``I omega_dot``. ``e_k`` is linear in the six components
``p = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` (``Ixy`` is the tensor's own entry): ``e_k = A_k p``.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, prange

PARAMETERS = ("Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
"""Column order of :func:`euler_design_matrix`."""


@jit
def _basis_apply(j, v, out):
    """``out = E_j v`` for the symmetric basis matrix E_j of parameter j (PARAMETERS order)."""
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    if j == 0:
        out[0] = v[0]
    elif j == 1:
        out[1] = v[1]
    elif j == 2:
        out[2] = v[2]
    elif j == 3:
        out[0] = v[1]
        out[1] = v[0]
    elif j == 4:
        out[0] = v[2]
        out[2] = v[0]
    else:
        out[1] = v[2]
        out[2] = v[1]


@jit
def euler_design_matrix(omega, omega_dot, r_b, gm):
    """Design matrix of the Euler residual, ``A[k] @ p = e_k`` (Eq. 12 with ``I omega_dot``).

    Parameters
    ----------
    omega, omega_dot : ndarray, shape (n, 3)
        Angular velocity (rad/s) and acceleration (rad/s^2) in B.
    r_b : ndarray, shape (n, 3)
        Earth -> body centre vector in B (m).
    gm : float
        Earth's GM (m^3/s^2).

    Returns
    -------
    ndarray, shape (n, 3, 6)
        Column j is the residual of the basis tensor E_j (PARAMETERS order), rad/s^2 per unit
        inertia.
    """
    n = omega.shape[0]
    A = np.empty((n, 3, 6))
    a = np.empty(3)
    b = np.empty(3)
    c = np.empty(3)
    for k in range(n):
        w = omega[k]
        r = r_b[k]
        rn2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        kk = 3.0 * gm / (rn2 * rn2 * np.sqrt(rn2))
        for j in range(6):
            _basis_apply(j, omega_dot[k], a)
            _basis_apply(j, w, b)
            _basis_apply(j, r, c)
            A[k, 0, j] = a[0] + (w[1] * b[2] - w[2] * b[1]) - kk * (r[1] * c[2] - r[2] * c[1])
            A[k, 1, j] = a[1] + (w[2] * b[0] - w[0] * b[2]) - kk * (r[2] * c[0] - r[0] * c[2])
            A[k, 2, j] = a[2] + (w[0] * b[1] - w[1] * b[0]) - kk * (r[0] * c[1] - r[1] * c[0])
    return A


@jit(parallel=True)
def euler_fitness_naive(ratios, omega, omega_dot, r_b, gm):
    """Sum over samples of ``|I w_dot + w × I w - tau(I)|^2`` for each particle (per sample).

    Parameters
    ----------
    ratios : ndarray, shape (m, 5)
        Trial ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` (Ixx = 1), one row per particle.
    omega, omega_dot, r_b, gm
        As :func:`euler_design_matrix`.

    Returns
    -------
    ndarray, shape (m,)
        Fitness (rad^2/s^4 for the normalised tensor), O(n) work per particle.
    """
    m = ratios.shape[0]
    n = omega.shape[0]
    out = np.empty(m)
    for p in prange(m):
        I = np.empty((3, 3))
        I[0, 0] = 1.0
        I[1, 1] = ratios[p, 0]
        I[2, 2] = ratios[p, 1]
        I[0, 1] = I[1, 0] = ratios[p, 2]
        I[0, 2] = I[2, 0] = ratios[p, 3]
        I[1, 2] = I[2, 1] = ratios[p, 4]
        s = 0.0
        for k in range(n):
            w = omega[k]
            wd = omega_dot[k]
            r = r_b[k]
            rn2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
            kk = 3.0 * gm / (rn2 * rn2 * np.sqrt(rn2))
            Iw0 = I[0, 0] * w[0] + I[0, 1] * w[1] + I[0, 2] * w[2]
            Iw1 = I[1, 0] * w[0] + I[1, 1] * w[1] + I[1, 2] * w[2]
            Iw2 = I[2, 0] * w[0] + I[2, 1] * w[1] + I[2, 2] * w[2]
            Ir0 = I[0, 0] * r[0] + I[0, 1] * r[1] + I[0, 2] * r[2]
            Ir1 = I[1, 0] * r[0] + I[1, 1] * r[1] + I[1, 2] * r[2]
            Ir2 = I[2, 0] * r[0] + I[2, 1] * r[1] + I[2, 2] * r[2]
            e0 = (I[0, 0] * wd[0] + I[0, 1] * wd[1] + I[0, 2] * wd[2]
                  + (w[1] * Iw2 - w[2] * Iw1) - kk * (r[1] * Ir2 - r[2] * Ir1))
            e1 = (I[1, 0] * wd[0] + I[1, 1] * wd[1] + I[1, 2] * wd[2]
                  + (w[2] * Iw0 - w[0] * Iw2) - kk * (r[2] * Ir0 - r[0] * Ir2))
            e2 = (I[2, 0] * wd[0] + I[2, 1] * wd[1] + I[2, 2] * wd[2]
                  + (w[0] * Iw1 - w[1] * Iw0) - kk * (r[0] * Ir1 - r[1] * Ir0))
            s += e0 * e0 + e1 * e1 + e2 * e2
        out[p] = s
    return out
