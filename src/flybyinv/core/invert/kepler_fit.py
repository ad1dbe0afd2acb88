"""Centre-of-mass Kepler-fit kernels (paper Sec. 2.4.2, Eqs. 13–16).

For a trial offset ``rho`` (m, in B) of the centre of mass from the reference point::

    r_c_obs(t_k) = r_o(t_k) + R_k rho                    (Eq. 13)
    v_c_obs(t_k) = v_o(t_k) + R_k (omega_k × rho)        (Eq. 14)
    r_pre(t_k)   = Kepler(r_c_obs(t_0), v_c_obs(t_0), t_k - t_0)   (Eq. 15, analytic)
    J(rho)       = sum_k |r_pre(t_k) - r_c_obs(t_k)|^2   (Eq. 16)

``R_k`` rotates B into N. The Kepler solution is the universal-variable one of
:mod:`flybyinv.core.kepler` (same Kepler equation, Lagrange f and g), made fast for a swarm:

* the universal anomaly ``chi_k`` of each particle starts from ``chi_ref_k + grad_k · rho``,
  the anomaly of ``rho = 0`` plus its gradient in ``rho`` (both computed once), so Newton needs
  one step to reach ``|delta chi| <= 1e-9 |chi|`` (after which the error is O(delta^2), below
  rounding) instead of ~5 from a cold start;
* C(z), S(z) come from one routine sharing the square root and trigonometric call, with the
  Taylor series (10 terms, truncation < 1e-21) for ``|z| < 1``;
* only the position (Lagrange f, g) is formed;
* particles run in parallel (``prange``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, prange

_INV_FACT = np.array([1.0 / math.factorial(k) for k in range(26)])


@jit
def stumpff_cs(z):
    """Stumpff functions ``(C(z), S(z))`` in one call (series for |z| < 1)."""
    if abs(z) < 1.0:
        # C = sum (-z)^k / (2k+2)!, S = sum (-z)^k / (2k+3)!, k = 0..10 (Horner)
        c = _INV_FACT[22]
        s = _INV_FACT[23]
        for k in range(9, -1, -1):
            c = _INV_FACT[2 * k + 2] - z * c
            s = _INV_FACT[2 * k + 3] - z * s
        return c, s
    if z > 0.0:
        r = math.sqrt(z)
        return (1.0 - math.cos(r)) / z, (r - math.sin(r)) / (r * z)
    r = math.sqrt(-z)
    return (math.cosh(r) - 1.0) / (-z), (math.sinh(r) - r) / (-r * z)


@jit
def solve_universal_anomaly(r0n, sigma0, alpha, sqmu, dt, chi):
    """Newton solution of the universal Kepler equation from the guess ``chi``.

    ``sqrt(mu) dt = sigma0 chi^2 C + (1 - alpha r0) chi^3 S + r0 chi`` with ``sigma0 = r0·v0 /
    sqrt(mu)``, ``alpha = 1/a``. Stops once a step is below 1e-9 relative (quadratic convergence
    leaves an error of order 1e-18). Returns ``(chi, z, C, S, |r|)`` at the solution.
    """
    for _ in range(60):
        chi2 = chi * chi
        z = alpha * chi2
        C, S = stumpff_cs(z)
        F = sigma0 * chi2 * C + (1.0 - alpha * r0n) * chi2 * chi * S + r0n * chi - sqmu * dt
        rr = chi2 * C + sigma0 * chi * (1.0 - z * S) + r0n * (1.0 - z * C)
        delta = F / rr
        chi -= delta
        if abs(delta) <= 1e-9 * max(1.0, abs(chi)):
            break
    chi2 = chi * chi
    z = alpha * chi2
    C, S = stumpff_cs(z)
    rr = chi2 * C + sigma0 * chi * (1.0 - z * S) + r0n * (1.0 - z * C)
    return chi, z, C, S, rr


@jit
def orbit_scalars(r0, v0, gm):
    """``(|r0|, sqrt(GM), sigma0 = r0.v0/sqrt(GM), alpha = 1/a)`` of a two-body state."""
    r0n = math.sqrt(r0[0] ** 2 + r0[1] ** 2 + r0[2] ** 2)
    sqmu = math.sqrt(gm)
    sigma0 = (r0[0] * v0[0] + r0[1] * v0[1] + r0[2] * v0[2]) / sqmu
    alpha = 2.0 / r0n - (v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2) / gm
    return r0n, sqmu, sigma0, alpha


@jit
def universal_anomalies(r0, v0, dt, gm):
    """Universal anomalies ``chi_k`` (sqrt(m)) at the offsets ``dt`` (n,) s, increasing from 0,
    each Newton solve warm-started from the previous one (``dchi/dt = sqrt(mu)/|r|``)."""
    r0n, sqmu, sigma0, alpha = orbit_scalars(r0, v0, gm)
    n = dt.shape[0]
    chi_out = np.empty(n)
    chi, rr, t_prev = 0.0, r0n, 0.0
    for k in range(n):
        guess = chi + sqmu * (dt[k] - t_prev) / rr
        chi, _z, _C, _S, rr = solve_universal_anomaly(r0n, sigma0, alpha, sqmu, dt[k], guess)
        chi_out[k] = chi
        t_prev = dt[k]
    return chi_out


@jit
def _initial_state(rho, r_o0, v_o0, R0, w0):
    """Eqs. 13–14 at the first sample: the trial centre-of-mass state in N."""
    wr0 = w0[1] * rho[2] - w0[2] * rho[1]
    wr1 = w0[2] * rho[0] - w0[0] * rho[2]
    wr2 = w0[0] * rho[1] - w0[1] * rho[0]
    r0 = np.empty(3)
    v0 = np.empty(3)
    for i in range(3):
        r0[i] = r_o0[i] + R0[i, 0] * rho[0] + R0[i, 1] * rho[1] + R0[i, 2] * rho[2]
        v0[i] = v_o0[i] + R0[i, 0] * wr0 + R0[i, 1] * wr1 + R0[i, 2] * wr2
    return r0, v0


@jit
def _residual_sum(rho, dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm, out):
    """J(rho) of Eq. 16; fills ``out`` (n, 3) with the residuals when it has n rows."""
    r0, v0 = _initial_state(rho, r_o[0], v_o[0], Rm[0], omega[0])
    r0n, sqmu, sigma0, alpha = orbit_scalars(r0, v0, gm)
    keep = out.shape[0] == dt.shape[0]
    total = 0.0
    for k in range(dt.shape[0]):
        guess = chi_ref[k] + chi_grad[k, 0] * rho[0] + chi_grad[k, 1] * rho[1] \
            + chi_grad[k, 2] * rho[2]
        chi, z, C, S, _rr = solve_universal_anomaly(r0n, sigma0, alpha, sqmu, dt[k], guess)
        chi2 = chi * chi
        f = 1.0 - chi2 * C / r0n
        g = (r0n * chi * (1.0 - z * S) + sigma0 * chi2 * C) / sqmu
        R = Rm[k]
        for i in range(3):
            r_obs = r_o[k, i] + R[i, 0] * rho[0] + R[i, 1] * rho[1] + R[i, 2] * rho[2]
            e = f * r0[i] + g * v0[i] - r_obs
            total += e * e
            if keep:
                out[k, i] = e
    return total


@jit(parallel=True)
def kepler_fit_cost(X, dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm):
    """Eq. 16 for every particle.

    Parameters
    ----------
    X : ndarray, shape (m, 3)
        Trial centre-of-mass offsets ``rho`` in B (m).
    dt : ndarray, shape (n,)
        ``t_k - t_0`` (s), ``dt[0] = 0``.
    r_o, v_o : ndarray, shape (n, 3)
        Observed reference-point position (m) and velocity (m/s) in N.
    Rm : ndarray, shape (n, 3, 3)
        Attitude matrices, B -> N.
    omega : ndarray, shape (n, 3)
        Angular velocity in B (rad/s).
    chi_ref, chi_grad : ndarray, shapes (n,) and (n, 3)
        Universal anomalies of ``rho = 0`` and their gradient in ``rho`` (Newton guesses only:
        they change the work, not the converged answer).
    gm : float
        Earth's GM (m^3/s^2).

    Returns
    -------
    ndarray, shape (m,)
        ``J`` (m^2).
    """
    m = X.shape[0]
    J = np.empty(m)
    for p in prange(m):
        J[p] = _residual_sum(X[p], dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm,
                             np.empty((0, 3)))
    return J


@jit
def kepler_fit_residuals(rho, dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm):
    """Residuals ``r_pre(t_k) - r_c_obs(t_k)`` (n, 3), m, in N, for one offset ``rho``."""
    out = np.empty((dt.shape[0], 3))
    _residual_sum(rho, dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm, out)
    return out


@jit
def kepler_fit_residual_matrix(P, dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm):
    """Residuals of every offset of ``P`` (m, 3) at once: ``out[j]`` is
    :func:`kepler_fit_residuals` of ``P[j]`` raveled, shape (m, 3n) (one call, no per-offset
    allocation; the surrogate's 64 interpolation nodes)."""
    n = dt.shape[0]
    out = np.empty((P.shape[0], 3 * n))
    for j in range(P.shape[0]):
        _residual_sum(P[j], dt, r_o, v_o, Rm, omega, chi_ref, chi_grad, gm,
                      out[j].reshape((n, 3)))
    return out


@jit
def chebyshev_cubic_cost(X, centre, half, M):
    """``J = |M T(s)|^2`` for every row of ``X`` (m, 3): ``s = (x - centre) / half``, ``T(s)``
    the 64 tensor-product Chebyshev polynomials ``T_a(s_1) T_b(s_2) T_c(s_3)`` (a, b, c <= 3,
    index ``16 a + 4 b + c``), ``M`` (64, 64) upper triangular (row ``r`` sums columns ``k >= r``: the zeros below the diagonal are
    skipped, which changes no bit). The surrogate of Eq. 16
    (:class:`flybyinv.invert.offset.kepler_fit.PolynomialKeplerFit`): ``T_k`` by the
    recurrence ``T_{k+1} = T_k (2 s) - T_{k-1}`` (as ``numpy.polynomial.chebyshev.chebvander``),
    the product ``(T_a T_b) T_c`` (as ``einsum``); the matrix product is summed in index order,
    not BLAS's blocked order, so the value differs from the numpy form by rounding only."""
    m = X.shape[0]
    J = np.empty(m)
    V = np.empty((3, 4))
    T = np.empty(64)
    y = np.empty(64)
    for p in range(m):
        for i in range(3):
            s = (X[p, i] - centre[i]) / half[i]
            s2 = s + s
            V[i, 0] = 1.0
            V[i, 1] = s
            V[i, 2] = V[i, 1] * s2 - V[i, 0]
            V[i, 3] = V[i, 2] * s2 - V[i, 1]
        for a in range(4):
            for b in range(4):
                ab = V[0, a] * V[1, b]
                for c in range(4):
                    T[16 * a + 4 * b + c] = ab * V[2, c]
        # y_r = sum_{k >= r} M[r, k] T[k], k ascending for every r; the loop over r inside
        # (independent sums) vectorises without reassociating any sum
        y[:] = 0.0
        for k in range(64):
            tk = T[k]
            for r in range(min(k + 1, M.shape[0])):
                y[r] += M[r, k] * tk
        total = 0.0
        for r in range(min(64, M.shape[0])):
            total += y[r] * y[r]
        J[p] = total
    return J
