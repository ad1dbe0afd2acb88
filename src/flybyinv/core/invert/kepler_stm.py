"""Fast Kepler arcs and state-transition matrices for the joint centre-of-mass fit (issue 4).

Same universal-variable solution as :mod:`flybyinv.core.kepler` (Lagrange f, g, fdot, gdot), with
the Newton solves warm-started: along the arc from the previous offset (``dchi/dt = sqrt(mu)/|r|``)
and, for the perturbed initial states of the finite-difference state-transition matrix, from the
nominal anomaly (one or two steps instead of ~5-10). The perturbed arcs run in parallel.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, prange
from .kepler_fit import orbit_scalars, solve_universal_anomaly


@jit
def _state(r0, v0, r0n, sqmu, sigma0, alpha, dt, guess, r_out, v_out):
    chi, z, C, S, _ = solve_universal_anomaly(r0n, sigma0, alpha, sqmu, dt, guess)
    chi2 = chi * chi
    f = 1.0 - chi2 * C / r0n
    g = (r0n * chi * (1.0 - z * S) + sigma0 * chi2 * C) / sqmu
    for i in range(3):
        r_out[i] = f * r0[i] + g * v0[i]
    rn = math.sqrt(r_out[0] ** 2 + r_out[1] ** 2 + r_out[2] ** 2)
    fdot = sqmu / (rn * r0n) * chi * (z * S - 1.0)
    gdot = 1.0 - chi2 * C / rn
    for i in range(3):
        v_out[i] = fdot * r0[i] + gdot * v0[i]
    return chi, rn


@jit
def kepler_arc(r0, v0, dt, gm):
    """States (n, 3), (n, 3) and universal anomalies (n,) at the increasing offsets ``dt``."""
    n = dt.shape[0]
    r = np.empty((n, 3))
    v = np.empty((n, 3))
    chi_out = np.empty(n)
    r0n, sqmu, sigma0, alpha = orbit_scalars(r0, v0, gm)
    chi, rr, t_prev = 0.0, r0n, 0.0
    for k in range(n):
        guess = chi + sqmu * (dt[k] - t_prev) / rr
        chi, rr = _state(r0, v0, r0n, sqmu, sigma0, alpha, dt[k], guess, r[k], v[k])
        chi_out[k] = chi
        t_prev = dt[k]
    return r, v, chi_out


@jit(parallel=True)
def kepler_perturbed(r0, v0, dt, gm, delta, chi_ref):
    """States of the arcs started at ``(r0, v0) + delta[j]`` (m, 6): arrays (m, n, 3) twice,
    each Newton solve warm-started from the nominal anomalies ``chi_ref`` (n,)."""
    m = delta.shape[0]
    n = dt.shape[0]
    r = np.empty((m, n, 3))
    v = np.empty((m, n, 3))
    for j in prange(m):
        rj = r0 + delta[j, 0:3]
        vj = v0 + delta[j, 3:6]
        r0n, sqmu, sigma0, alpha = orbit_scalars(rj, vj, gm)
        for k in range(n):
            _state(rj, vj, r0n, sqmu, sigma0, alpha, dt[k], chi_ref[k], r[j, k], v[j, k])
    return r, v
