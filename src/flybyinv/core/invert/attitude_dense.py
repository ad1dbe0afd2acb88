"""RK4 of the attitude and its variational equations with steps longer than the sample
interval, and cubic Hermite dense output at the samples.

Same right-hand side as :func:`flybyinv.core.invert.attitude_batch.propagate_attitude` (Euler's
equation with the gravity-gradient torque, paper Eqs. 5-8, and the sensitivities ``Z``); the grid
is uniform in steps of ``h`` (s) and need not pass through the sample times. A sample at
``t = t_s + theta h`` inside step ``s`` (``0 <= theta <= 1``) gets the cubic Hermite interpolant
of the state and of its derivative at the two ends of the step::

    y(theta) = h00 y_s + h10 h f_s + h01 y_s+1 + h11 h f_s+1,
    h00 = 2 theta^3 - 3 theta^2 + 1, h10 = theta^3 - 2 theta^2 + theta,
    h01 = -2 theta^3 + 3 theta^2,    h11 = theta^3 - theta^2,

applied to the quaternion (then renormalised), to ``omega`` and to every sensitivity column
(their derivatives ``f`` are the right-hand sides at the nodes, so the derivative at a step's
end is the next step's first RK4 stage: no extra evaluations). The interpolant's error is
``h^4 / 384 max |y''''|``, the order of RK4's own local error; ``theta = 0`` and ``theta = 1``
return the node values exactly.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from .attitude_batch import _rhs


@jit
def propagate_attitude_dense(node_t, node_r, node_dr, obs_step, obs_theta, q0, w0, Z0, Ihat,
                             That, degree, B3, n_m, gm, sens, node_H):
    """RK4 through the nodes of a uniform grid; Hermite dense output at the samples.

    Parameters
    ----------
    node_t : ndarray (2 S + 1,)
        Node times (s): step starts at even indices, step midpoints at odd ones.
    node_r, node_dr, node_H
        Orbit ``r_N`` (m, N), its sensitivity columns and the external tidal tensors at the
        nodes, as :func:`~flybyinv.core.invert.attitude_batch.propagate_attitude`.
    obs_step : ndarray of int (n,)
        Step ``s`` (0 .. S - 1, non-decreasing) holding each sample.
    obs_theta : ndarray (n,)
        Position of each sample in its step, ``(t - node_t[2 s]) / h`` in [0, 1].
    q0, w0, Z0, Ihat, That, degree, B3, n_m, gm, sens
        As :func:`~flybyinv.core.invert.attitude_batch.propagate_attitude`.

    Returns
    -------
    q (n, 4), omega (n, 3), Z (n, 6, P)
        At the samples (module docstring).
    """
    n = obs_step.shape[0]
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
    k5 = np.empty(7)
    K1 = np.zeros((6, P))
    K2 = np.zeros((6, P))
    K3 = np.zeros((6, P))
    K4 = np.zeros((6, P))
    K5 = np.zeros((6, P))
    n_steps = (node_t.shape[0] - 1) // 2
    ext = node_H.shape[0] > 0
    H0 = np.zeros((3, 3))
    _rhs(y, Z, node_r[0], node_dr[0], node_H[0] if ext else H0, ext, Ihat, Iinv, That, degree,
         B3, n_m, gm, sens, k1, K1)
    k = 0
    for s in range(n_steps):
        i = 2 * s
        h = node_t[i + 2] - node_t[i]
        H_m = node_H[i + 1] if ext else H0
        H_e = node_H[i + 2] if ext else H0
        _rhs(y + 0.5 * h * k1, Z + 0.5 * h * K1, node_r[i + 1], node_dr[i + 1], H_m, ext, Ihat,
             Iinv, That, degree, B3, n_m, gm, sens, k2, K2)
        _rhs(y + 0.5 * h * k2, Z + 0.5 * h * K2, node_r[i + 1], node_dr[i + 1], H_m, ext, Ihat,
             Iinv, That, degree, B3, n_m, gm, sens, k3, K3)
        _rhs(y + h * k3, Z + h * K3, node_r[i + 2], node_dr[i + 2], H_e, ext, Ihat, Iinv, That,
             degree, B3, n_m, gm, sens, k4, K4)
        y1 = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        nq = math.sqrt(y1[0] * y1[0] + y1[1] * y1[1] + y1[2] * y1[2] + y1[3] * y1[3])
        for j in range(4):
            y1[j] /= nq
        if sens:
            Z1 = Z + (h / 6.0) * (K1 + 2.0 * K2 + 2.0 * K3 + K4)
        else:
            Z1 = Z
        # derivative at the step's end = the next step's first stage
        _rhs(y1, Z1, node_r[i + 2], node_dr[i + 2], H_e, ext, Ihat, Iinv, That, degree, B3,
             n_m, gm, sens, k5, K5)
        while k < n and obs_step[k] == s:
            th = obs_theta[k]
            if th == 0.0:
                q_out[k] = y[0:4]
                w_out[k] = y[4:7]
                if sens:
                    Z_out[k] = Z
            elif th == 1.0:
                q_out[k] = y1[0:4]
                w_out[k] = y1[4:7]
                if sens:
                    Z_out[k] = Z1
            else:
                t2 = th * th
                t3 = t2 * th
                a0 = 2.0 * t3 - 3.0 * t2 + 1.0
                b0 = h * (t3 - 2.0 * t2 + th)
                a1 = 3.0 * t2 - 2.0 * t3
                b1 = h * (t3 - t2)
                nq = 0.0
                for j in range(4):
                    v = a0 * y[j] + b0 * k1[j] + a1 * y1[j] + b1 * k5[j]
                    q_out[k, j] = v
                    nq += v * v
                nq = math.sqrt(nq)
                for j in range(4):
                    q_out[k, j] /= nq
                for j in range(3):
                    w_out[k, j] = a0 * y[4 + j] + b0 * k1[4 + j] + a1 * y1[4 + j] \
                        + b1 * k5[4 + j]
                if sens:
                    for r in range(6):
                        for c in range(P):
                            Z_out[k, r, c] = (a0 * Z[r, c] + b0 * K1[r, c] + a1 * Z1[r, c]
                                              + b1 * K5[r, c])
            k += 1
        y = y1
        Z = Z1
        k1[:] = k5
        K1[:, :] = K5
    while k < n:  # a single node (no step): every sample is at the start
        q_out[k] = y[0:4]
        w_out[k] = y[4:7]
        if sens:
            Z_out[k] = Z
        k += 1
    return q_out, w_out, Z_out
