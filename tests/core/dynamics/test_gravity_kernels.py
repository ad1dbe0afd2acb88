"""Gravity kernels against closed forms and against each other (docs/design.md §13 validation)."""

import math

import numpy as np
import pytest

from flybyinv import GM_EARTH
from flybyinv.core.dynamics.gravity import (
    force_torque_direct_sum,
    force_torque_direct_sum_numpy,
    force_torque_mass_moments,
    inverse_distance_taylor,
)
from flybyinv.core.multiindex import (
    index_of,
    inertia_integrals,
    inertia_tensor_from_integrals,
    multi_indices,
)


def test_taylor_coefficients_match_closed_forms():
    # Closed forms of d^beta(1/r)/beta! for |beta| <= 2; tolerance 1e-15 relative = rounding.
    x, y, z = 3.1, -1.7, 2.2
    r = math.sqrt(x * x + y * y + z * z)
    a = inverse_distance_taylor(x, y, z, 5)
    assert a[0] == pytest.approx(1 / r, rel=1e-15)
    assert a[index_of(1, 0, 0)] == pytest.approx(-x / r**3, rel=1e-15)
    assert a[index_of(2, 0, 0)] == pytest.approx((3 * x * x - r * r) / (2 * r**5), rel=1e-14)
    assert a[index_of(1, 1, 0)] == pytest.approx(3 * x * y / r**5, rel=1e-14)
    assert a[index_of(0, 1, 1)] == pytest.approx(3 * y * z / r**5, rel=1e-14)


def test_taylor_series_reproduces_inverse_distance():
    # sum_beta a_beta d^beta converges to 1/|r + d|: with |d|/|r| = 1e-2 the order-5 remainder is
    # ~1e-12 relative, so 1e-11 bounds truncation plus rounding.
    r = np.array([10.0, -4.0, 7.0])
    d = np.array([0.05, 0.08, -0.06])
    a = inverse_distance_taylor(*r, 5)
    series = sum(a[p] * d[0] ** i * d[1] ** j * d[2] ** k
                 for p, (i, j, k) in enumerate(multi_indices(5)))
    assert series == pytest.approx(1 / np.linalg.norm(r + d), rel=1e-11)


@pytest.fixture(scope="module")
def cloud():
    rng = np.random.default_rng(7)
    p = rng.normal(size=(5000, 3)) * [60.0, 125.0, 85.0]
    p[:, 0] += 0.2 * p[:, 1] ** 2 / 125.0  # degree-3 asymmetry
    m = rng.uniform(1.0, 2.0, 5000) * 1e7
    d = p - (m @ p) / m.sum()
    T = inertia_integrals(d, m, 4)
    T[1:4] = 0.0
    return d, m, T


@pytest.mark.parametrize("distance", [3.8e7, 1e8, 5.25e8])
def test_direct_sum_equals_mass_moments(cloud, distance):
    # Degree-4 moments truncate the field at (|d|/|r|)^3 ~ 1e-16 of the torque, so the two models
    # must agree to rounding: 1e-13 relative torque (margin over the ~1e-15 seen) and 1e-15 force.
    d, m, T = cloud
    rng = np.random.default_rng(3)
    r = rng.normal(size=3)
    r *= distance / np.linalg.norm(r)
    F1, t1 = force_torque_direct_sum(r, np.ascontiguousarray(d.T), m, m @ d, m.sum(), GM_EARTH)
    F2, t2 = force_torque_mass_moments(r, T, 4, GM_EARTH)
    assert np.linalg.norm(F1 - F2) <= 1e-15 * np.linalg.norm(F1)
    assert np.linalg.norm(t1 - t2) <= 1e-13 * np.linalg.norm(t1)


def test_degree_two_is_maccullagh(cloud):
    # tau = 3 GM / |r|^5 (r × I r) is exactly the degree-2 term: rounding-level agreement (1e-14).
    _d, _m, T = cloud
    r = np.array([2.1e7, -3.0e7, 1.2e7])
    I = inertia_tensor_from_integrals(T)
    expected = 3 * GM_EARTH / np.linalg.norm(r) ** 5 * np.cross(r, I @ r)
    _, tau = force_torque_mass_moments(r, T, 2, GM_EARTH)
    assert np.linalg.norm(tau - expected) <= 1e-14 * np.linalg.norm(expected)


def test_truncation_error_falls_with_degree(cloud):
    # Each extra degree gains a factor ~|d|/|r| (~1e-5 here) in the torque.
    d, m, T = cloud
    r = np.array([3.0e7, 2.0e7, -1.0e7])
    _, exact = force_torque_direct_sum(r, np.ascontiguousarray(d.T), m, m @ d, m.sum(), GM_EARTH)
    errs = [np.linalg.norm(force_torque_mass_moments(r, T, k, GM_EARTH)[1] - exact)
            for k in (2, 3, 4)]
    assert errs[1] < 1e-3 * errs[0] and errs[2] < 1e-3 * errs[1]


def test_fastmath_direct_sum_against_compensated_reference(cloud):
    # The direct-sum reduction may re-associate (REDUCTION_FASTMATH). Reference: the same
    # cancellation-free terms summed with math.fsum (exactly rounded). Bound: 1e-14 relative
    # (the re-associated float64 sum of 5,000 well-conditioned terms errs by ~sqrt(n) eps).
    d, m, _T = cloud
    r = np.array([3.0e7, 2.0e7, -1.0e7])
    F, tau = force_torque_direct_sum(r, np.ascontiguousarray(d.T), m, m @ d, m.sum(), GM_EARTH)
    r2 = r @ r
    rn = math.sqrt(r2)
    e = 2 * d @ r + np.einsum("ij,ij->i", d, d)
    s = np.sqrt(r2 + e)
    k = e * (r2 + rn * s + s * s) / ((rn + s) * s**3 * rn**3)
    S1 = [math.fsum(m * d[:, c] / s**3) for c in range(3)]
    S2 = math.fsum(m * k)
    S3 = np.array([math.fsum(m * k * d[:, c]) for c in range(3)])
    F_ref = -GM_EARTH * (m.sum() * r / rn**3 + np.array(S1) - S2 * r)
    u = (m @ d) / m.sum()
    tau_ref = GM_EARTH * (np.cross(S3 - S2 * u, r) + np.cross(u, S1))
    assert np.linalg.norm(F - F_ref) <= 1e-14 * np.linalg.norm(F_ref)
    assert np.linalg.norm(tau - tau_ref) <= 1e-12 * np.linalg.norm(tau_ref)


def test_numpy_baseline_agrees_within_its_cancellation(cloud):
    # The naive sum loses ~|r|/|d| digits in the torque: agreement only to ~1e-10 at 3.8e7 m.
    d, m, _T = cloud
    r = np.array([3.0e7, 2.0e7, -1.0e7])
    F1, t1 = force_torque_direct_sum(r, np.ascontiguousarray(d.T), m, m @ d, m.sum(), GM_EARTH)
    F2, t2 = force_torque_direct_sum_numpy(r, np.eye(3), d, m, GM_EARTH)
    assert np.linalg.norm(F1 - F2) <= 1e-14 * np.linalg.norm(F1)
    assert np.linalg.norm(t1 - t2) <= 1e-8 * np.linalg.norm(t1)
