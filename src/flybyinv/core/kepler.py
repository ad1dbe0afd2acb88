"""Analytic two-body (Kepler) propagation with universal variables.

Used as the reference for the point-mass validation (docs/design.md §13) and as the fast Kepler model of
the paper's centre-of-mass fit (Sec. 2.4.2, Eq. 15). Works for elliptic, parabolic and hyperbolic
orbits (the flyby is hyperbolic). Formulation: Bate, Mueller & White (1971) Ch. 4; the Lagrange
``g`` coefficient is written without the cancellation-prone ``dt - chi^3 S / sqrt(mu)`` form.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit


@jit
def stumpff_c(z):
    """Stumpff C(z) = (1 - cos sqrt z) / z, series near 0."""
    if z > 1e-3:
        s = math.sqrt(z)
        return (1.0 - math.cos(s)) / z
    if z < -1e-3:
        s = math.sqrt(-z)
        return (math.cosh(s) - 1.0) / (-z)
    # series: 1/2 - z/24 + z^2/720 - z^3/40320 + z^4/3628800
    return 0.5 - z * (1.0 / 24.0 - z * (1.0 / 720.0 - z * (1.0 / 40320.0 - z / 3628800.0)))


@jit
def stumpff_s(z):
    """Stumpff S(z) = (sqrt z - sin sqrt z) / sqrt(z)^3, series near 0."""
    if z > 1e-3:
        s = math.sqrt(z)
        return (s - math.sin(s)) / (s * s * s)
    if z < -1e-3:
        s = math.sqrt(-z)
        return (math.sinh(s) - s) / (s * s * s)
    return 1.0 / 6.0 - z * (1.0 / 120.0 - z * (1.0 / 5040.0 - z * (1.0 / 362880.0
                                                                     - z / 39916800.0)))


@jit
def kepler_state(r0, v0, dt, gm):
    """Two-body state after ``dt`` seconds from ``(r0, v0)`` (m, m/s, any inertial frame).

    Returns (r, v) as two arrays of shape (3,). Newton iteration on the universal anomaly chi
    to machine precision (relative 1e-15 on chi).
    """
    r0n = math.sqrt(r0[0] ** 2 + r0[1] ** 2 + r0[2] ** 2)
    v0sq = v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2
    sqmu = math.sqrt(gm)
    sigma0 = (r0[0] * v0[0] + r0[1] * v0[1] + r0[2] * v0[2]) / sqmu
    alpha = 2.0 / r0n - v0sq / gm  # 1/a; negative on a hyperbola
    # initial guess
    if alpha > 1e-12:
        chi = sqmu * dt * alpha
    else:
        chi = sqmu * abs(alpha) * dt if alpha < -1e-12 else sqmu * dt / r0n
        if alpha < -1e-12:
            a = 1.0 / alpha
            arg = -2.0 * gm * alpha * dt / (
                sigma0 * sqmu + math.copysign(1.0, dt) * math.sqrt(-gm * a) * (1.0 - r0n * alpha))
            if arg > 0.0:
                chi = math.copysign(1.0, dt) * math.sqrt(-a) * math.log(arg)
            else:
                chi = sqmu * dt / r0n
    for _ in range(100):
        z = alpha * chi * chi
        C = stumpff_c(z)
        S = stumpff_s(z)
        chi2 = chi * chi
        # Kepler's equation in universal form: sqrt(mu) dt = sigma0 chi^2 C + (1 - alpha r0) chi^3 S + r0 chi
        F = sigma0 * chi2 * C + (1.0 - alpha * r0n) * chi2 * chi * S + r0n * chi - sqmu * dt
        rr = chi2 * C + sigma0 * chi * (1.0 - z * S) + r0n * (1.0 - z * C)  # = |r| at chi
        delta = F / rr
        chi -= delta
        if abs(delta) <= 1e-15 * max(1.0, abs(chi)):
            break
    z = alpha * chi * chi
    C = stumpff_c(z)
    S = stumpff_s(z)
    chi2 = chi * chi
    f = 1.0 - chi2 * C / r0n
    g = (r0n * chi * (1.0 - z * S) + sigma0 * chi2 * C) / sqmu
    r = f * r0 + g * v0
    rn = math.sqrt(r[0] ** 2 + r[1] ** 2 + r[2] ** 2)
    fdot = sqmu / (rn * r0n) * chi * (z * S - 1.0)
    gdot = 1.0 - chi2 * C / rn
    v = fdot * r0 + gdot * v0
    return r, v


@jit
def kepler_propagate(r0, v0, dt, gm):
    """Two-body states at the offsets ``dt`` (n,) s from ``(r0, v0)``; returns r, v (n, 3)."""
    n = dt.shape[0]
    r = np.empty((n, 3))
    v = np.empty((n, 3))
    for k in range(n):
        rk, vk = kepler_state(r0, v0, dt[k], gm)
        r[k] = rk
        v[k] = vk
    return r, v
