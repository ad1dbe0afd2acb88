"""Attitude kernels of the better inertia estimators (issue 4): torque columns and the batch
propagation with variational equations.

Torque as a linear map of the inertia integrals
-----------------------------------------------
The mass-moment torque of :func:`flybyinv.core.dynamics.gravity.force_torque_mass_moments` is
linear in the inertia integrals ``T_gamma`` (about the centre of mass, body frame B)::

    tau = GM sum_gamma C_gamma(r_B) T_gamma,
    C_gamma,c = sum_{m: gamma_m >= 1} sum_l eps_{c m l} (alpha_l + 1) a_{alpha + e_l}(r_B),
    alpha = gamma - e_m,

with ``a_beta`` the Taylor coefficients of ``1/|r|`` (:func:`inverse_distance_taylor`). Degree 2
(``gamma`` at graded positions 4..9) is the MacCullagh torque ``3 GM/|r|^5 (r_B × I r_B)``; degree 3
(positions 10..19) the octupole. The gradient follows from ``d a_beta / d r_i = (beta_i + 1)
a_{beta + e_i}``.

Normalisation (docs/design.md §5): everything here works with the tensor normalised to ``Ixx = 1``,
``Ihat = I / Ixx``, and the normalised integrals ``That = T / Ixx`` (degree 2 dimensionless,
``That_2 = tr(Ihat)/2 E - Ihat``; degree 3 in m).

Batch propagation
-----------------
State: attitude ``q`` (scalar first, B -> N) and ``omega`` (rad/s, B), Euler's equation
``Ihat omega_dot + omega × Ihat omega = tau(That)/Ixx`` along a given orbit ``r_N(t)`` (m, N).
Sensitivities ``Z = [dphi; domega] / dp`` (6 × P) with ``dphi`` the body-frame small rotation of
the attitude (``q' = q ⊗ exp(dphi)``)::

    dphi_dot   = domega - omega × dphi
    domega_dot = Ihat^-1 [ dtau/dr_B (r_B × dphi + R^T dr_N) + tau_p
                           - dIhat omega_dot - (domega × Ihat omega + omega × Ihat domega
                           + omega × dIhat omega) ]

External tidal fields (issue 8: Earth J2, Moon, Sun) enter as a potential Hessian ``H_N`` per
node (1/s^2, N; :func:`flybyinv.core.dynamics.perturb.tidal_tensors`) with the degree-2 torque
``tau/Ixx = -eps_abc (Ihat R^T H_N R)_bc``; its attitude and ratio derivatives are exact, its
dependence on the orbit columns is left out of the sensitivities (it is <= 1e-3 of Earth's).

Parameters p (column order): initial attitude rotation vector (3), initial omega (3), the five
ratios ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx``, ``n_m`` directions in the space of the ten degree-3
integrals (columns of ``B3``, m), and ``n_o`` orbit columns (``dr_N/dx`` given at the nodes).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from ..dynamics.gravity import inverse_distance_taylor
from ..multiindex import index_table, multi_indices
from ..rotation import quat_to_matrix

_IDX = index_table(5)
_MI = multi_indices(5)
N_T = 20
"""Inertia integrals of degree <= 3 in graded order (positions 4..9 degree 2, 10..19 degree 3)."""
T2_SLICE = slice(4, 10)
T3_SLICE = slice(10, 20)

# d That_2 / d Ihat_j for Ihat components [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (euler.PARAMETERS):
# T200 = (-Ixx + Iyy + Izz)/2, T110 = -Ixy, T101 = -Ixz, T020 = (Ixx - Iyy + Izz)/2,
# T011 = -Iyz, T002 = (Ixx + Iyy - Izz)/2   (J = sum m d d^T = tr(I)/2 E - I)
T2_FROM_INERTIA = np.array([
    [-0.5, 0.5, 0.5, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, -1.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, -1.0, 0.0],
    [0.5, -0.5, 0.5, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, -1.0],
    [0.5, 0.5, -0.5, 0.0, 0.0, 0.0],
])
"""(6, 6): ``That_2 (positions 4..9) = T2_FROM_INERTIA @ [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]``."""


@jit
def torque_columns(r_b, degree, grad):
    """Torque per unit inertia integral, and optionally its gradient in ``r_B``.

    Parameters
    ----------
    r_b : ndarray (3,)
        Earth -> body centre-of-mass vector in B (m).
    degree : int
        2 or 3: highest degree of integrals with a column (lower positions are zero).
    grad : bool
        Also return ``dC[c, i, p] = d C[c, p] / d r_i``.

    Returns
    -------
    C : ndarray (3, 20)
        ``tau = GM C @ T`` (N m per kg m^|gamma| and per unit GM).
    dC : ndarray (3, 3, 20)
        Gradient (zeros when ``grad`` is False).
    """
    idx = _IDX
    mi = _MI
    a = inverse_distance_taylor(r_b[0], r_b[1], r_b[2], degree + 2 if grad else degree + 1)
    C = np.zeros((3, N_T))
    dC = np.zeros((3, 3, N_T))
    hi = 10 if degree <= 2 else 20
    for p in range(4, hi):
        for m in range(3):
            if mi[p, m] == 0:
                continue
            a0 = mi[p, 0] - (m == 0)
            a1 = mi[p, 1] - (m == 1)
            a2 = mi[p, 2] - (m == 2)
            for l in range(3):
                if l == m:
                    continue
                c = 3 - m - l
                sign = 1.0 if m == (c + 1) % 3 else -1.0  # eps_{c m l}
                b0 = a0 + (l == 0)
                b1 = a1 + (l == 1)
                b2 = a2 + (l == 2)
                al = a0 if l == 0 else (a1 if l == 1 else a2)
                coef = sign * (al + 1)
                C[c, p] += coef * a[idx[b0, b1, b2]]
                if grad:
                    dC[c, 0, p] += coef * (b0 + 1) * a[idx[b0 + 1, b1, b2]]
                    dC[c, 1, p] += coef * (b1 + 1) * a[idx[b0, b1 + 1, b2]]
                    dC[c, 2, p] += coef * (b2 + 1) * a[idx[b0, b1, b2 + 1]]
    return C, dC


@jit
def _basis_matrix(j):
    """Symmetric basis tensor of inertia component j (0..5 = Ixx, Iyy, Izz, Ixy, Ixz, Iyz)."""
    E = np.zeros((3, 3))
    if j < 3:
        E[j, j] = 1.0
    elif j == 3:
        E[0, 1] = E[1, 0] = 1.0
    elif j == 4:
        E[0, 2] = E[2, 0] = 1.0
    else:
        E[1, 2] = E[2, 1] = 1.0
    return E


@jit
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@jit
def _eps_torque(A):
    """``-eps_abc A_bc``: the torque vector of the matrix ``A = Ihat H_B``."""
    out = np.empty(3)
    out[0] = -(A[1, 2] - A[2, 1])
    out[1] = -(A[2, 0] - A[0, 2])
    out[2] = -(A[0, 1] - A[1, 0])
    return out


@jit
def _rhs(y, Z, r_n, dr_n, H_n, ext, Ihat, Iinv, That, degree, B3, n_m, gm, sens, dy, dZ):
    """Attitude RHS (paper Eqs. 5-6, normalised) and the variational RHS (module docstring).

    ``y`` = [q (4), omega (3)]; ``Z`` (6, P); ``dr_n`` (3, n_o) orbit columns at this node;
    ``H_n`` (3, 3) the external tidal tensor in N, used when ``ext``.
    Writes ``dy`` (7,) and ``dZ`` (6, P)."""
    q = y[0:4]
    w = y[4:7]
    nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    R = quat_to_matrix(q / nq)
    r_b = R.T @ r_n
    C, dC = torque_columns(r_b, degree, sens)
    tau = gm * (C @ That)
    H_b = np.zeros((3, 3))
    if ext:
        for i in range(3):
            for j in range(3):
                acc = 0.0
                for a in range(3):
                    for b in range(3):
                        acc += R[a, i] * H_n[a, b] * R[b, j]
                H_b[i, j] = acc
        tau += _eps_torque(Ihat @ H_b)
    Iw = Ihat @ w
    wdot = Iinv @ (tau - _cross(w, Iw))
    dy[0] = 0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2])
    dy[1] = 0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1])
    dy[2] = 0.5 * (q[0] * w[1] - q[1] * w[2] + q[3] * w[0])
    dy[3] = 0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0])
    dy[4:7] = wdot
    if not sens:
        return
    P = Z.shape[1]
    dtau_dr = np.zeros((3, 3))
    for p in range(4, N_T):
        tp = That[p]
        if tp != 0.0:
            for c in range(3):
                for i in range(3):
                    dtau_dr[c, i] += tp * dC[c, i, p]
    for c in range(3):
        for i in range(3):
            dtau_dr[c, i] *= gm
    # direct torque of the ratio parameters (GM C2 @ T2_FROM_INERTIA[:, comp]) and of the
    # degree-3 directions (GM C3 @ B3[:, j])
    n_fixed = 11 + n_m
    M_ext = np.zeros((3, 3))  # d tau_ext / d phi: H_B -> H_B K - K H_B, K = [phi]x
    if ext:
        for e in range(3):
            K = np.zeros((3, 3))
            K[(e + 1) % 3, (e + 2) % 3] = -1.0
            K[(e + 2) % 3, (e + 1) % 3] = 1.0
            col = _eps_torque(Ihat @ (H_b @ K - K @ H_b))
            for c in range(3):
                M_ext[c, e] = col[c]
    RT = np.ascontiguousarray(R.T)
    direct = np.zeros(3)
    dr_b = np.empty(3)
    Iom = np.empty(3)
    for j in range(P):
        p0, p1, p2 = Z[0, j], Z[1, j], Z[2, j]
        o0, o1, o2 = Z[3, j], Z[4, j], Z[5, j]
        dr_b[0] = r_b[1] * p2 - r_b[2] * p1
        dr_b[1] = r_b[2] * p0 - r_b[0] * p2
        dr_b[2] = r_b[0] * p1 - r_b[1] * p0
        if j >= n_fixed:
            jo = j - n_fixed
            for c in range(3):
                dr_b[c] += RT[c, 0] * dr_n[0, jo] + RT[c, 1] * dr_n[1, jo] + RT[c, 2] * dr_n[2, jo]
        for c in range(3):
            Iom[c] = Ihat[c, 0] * o0 + Ihat[c, 1] * o1 + Ihat[c, 2] * o2
        a0 = (dtau_dr[0, 0] * dr_b[0] + dtau_dr[0, 1] * dr_b[1] + dtau_dr[0, 2] * dr_b[2]
              - (o1 * Iw[2] - o2 * Iw[1]) - (w[1] * Iom[2] - w[2] * Iom[1]))
        a1 = (dtau_dr[1, 0] * dr_b[0] + dtau_dr[1, 1] * dr_b[1] + dtau_dr[1, 2] * dr_b[2]
              - (o2 * Iw[0] - o0 * Iw[2]) - (w[2] * Iom[0] - w[0] * Iom[2]))
        a2 = (dtau_dr[2, 0] * dr_b[0] + dtau_dr[2, 1] * dr_b[1] + dtau_dr[2, 2] * dr_b[2]
              - (o0 * Iw[1] - o1 * Iw[0]) - (w[0] * Iom[1] - w[1] * Iom[0]))
        if ext:
            a0 += M_ext[0, 0] * p0 + M_ext[0, 1] * p1 + M_ext[0, 2] * p2
            a1 += M_ext[1, 0] * p0 + M_ext[1, 1] * p1 + M_ext[1, 2] * p2
            a2 += M_ext[2, 0] * p0 + M_ext[2, 1] * p1 + M_ext[2, 2] * p2
        if 6 <= j < 11:
            comp = j - 5  # Iyy=1 ... Iyz=5
            E = _basis_matrix(comp)
            for c in range(3):
                s_ = 0.0
                for i in range(6):
                    s_ += C[c, 4 + i] * T2_FROM_INERTIA[i, comp]
                direct[c] = gm * s_
            if ext:
                direct += _eps_torque(E @ H_b)
            Ew = E @ w
            Ewd = E @ wdot
            a0 += direct[0] - Ewd[0] - (w[1] * Ew[2] - w[2] * Ew[1])
            a1 += direct[1] - Ewd[1] - (w[2] * Ew[0] - w[0] * Ew[2])
            a2 += direct[2] - Ewd[2] - (w[0] * Ew[1] - w[1] * Ew[0])
        elif 11 <= j < n_fixed:
            jm = j - 11
            for c in range(3):
                s_ = 0.0
                for i in range(10):
                    s_ += C[c, 10 + i] * B3[i, jm]
                direct[c] = gm * s_
            a0 += direct[0]
            a1 += direct[1]
            a2 += direct[2]
        dZ[0, j] = o0 - (w[1] * p2 - w[2] * p1)
        dZ[1, j] = o1 - (w[2] * p0 - w[0] * p2)
        dZ[2, j] = o2 - (w[0] * p1 - w[1] * p0)
        dZ[3, j] = Iinv[0, 0] * a0 + Iinv[0, 1] * a1 + Iinv[0, 2] * a2
        dZ[4, j] = Iinv[1, 0] * a0 + Iinv[1, 1] * a1 + Iinv[1, 2] * a2
        dZ[5, j] = Iinv[2, 0] * a0 + Iinv[2, 1] * a1 + Iinv[2, 2] * a2


@jit
def propagate_attitude(node_t, node_r, node_dr, obs_node, q0, w0, Z0, Ihat, That, degree, B3,
                       n_m, gm, sens, node_H):
    """RK4 of the attitude (and its sensitivities) through the nodes of a fixed-step grid.

    Parameters
    ----------
    node_t : ndarray (2 s + 1,)
        Node times (s): step starts at even indices, step midpoints at odd ones.
    node_r : ndarray (2 s + 1, 3)
        Orbit ``r_N`` at the nodes (m, N).
    node_dr : ndarray (2 s + 1, 3, n_o)
        Orbit sensitivity columns at the nodes (m per unit parameter); ``n_o`` may be 0.
    obs_node : ndarray of int (n,)
        Even node index of each observation (increasing, first = 0).
    q0, w0 : ndarray (4,), (3,)
        Initial attitude and angular velocity at ``node_t[0]``.
    Z0 : ndarray (6, P)
        Initial sensitivities (``P = 11 + n_m + n_o``).
    Ihat : ndarray (3, 3)
        Normalised inertia tensor (``Ixx = 1``).
    That : ndarray (20,)
        Normalised inertia integrals (degree 2 from ``Ihat``, degree 3 in m or zeros).
    degree : int
        Torque degree (2, or 3 with the octupole).
    B3 : ndarray (10, n_m)
        Directions of the degree-3 parameters in the graded ten integrals.
    gm : float
        Earth's GM (m^3/s^2).
    sens : bool
        Propagate the sensitivities.
    node_H : ndarray (2 s + 1, 3, 3) or (0, 3, 3)
        External tidal tensors at the nodes (1/s^2, N; module docstring); none when empty.

    Returns
    -------
    q (n, 4), omega (n, 3), Z (n, 6, P)
        At the observations (``Z`` has P = 0 columns' worth of zeros when ``sens`` is False).
    """
    n = obs_node.shape[0]
    P = Z0.shape[1]
    Iinv = np.linalg.inv(Ihat)
    q_out = np.empty((n, 4))
    w_out = np.empty((n, 3))
    Z_out = np.zeros((n, 6, P if sens else 0))
    y = np.empty(7)
    y[0:4] = q0
    y[4:7] = w0
    Z = Z0.copy()
    k1 = np.empty(7)
    k2 = np.empty(7)
    k3 = np.empty(7)
    k4 = np.empty(7)
    K1 = np.zeros((6, P))
    K2 = np.zeros((6, P))
    K3 = np.zeros((6, P))
    K4 = np.zeros((6, P))
    k = 0
    n_nodes = node_t.shape[0]
    ext = node_H.shape[0] > 0
    H0 = np.zeros((3, 3))
    for s in range(0, n_nodes, 2):
        if k < n and obs_node[k] == s:
            q_out[k] = y[0:4]
            w_out[k] = y[4:7]
            if sens:
                Z_out[k] = Z
            k += 1
        if s + 2 >= n_nodes:
            break
        h = node_t[s + 2] - node_t[s]
        H_a = node_H[s] if ext else H0
        H_m = node_H[s + 1] if ext else H0
        H_e = node_H[s + 2] if ext else H0
        _rhs(y, Z, node_r[s], node_dr[s], H_a, ext, Ihat, Iinv, That, degree, B3, n_m, gm, sens,
             k1, K1)
        _rhs(y + 0.5 * h * k1, Z + 0.5 * h * K1, node_r[s + 1], node_dr[s + 1], H_m, ext, Ihat,
             Iinv, That, degree, B3, n_m, gm, sens, k2, K2)
        _rhs(y + 0.5 * h * k2, Z + 0.5 * h * K2, node_r[s + 1], node_dr[s + 1], H_m, ext, Ihat,
             Iinv, That, degree, B3, n_m, gm, sens, k3, K3)
        _rhs(y + h * k3, Z + h * K3, node_r[s + 2], node_dr[s + 2], H_e, ext, Ihat, Iinv, That,
             degree, B3, n_m, gm, sens, k4, K4)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        nq = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2] + y[3] * y[3])
        for i in range(4):
            y[i] /= nq
        if sens:
            Z = Z + (h / 6.0) * (K1 + 2.0 * K2 + 2.0 * K3 + K4)
    return q_out, w_out, Z_out


@jit
def torque_design(r_b, degree):
    """Per-sample torque columns for many samples: ``C`` (n, 3, 20) (per unit GM)."""
    n = r_b.shape[0]
    out = np.empty((n, 3, N_T))
    for k in range(n):
        C, _ = torque_columns(r_b[k], degree, False)
        out[k] = C
    return out


@jit
def torque_and_gradient(r_b, That, degree, gm):
    """Torque (n, 3) and its gradient in r_B (n, 3, 3) for many samples, ``That`` (20,)."""
    n = r_b.shape[0]
    tau = np.empty((n, 3))
    g = np.zeros((n, 3, 3))
    for k in range(n):
        C, dC = torque_columns(r_b[k], degree, True)
        tau[k] = gm * (C @ That)
        for p in range(4, N_T):
            if That[p] != 0.0:
                g[k] += gm * That[p] * dC[:, :, p]
    return tau, g


@jit
def torque_gradient_columns(r_b, degree, gm):
    """Per-integral torque gradients ``GM dC[c, i, p]`` for many samples: (n, 20, 3, 3)."""
    n = r_b.shape[0]
    out = np.zeros((n, N_T, 3, 3))
    for k in range(n):
        _, dC = torque_columns(r_b[k], degree, True)
        for p in range(4, N_T):
            for c in range(3):
                for i in range(3):
                    out[k, p, c, i] = gm * dC[c, i, p]
    return out
