"""Noise kernels of the closed-form Euler fit (:mod:`flybyinv.invert.inertia.linear`).

Per-sample 3×3 algebra of the weighted least-squares solve of the Euler residual, looped over
the samples in compiled code instead of stacked numpy products (each of which allocated an
(n, 3, 3) or (n, 3, P) temporary). Notation as the estimator (design.md conventions, tensor
normalised to ``Ixx = 1``):

* ``e_k = A_k p`` the residual of equation k (rad/s^2), ``C_k`` its 3×3 noise covariance,
  ``L_k`` the Cholesky factor (``C_k = L_k L_k^T``), ``W_k = C_k^-1``;
* the noise maps of sample k: ``Gam_k = d(omega × Ihat omega)/d omega`` (1/s),
  ``Matt_k = d tau / d(attitude error)`` and ``Mr_k = d tau / d r_o`` (rad/s^2 per rad and per m);
* ``G_k = W_k B_k H^-1`` (3, n_x): ``x = x_true - sum_k G_k^T de_k``.

Every kernel takes and returns plain float64 arrays; ``idx`` (int64) maps equation k to its
sample.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit
from .attitude_batch import torque_columns

RATIO_COMPONENTS = np.array([[1, 1], [2, 2], [0, 1], [0, 2], [1, 2]], dtype=np.int64)
"""Tensor entries ``(a, b)`` of the five ratios ``[Iyy, Izz, Ixy, Ixz, Iyz]`` (``Ixx = 1``)."""


@jit
def maccullagh_torque_gradient(r_b, Ihat, gm):
    """Degree-2 (MacCullagh) torque and its gradient in ``r_B`` for many samples.

    ``tau = 3 GM / |r|^5 (r × Ihat r)`` and ``d tau / d r = 3 GM / |r|^5 ([r]× Ihat
    - [Ihat r]×) - 5 tau r^T / |r|^2`` (design.md; the normalised tensor: torque per ``Ixx``).

    Parameters
    ----------
    r_b : ndarray (n, 3)
        Earth -> centre-of-mass vector in B (m).
    Ihat : ndarray (3, 3)
        Normalised inertia tensor (``Ixx = 1``).
    gm : float
        Earth's GM (m^3/s^2).

    Returns
    -------
    tau : ndarray (n, 3)
        rad/s^2.
    grad : ndarray (n, 3, 3)
        rad/s^2 per m.
    """
    n = r_b.shape[0]
    tau = np.empty((n, 3))
    grad = np.empty((n, 3, 3))
    Ir = np.empty(3)
    t = np.empty(3)
    for k in range(n):
        r0, r1, r2 = r_b[k, 0], r_b[k, 1], r_b[k, 2]
        rn2 = r0 * r0 + r1 * r1 + r2 * r2
        kk = 3.0 * gm / (rn2 * rn2 * math.sqrt(rn2))
        for i in range(3):
            Ir[i] = Ihat[i, 0] * r0 + Ihat[i, 1] * r1 + Ihat[i, 2] * r2
        t[0] = kk * (r1 * Ir[2] - r2 * Ir[1])
        t[1] = kk * (r2 * Ir[0] - r0 * Ir[2])
        t[2] = kk * (r0 * Ir[1] - r1 * Ir[0])
        tau[k, 0], tau[k, 1], tau[k, 2] = t[0], t[1], t[2]
        # [r]x Ihat - [Ihat r]x, row by row
        for j in range(3):
            grad[k, 0, j] = kk * (r1 * Ihat[2, j] - r2 * Ihat[1, j])
            grad[k, 1, j] = kk * (r2 * Ihat[0, j] - r0 * Ihat[2, j])
            grad[k, 2, j] = kk * (r0 * Ihat[1, j] - r1 * Ihat[0, j])
        grad[k, 0, 1] += kk * Ir[2]
        grad[k, 0, 2] -= kk * Ir[1]
        grad[k, 1, 0] -= kk * Ir[2]
        grad[k, 1, 2] += kk * Ir[0]
        grad[k, 2, 0] += kk * Ir[1]
        grad[k, 2, 1] -= kk * Ir[0]
        c = 5.0 / rn2
        for i in range(3):
            grad[k, i, 0] -= c * t[i] * r0
            grad[k, i, 1] -= c * t[i] * r1
            grad[k, i, 2] -= c * t[i] * r2
    return tau, grad


@jit
def matmul3(A, B):
    """``A_k B_k`` (n, 3, 3) of (n, 3, 3) stacks; numpy's stacked ``A @ B`` runs one small
    product per sample (~1 ms at n = 8001 against ~0.1 ms here; the sums differ by rounding)."""
    n = A.shape[0]
    C = np.empty((n, 3, 3))
    for k in range(n):
        for i in range(3):
            a0, a1, a2 = A[k, i, 0], A[k, i, 1], A[k, i, 2]
            for j in range(3):
                C[k, i, j] = a0 * B[k, 0, j] + a1 * B[k, 1, j] + a2 * B[k, 2, j]
    return C


@jit
def congruence3(M, var):
    """``M_k diag(var_k) M_k^T`` (n, 3, 3) for (n, 3, 3) maps and (n, 3) variances (symmetric
    by construction)."""
    n = M.shape[0]
    C = np.zeros((n, 3, 3))
    for k in range(n):
        _add_congruence(C[k], M[k], var[k])
    return C


@jit
def _add_congruence(out, M, var):
    """``out += M diag(var) M^T`` (3×3)."""
    for i in range(3):
        for j in range(i, 3):
            acc = M[i, 0] * var[0] * M[j, 0] + M[i, 1] * var[1] * M[j, 1] \
                + M[i, 2] * var[2] * M[j, 2]
            out[i, j] += acc
            if j != i:
                out[j, i] += acc


@jit
def residual_noise_base(Gam, var_w, Matt, var_a, Mr, var_r, var_2):
    """The part of every residual covariance that does not depend on the stencil step (n, 3, 3):
    ``Gam diag(var_w) Gam^T + Matt diag(var_a) Matt^T + Mr diag(var_r) Mr^T + var_2 E``
    (angular velocity in the gyroscopic term, attitude and position in the torque, the
    second-order attitude term ``var_2`` (n,) on the diagonal)."""
    n = Gam.shape[0]
    out = np.zeros((n, 3, 3))
    for k in range(n):
        _add_congruence(out[k], Gam[k], var_w[k])
        _add_congruence(out[k], Matt[k], var_a[k])
        _add_congruence(out[k], Mr[k], var_r[k])
        for i in range(3):
            out[k, i, i] += var_2[k]
    return out


@jit
def residual_cholesky(Ihat, S_st, base, idx):
    """Cholesky factors ``L`` (m, 3, 3) of the residual covariances
    ``C_k = Ihat diag(S_st_k) Ihat^T + base[idx_k]`` (``S_st`` (m, 3): the stencil's omega_dot
    variance), each with a relative jitter ``1e-12 tr C + 1e-300`` on the diagonal (keeps a
    rank-deficient covariance invertible). ``ok`` is False when a pivot is not positive."""
    m = idx.shape[0]
    L = np.zeros((m, 3, 3))
    C = np.empty((3, 3))
    ok = True
    for k in range(m):
        b = base[idx[k]]
        for i in range(3):
            for j in range(3):
                C[i, j] = (Ihat[i, 0] * S_st[k, 0] * Ihat[j, 0] + Ihat[i, 1] * S_st[k, 1]
                           * Ihat[j, 1] + Ihat[i, 2] * S_st[k, 2] * Ihat[j, 2]) + b[i, j]
        jitter = 1e-12 * (C[0, 0] + C[1, 1] + C[2, 2]) + 1e-300
        for i in range(3):
            C[i, i] += jitter
        d0 = C[0, 0]
        if not d0 > 0.0:
            ok = False
            continue
        l00 = math.sqrt(d0)
        l10 = C[1, 0] / l00
        l20 = C[2, 0] / l00
        d1 = C[1, 1] - l10 * l10
        if not d1 > 0.0:
            ok = False
            continue
        l11 = math.sqrt(d1)
        l21 = (C[2, 1] - l20 * l10) / l11
        d2 = C[2, 2] - l20 * l20 - l21 * l21
        if not d2 > 0.0:
            ok = False
            continue
        L[k, 0, 0], L[k, 1, 0], L[k, 2, 0] = l00, l10, l20
        L[k, 1, 1], L[k, 2, 1], L[k, 2, 2] = l11, l21, math.sqrt(d2)
    return L, ok


@jit
def whiten_rows(L, A):
    """``L_k^-1 A_k`` (m, 3, P) for lower-triangular ``L`` (m, 3, 3) (forward substitution)."""
    m, P = A.shape[0], A.shape[2]
    X = np.empty((m, 3, P))
    for k in range(m):
        l00, l10, l11 = L[k, 0, 0], L[k, 1, 0], L[k, 1, 1]
        l20, l21, l22 = L[k, 2, 0], L[k, 2, 1], L[k, 2, 2]
        for p in range(P):
            x0 = A[k, 0, p] / l00
            x1 = (A[k, 1, p] - l10 * x0) / l11
            X[k, 0, p] = x0
            X[k, 1, p] = x1
            X[k, 2, p] = (A[k, 2, p] - l20 * x0 - l21 * x1) / l22
    return X


@jit
def unwhiten_rows(L, B):
    """``L_k^-T B_k`` (m, 3, P) for lower-triangular ``L`` (back substitution on L^T)."""
    m, P = B.shape[0], B.shape[2]
    X = np.empty((m, 3, P))
    for k in range(m):
        l00, l10, l11 = L[k, 0, 0], L[k, 1, 0], L[k, 1, 1]
        l20, l21, l22 = L[k, 2, 0], L[k, 2, 1], L[k, 2, 2]
        for p in range(P):
            x2 = B[k, 2, p] / l22
            x1 = (B[k, 1, p] - l21 * x2) / l11
            X[k, 2, p] = x2
            X[k, 1, p] = x1
            X[k, 0, p] = (B[k, 0, p] - l10 * x1 - l20 * x2) / l00
    return X


@jit
def _inverse_from_cholesky(L, W):
    """``W = (L L^T)^-1 = L^-T L^-1`` (3×3)."""
    i00 = 1.0 / L[0, 0]
    i11 = 1.0 / L[1, 1]
    i22 = 1.0 / L[2, 2]
    i10 = -L[1, 0] * i00 * i11
    i21 = -L[2, 1] * i11 * i22
    i20 = -(L[2, 0] * i00 + L[2, 1] * i10) * i22
    # Linv = [[i00, 0, 0], [i10, i11, 0], [i20, i21, i22]]; W = Linv^T Linv
    W[0, 0] = i00 * i00 + i10 * i10 + i20 * i20
    W[0, 1] = W[1, 0] = i10 * i11 + i20 * i21
    W[0, 2] = W[2, 0] = i20 * i22
    W[1, 1] = i11 * i11 + i21 * i21
    W[1, 2] = W[2, 1] = i21 * i22
    W[2, 2] = i22 * i22


@jit
def _minus_cross_matrix(v, out):
    """``out = -[v]x`` (3×3)."""
    out[0, 0] = out[1, 1] = out[2, 2] = 0.0
    out[0, 1], out[0, 2] = v[2], -v[1]
    out[1, 0], out[1, 2] = -v[2], v[0]
    out[2, 0], out[2, 1] = v[1], -v[0]


@jit
def _add_cross_column(out, col, unit, w0, w1, w2):
    """``out[:, col] += w × e_unit``."""
    if unit == 0:
        out[1, col] += w2
        out[2, col] -= w1
    elif unit == 1:
        out[0, col] -= w2
        out[2, col] += w0
    else:
        out[0, col] += w1
        out[1, col] -= w0


@jit
def eiv_gradient(L, Ihat, omega, S_st, var_w, Gt, Gcols, Srb, idx):
    """``g = sum_k E[dB_k^T W_k de_k]`` (n_x,) of the leading errors-in-variables bias
    ``b = -H^-1 g`` (:func:`flybyinv.invert.inertia.linear_errors.eiv_bias`, whose docstring
    has the three terms).

    Parameters
    ----------
    L : ndarray (m, 3, 3)
        Cholesky factors of the residual covariances (``W_k = (L_k L_k^T)^-1``).
    Ihat : ndarray (3, 3)
        Normalised tensor of the weights.
    omega, var_w : ndarray (n, 3)
        Angular velocity (rad/s, B) and its variance per component, every sample.
    S_st : ndarray (m, 3)
        Variance of the stencil's omega_dot per equation.
    Gt : ndarray (n, 3, 3)
        ``d tau / d r_B`` per sample.
    Gcols : ndarray (n, n_x, 3, 3)
        ``d(torque column j) / d r_B`` per sample and unknown.
    Srb : ndarray (n, 3, 3)
        Covariance of ``r_B`` per sample (attitude and position noise).
    idx : ndarray (m,) int64
        Sample of each equation.
    """
    m = idx.shape[0]
    n_x = Gcols.shape[1]
    g = np.zeros(n_x)
    M1 = np.zeros((3, 3))
    W = np.empty((3, 3))
    WI = np.empty((3, 3))
    Gam = np.empty((3, 3))
    WGS = np.empty((3, 3))
    WG = np.empty((3, 3))
    T = np.empty((3, 3))
    Iw = np.empty(3)
    ew = np.empty(3)
    for k in range(m):
        s = idx[k]
        _inverse_from_cholesky(L[k], W)
        w0, w1, w2 = omega[s, 0], omega[s, 1], omega[s, 2]
        # M1 += W Ihat diag(S_st)
        for i in range(3):
            for j in range(3):
                WI[i, j] = W[i, 0] * Ihat[0, j] + W[i, 1] * Ihat[1, j] + W[i, 2] * Ihat[2, j]
                M1[i, j] += WI[i, j] * S_st[k, j]
        # gyroscopic Jacobian -[Ihat w]x + [w]x Ihat, then W Gam diag(var_w)
        for i in range(3):
            Iw[i] = Ihat[i, 0] * w0 + Ihat[i, 1] * w1 + Ihat[i, 2] * w2
        for j in range(3):
            Gam[0, j] = w1 * Ihat[2, j] - w2 * Ihat[1, j]
            Gam[1, j] = w2 * Ihat[0, j] - w0 * Ihat[2, j]
            Gam[2, j] = w0 * Ihat[1, j] - w1 * Ihat[0, j]
        Gam[0, 1] += Iw[2]
        Gam[0, 2] -= Iw[1]
        Gam[1, 0] -= Iw[2]
        Gam[1, 2] += Iw[0]
        Gam[2, 0] += Iw[1]
        Gam[2, 1] -= Iw[0]
        for i in range(3):
            for j in range(3):
                WGS[i, j] = (W[i, 0] * Gam[0, j] + W[i, 1] * Gam[1, j] + W[i, 2] * Gam[2, j]) \
                    * var_w[s, j]
        # ratio j = tensor entry (a, b): Gj = -[E_j w]x + [w]x E_j
        for jr in range(5):
            a = RATIO_COMPONENTS[jr, 0]
            b = RATIO_COMPONENTS[jr, 1]
            ew[0] = ew[1] = ew[2] = 0.0
            ew[a] += omega[s, b]
            if a != b:
                ew[b] += omega[s, a]
            _minus_cross_matrix(ew, Gam)
            _add_cross_column(Gam, b, a, w0, w1, w2)  # [w]x E_j: column b gets w x e_a,
            if a != b:                                # column a gets w x e_b
                _add_cross_column(Gam, a, b, w0, w1, w2)
            acc = 0.0
            for i in range(3):
                for j in range(3):
                    acc += Gam[i, j] * WGS[i, j]
            g[jr] += acc
        # torque columns: tr(G_tau,j^T W G_tau S_rB)
        for i in range(3):
            for j in range(3):
                WG[i, j] = W[i, 0] * Gt[s, 0, j] + W[i, 1] * Gt[s, 1, j] + W[i, 2] * Gt[s, 2, j]
        for i in range(3):
            for j in range(3):
                T[i, j] = WG[i, 0] * Srb[s, 0, j] + WG[i, 1] * Srb[s, 1, j] \
                    + WG[i, 2] * Srb[s, 2, j]
        for x in range(n_x):
            acc = 0.0
            for i in range(3):
                for j in range(3):
                    acc += Gcols[s, x, i, j] * T[i, j]
            g[x] += acc
    for jr in range(5):
        a = RATIO_COMPONENTS[jr, 0]
        b = RATIO_COMPONENTS[jr, 1]
        g[jr] += M1[b, a] if a == b else M1[b, a] + M1[a, b]
    return g


@jit
def sandwich_maps(G, Ihat, Gam, Matt, Mr, idx, offs, cw, k, h, n):
    """Maps of the noise variables onto the solution (the sandwich covariance's ``Y``).

    Returns ``Y_w`` (n, 3, n_x): ``d x / d omega_s`` of every omega sample (through the stencil
    with step ``k h``, weights ``cw`` at offsets ``offs`` (positive half), and the gyroscopic
    term), ``Y_a`` and ``Y_r`` (m, 3, n_x): ``d x / d(attitude error)`` and ``d x / d r_o`` of
    each equation's sample (through the torque)."""
    m, n_x = G.shape[0], G.shape[2]
    Y_w = np.zeros((n, 3, n_x))
    Y_a = np.empty((m, 3, n_x))
    Y_r = np.empty((m, 3, n_x))
    GI = np.empty((3, n_x))
    for e in range(m):
        s = idx[e]
        for i in range(3):
            for x in range(n_x):
                GI[i, x] = Ihat[0, i] * G[e, 0, x] + Ihat[1, i] * G[e, 1, x] \
                    + Ihat[2, i] * G[e, 2, x]
        for jj in range(offs.shape[0]):
            a = cw[jj] / (k * h)
            d = offs[jj] * k
            for i in range(3):
                for x in range(n_x):
                    Y_w[s + d, i, x] += a * GI[i, x]
                    Y_w[s - d, i, x] -= a * GI[i, x]
        for i in range(3):
            for x in range(n_x):
                Y_w[s, i, x] += Gam[s, 0, i] * G[e, 0, x] + Gam[s, 1, i] * G[e, 1, x] \
                    + Gam[s, 2, i] * G[e, 2, x]
                Y_a[e, i, x] = Matt[s, 0, i] * G[e, 0, x] + Matt[s, 1, i] * G[e, 1, x] \
                    + Matt[s, 2, i] * G[e, 2, x]
                Y_r[e, i, x] = Mr[s, 0, i] * G[e, 0, x] + Mr[s, 1, i] * G[e, 1, x] \
                    + Mr[s, 2, i] * G[e, 2, x]
    return Y_w, Y_a, Y_r


@jit
def torque_gradient_of_columns(r_b, T2_cols, B3, degree, gm):
    """``d(torque column j) / d r_B`` (n, n_x, 3, 3) of the unknowns of the closed form: the
    five ratios (``T2_cols`` (6, 5): the degree-2 integrals per unit ratio) and, at degree 3,
    the moment coordinates (``B3`` (10, n_m), m)."""
    n = r_b.shape[0]
    n_m = B3.shape[1] if degree == 3 else 0
    out = np.zeros((n, 5 + n_m, 3, 3))
    for k in range(n):
        _, dC = torque_columns(r_b[k], degree, True)
        for c in range(3):
            for i in range(3):
                for j in range(5):
                    acc = 0.0
                    for p in range(6):
                        acc += T2_cols[p, j] * dC[c, i, 4 + p]
                    out[k, j, c, i] = gm * acc
                for j in range(n_m):
                    acc = 0.0
                    for p in range(10):
                        acc += B3[p, j] * dC[c, i, 10 + p]
                    out[k, 5 + j, c, i] = gm * acc
    return out
