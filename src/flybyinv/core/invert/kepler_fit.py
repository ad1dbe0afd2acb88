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
