"""Kepler-fit kernels (paper Eqs. 13-16) against the reference Kepler propagator."""

import math

import numpy as np
import pytest

from flybyinv.core.invert.kepler_fit import (
    kepler_fit_cost,
    kepler_fit_residuals,
    stumpff_cs,
    universal_anomalies,
)
from flybyinv.core.kepler import kepler_propagate, stumpff_c, stumpff_s
from flybyinv.core.rotation import quats_to_matrices

GM = 3.986004418e14


@pytest.mark.parametrize("z", [-50.0, -3.0, -0.999, -0.3, -1e-4, 0.0, 1e-4, 0.3, 0.999, 3.0, 50.0])
def test_stumpff_pair(z):
    C, S = stumpff_cs(z)
    if abs(z) < 1e-3:  # both use series here
        refC, refS = stumpff_c(z), stumpff_s(z)
    elif z > 0:
        s = math.sqrt(z)
        refC, refS = (1 - math.cos(s)) / z, (s - math.sin(s)) / s ** 3
    else:
        s = math.sqrt(-z)
        refC, refS = (math.cosh(s) - 1) / -z, (math.sinh(s) - s) / s ** 3
    # the closed forms lose ~eps/|z| to cancellation for small |z|: 1e-12 covers |z| >= 0.3
    # (our series branch is the more accurate one below |z| = 1)
    tol = 1e-15 if abs(z) < 1e-3 or abs(z) >= 1 else 1e-12
    assert C == pytest.approx(refC, rel=tol) and S == pytest.approx(refS, rel=tol)


def _perigee_pass(n=4000, h=10.0):
    rp = 3.8e7
    vp = math.sqrt(5.9e3 ** 2 + 2 * GM / rp)
    r0, v0 = kepler_propagate(np.array([rp, 0, 0.0]), np.array([0, vp, 0.0]),
                              np.array([-20000.0]), GM)
    return r0[0], v0[0], np.arange(n) * h


def test_zero_offset_residuals_match_kepler_propagate():
    r0, v0, dt = _perigee_pass()
    r, v = kepler_propagate(r0, v0, dt, GM)
    n = dt.size
    chi = universal_anomalies(r0, v0, dt, GM)
    res = kepler_fit_residuals(np.zeros(3), dt, r, v, np.tile(np.eye(3), (n, 1, 1)),
                               np.zeros((n, 3)), chi, np.zeros((n, 3)), GM)
    # two independent Newton paths, each converged to ~1e-15 in chi, through perigee:
    # observed 6e-14 relative; both agree with an 80-bit reference to ~1e-15 relative
    assert np.max(np.linalg.norm(res, axis=1) / np.linalg.norm(r, axis=1)) < 1e-12


def test_swarm_cost_equals_reference_eq16():
    rng = np.random.default_rng(0)
    r0, v0, dt = _perigee_pass(n=800, h=50.0)
    n = dt.size
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    Rm = quats_to_matrices(q)
    omega = rng.normal(size=(n, 3)) * 6e-5
    r_o, v_o = kepler_propagate(r0, v0, dt, GM)  # any data: J is a function of them
    chi = universal_anomalies(r_o[0], v_o[0], dt, GM)
    X = rng.uniform(-200, 200, size=(6, 3))
    J = kepler_fit_cost(X, dt, r_o, v_o, Rm, omega, chi, np.zeros((n, 3)), GM)
    for p in range(6):
        rho = X[p]
        rc0 = r_o[0] + Rm[0] @ rho
        vc0 = v_o[0] + Rm[0] @ np.cross(omega[0], rho)
        r_pre, _ = kepler_propagate(rc0, vc0, dt, GM)  # Eq. 15 from Eqs. 13-14 at t0
        ref = np.sum((r_pre - (r_o + np.einsum("kij,j->ki", Rm, rho))) ** 2)  # Eq. 16
        assert J[p] == pytest.approx(ref, rel=1e-9)  # J ~ (wobble 1e2 m)^2 n: rounding 1e-12
