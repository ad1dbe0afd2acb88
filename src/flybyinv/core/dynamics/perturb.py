"""Perturbing accelerations and torques beyond the point-mass Earth: Earth J2, Moon, Sun.

All vectors in the geocentric inertial frame N (ICRF axes) unless a ``_b`` suffix says B.

Packed settings ``pp`` (float64, :data:`N_PP` + number of third bodies)::

    [j2_on, gm_earth, J2, R_E, pole_x, pole_y, pole_z, n_third, indirect, t_table0, seg_len,
     n_seg, (spare), gm_third_0, degree_third_0, gm_third_1, degree_third_1, ...]

and ``cheb`` (n_third, n_seg, 3, n_coef): Chebyshev coefficients of each third body's geocentric
position (m) on consecutive segments of ``seg_len`` seconds starting at ``t_table0`` (seconds past
the scenario epoch). ``n_third = 0`` and ``j2_on = 0`` switch every term off.

Terms (docs/design.md §7):

* **Earth J2** on the orbit (point-mass body): ``a = grad U``,
  ``U = (GM J2 R^2 / 2) (r^-3 - 3 z^2 r^-5)`` with ``z = p . r`` along Earth's pole ``p``; and the
  J2 field's tidal torque on the body's quadrupole, ``tau_a = -eps_abc (I H_b)_bc`` with ``H`` the
  Hessian of ``U`` (the same form gives MacCullagh's ``3 GM/r^5 r x I r`` for a point mass).
  Neglected: J2 x body degree >= 3 torque and J2 force on the body's moments (relative 1e-11).
* **Third bodies** (Moon, Sun): acceleration relative to Earth
  ``-GM_p [(r - r_p)/|r - r_p|^3 + r_p/|r_p|^3]`` in Battin's cancellation-free form
  (Battin 1999, Sec. 8.4, ``f(q)``); the indirect term ``r_p/|r_p|^3`` can be switched off
  (``indirect = 0``: a perturber fixed in N, for the conservation test). Their torque and the
  force on the body's higher moments use the same mass-moment kernel as Earth's field, to
  their ``degree_third`` (2..4; below 2: point mass, no torque).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from .gravity import force_torque_mass_moments

N_PP = 13
PP_J2_ON, PP_GM, PP_J2, PP_RE, PP_POLE = 0, 1, 2, 3, 4
PP_N_THIRD, PP_INDIRECT, PP_T0, PP_SEG, PP_NSEG = 7, 8, 9, 10, 11


def no_perturbations():
    """``(pp, cheb)`` with every term off (the paper's point-mass Earth)."""
    pp = np.zeros(N_PP)
    pp[PP_SEG] = 1.0
    return pp, np.zeros((0, 1, 3, 1))


@jit
def j2_acceleration(r, pole, gm, j2, re):
    """Earth J2 acceleration (m/s^2) at geocentric ``r`` (m); ``pole`` unit vector of Earth's axis."""
    x2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    rn = math.sqrt(x2)
    z = pole[0] * r[0] + pole[1] * r[1] + pole[2] * r[2]
    c = 0.5 * gm * j2 * re * re
    r5 = 1.0 / (x2 * x2 * rn)
    r7 = r5 / x2
    a = np.empty(3)
    for i in range(3):
        # dU/dx_i = C (-3 x_i r^-5 - 6 z p_i r^-5 + 15 z^2 x_i r^-7)
        a[i] = c * (-3.0 * r[i] * r5 - 6.0 * z * pole[i] * r5 + 15.0 * z * z * r[i] * r7)
    return a


@jit
def j2_hessian(r, pole, gm, j2, re):
    """Hessian ``d^2 U / dx_i dx_j`` (1/s^2) of the J2 potential at ``r`` (m), in N."""
    x2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    rn = math.sqrt(x2)
    z = pole[0] * r[0] + pole[1] * r[1] + pole[2] * r[2]
    c = 0.5 * gm * j2 * re * re
    r5 = 1.0 / (x2 * x2 * rn)
    r7 = r5 / x2
    r9 = r7 / x2
    H = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            dij = 1.0 if i == j else 0.0
            H[i, j] = c * (-3.0 * dij * r5 + 15.0 * r[i] * r[j] * r7 - 6.0 * pole[i] * pole[j] * r5
                           + 30.0 * z * (pole[i] * r[j] + pole[j] * r[i]) * r7
                           + 15.0 * z * z * dij * r7 - 105.0 * z * z * r[i] * r[j] * r9)
    return H


@jit
def _mul3(A, B):
    """3x3 product by explicit loops (BLAS calls cost more than the arithmetic here)."""
    C = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            C[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return C


@jit
def _rotate_to_body(R, H):
    """``R^T H R``: a tensor from N into B axes."""
    HR = _mul3(H, R)
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = R[0, i] * HR[0, j] + R[1, i] * HR[1, j] + R[2, i] * HR[2, j]
    return out


@jit
def quadrupole_torque(H_b, I):
    """Torque (N m, B) of a field with potential Hessian ``H_b`` (B axes) on inertia ``I``:
    ``tau = sum m d x (H d) = -eps_abc (I H)_bc`` (the trace part of I drops out)."""
    IH = _mul3(I, H_b)
    tau = np.empty(3)
    tau[0] = -(IH[1, 2] - IH[2, 1])
    tau[1] = -(IH[2, 0] - IH[0, 2])
    tau[2] = -(IH[0, 1] - IH[1, 0])
    return tau


@jit
def third_body_acceleration(r, r_p, gm_p, indirect):
    """Acceleration (m/s^2) of a body at ``r`` relative to Earth from a point mass at ``r_p``.

    ``indirect`` true: ``-GM_p [d/|d|^3 + r_p/|r_p|^3]`` with ``d = r - r_p``, evaluated as
    Battin's ``-GM_p/|d|^3 (r + f(q) r_p)``, ``q = r.(r - 2 r_p)/|r_p|^2``,
    ``f = q (3 + 3q + q^2) / (1 + (1 + q)^1.5)``. False: only the direct term (fixed perturber).
    """
    d = np.empty(3)
    for i in range(3):
        d[i] = r[i] - r_p[i]
    dn = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    k = gm_p / (dn * dn * dn)
    a = np.empty(3)
    if indirect:
        rp2 = r_p[0] * r_p[0] + r_p[1] * r_p[1] + r_p[2] * r_p[2]
        q = (r[0] * (r[0] - 2.0 * r_p[0]) + r[1] * (r[1] - 2.0 * r_p[1])
             + r[2] * (r[2] - 2.0 * r_p[2])) / rp2
        f = q * (3.0 + 3.0 * q + q * q) / (1.0 + (1.0 + q) ** 1.5)
        for i in range(3):
            a[i] = -k * (r[i] + f * r_p[i])
    else:
        for i in range(3):
            a[i] = -k * d[i]
    return a


@jit
def chebyshev_position(cheb, body, t, t0, seg, n_seg):
    """Geocentric position (m) of third body ``body`` at ``t`` (s) from its Chebyshev table.

    Times outside the table use the nearest segment's polynomial (the caller builds the table
    to cover the integration interval)."""
    k = int((t - t0) // seg)
    k = max(k, 0)
    k = min(k, n_seg - 1)
    x = 2.0 * (t - t0 - k * seg) / seg - 1.0
    n_coef = cheb.shape[3]
    out = np.empty(3)
    for c in range(3):
        b1 = 0.0
        b2 = 0.0
        for j in range(n_coef - 1, 0, -1):  # Clenshaw
            b0 = 2.0 * x * b1 - b2 + cheb[body, k, c, j]
            b2 = b1
            b1 = b0
        out[c] = x * b1 - b2 + cheb[body, k, c, 0]
    return out


@jit
def perturbation_force_torque(t, r, R, I, T, total_mass, coupled, pp, cheb):
    """Extra acceleration (m/s^2, N) of the centre of mass and torque (N m, B) about it.

    ``r``: geocentric centre of mass (m, N); ``R``: B->N rotation matrix; ``I`` (3, 3) inertia
    about the centre of mass in B (kg m^2); ``T`` the inertia integrals; ``coupled``: add the
    third bodies' force on the body's higher moments (the orbit of Eq. 4), else point mass.
    """
    acc = np.zeros(3)
    tau = np.zeros(3)
    if pp[PP_J2_ON] != 0.0:
        pole = pp[PP_POLE:PP_POLE + 3]
        acc += j2_acceleration(r, pole, pp[PP_GM], pp[PP_J2], pp[PP_RE])
        H = j2_hessian(r, pole, pp[PP_GM], pp[PP_J2], pp[PP_RE])
        tau += quadrupole_torque(_rotate_to_body(R, H), I)
    n_third = int(pp[PP_N_THIRD])
    indirect = pp[PP_INDIRECT] != 0.0
    for b in range(n_third):
        gm_p = pp[N_PP + 2 * b]
        degree = int(pp[N_PP + 2 * b + 1])
        r_p = chebyshev_position(cheb, b, t, pp[PP_T0], pp[PP_SEG], int(pp[PP_NSEG]))
        acc += third_body_acceleration(r, r_p, gm_p, indirect)
        if degree >= 2:
            rel_b = np.empty(3)  # perturber-to-body vector in B: R^T (r - r_p)
            for i in range(3):
                rel_b[i] = (R[0, i] * (r[0] - r_p[0]) + R[1, i] * (r[1] - r_p[1])
                            + R[2, i] * (r[2] - r_p[2]))
            F_b, tau_p = force_torque_mass_moments(rel_b, T, degree, gm_p)
            tau += tau_p
            if coupled:
                # the moments' force beyond the monopole (already in the Battin term)
                x2 = rel_b[0] * rel_b[0] + rel_b[1] * rel_b[1] + rel_b[2] * rel_b[2]
                k = gm_p / (x2 * math.sqrt(x2))
                for i in range(3):
                    e = 0.0
                    for j in range(3):
                        e += R[i, j] * (F_b[j] / total_mass + k * rel_b[j])
                    acc[i] += e
    return acc, tau


@jit
def orbit_variational_rhs(t, y, gm, pp, cheb, with_stm):
    """Point-mass orbit under Earth + the perturbations ``pp`` and, with ``with_stm``, its
    state-transition matrix: ``y = [r, v, Phi (6x6 row-major)]``, ``dPhi/dt = A Phi`` with
    ``A = [[0, E], [G, 0]]``, ``G = da/dr`` (Earth: ``GM (3 r r^T - r^2 E)/r^5``; J2: its
    Hessian; third bodies: ``GM_p (3 d d^T - d^2 E)/d^5``, ``d = r - r_p``; the indirect term
    does not depend on r). The inversion's orbit model (``flybyinv.invert.orbit_perturbed``)."""
    n = y.shape[0]
    out = np.zeros(n)
    r = y[0:3]
    x2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    rn = math.sqrt(x2)
    k = gm / (x2 * rn)
    for i in range(3):
        out[i] = y[3 + i]
        out[3 + i] = -k * r[i]
    G = np.zeros((3, 3))
    if with_stm:
        k5 = gm / (x2 * x2 * rn)
        for i in range(3):
            for j in range(3):
                G[i, j] = k5 * (3.0 * r[i] * r[j] - (x2 if i == j else 0.0))
    if pp[PP_J2_ON] != 0.0:
        pole = pp[PP_POLE:PP_POLE + 3]
        a = j2_acceleration(r, pole, pp[PP_GM], pp[PP_J2], pp[PP_RE])
        for i in range(3):
            out[3 + i] += a[i]
        if with_stm:
            G += j2_hessian(r, pole, pp[PP_GM], pp[PP_J2], pp[PP_RE])
    indirect = pp[PP_INDIRECT] != 0.0
    for b in range(int(pp[PP_N_THIRD])):
        gm_p = pp[N_PP + 2 * b]
        r_p = chebyshev_position(cheb, b, t, pp[PP_T0], pp[PP_SEG], int(pp[PP_NSEG]))
        a = third_body_acceleration(r, r_p, gm_p, indirect)
        for i in range(3):
            out[3 + i] += a[i]
        if with_stm:
            d = r - r_p
            d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            kd = gm_p / (d2 * d2 * math.sqrt(d2))
            for i in range(3):
                for j in range(3):
                    G[i, j] += kd * (3.0 * d[i] * d[j] - (d2 if i == j else 0.0))
    if with_stm:
        # Phi rows 0-2: dPhi_r = Phi_v; rows 3-5: dPhi_v = G Phi_r
        for i in range(3):
            for j in range(6):
                out[6 + 6 * i + j] = y[6 + 6 * (3 + i) + j]
                acc = 0.0
                for m in range(3):
                    acc += G[i, m] * y[6 + 6 * m + j]
                out[6 + 6 * (3 + i) + j] = acc
    return out


@jit
def tidal_tensors(t, r, pp, cheb):
    """Potential Hessians (1/s^2, N) of the perturbing fields at geocentric positions ``r``
    (n, 3) m and times ``t`` (n,) s: Earth's J2 and each third body's
    ``GM_p (3 d d^T - d^2 E)/d^5`` (``d = r - r_p``). The torque of such a field on a body is
    ``-eps_abc (I R^T H R)_bc`` (:func:`quadrupole_torque`); the inversion's attitude arc uses it
    (degree 2). Returns (n, 3, 3)."""
    n = r.shape[0]
    out = np.zeros((n, 3, 3))
    for k in range(n):
        rk = r[k]
        if pp[PP_J2_ON] != 0.0:
            out[k] += j2_hessian(rk, pp[PP_POLE:PP_POLE + 3], pp[PP_GM], pp[PP_J2], pp[PP_RE])
        for b in range(int(pp[PP_N_THIRD])):
            gm_p = pp[N_PP + 2 * b]
            r_p = chebyshev_position(cheb, b, t[k], pp[PP_T0], pp[PP_SEG], int(pp[PP_NSEG]))
            d = rk - r_p
            d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
            kd = gm_p / (d2 * d2 * math.sqrt(d2))
            for i in range(3):
                for j in range(3):
                    out[k, i, j] += kd * (3.0 * d[i] * d[j] - (d2 if i == j else 0.0))
    return out
