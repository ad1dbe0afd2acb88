"""Central-difference angular acceleration (paper Sec. 2.4.1 "fifth-order central difference")."""

import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.common.stencil import (
    ORDERS,
    central_derivative,
    central_difference_coefficients,
    noise_gain,
    truncation_coefficient,
)


def test_known_coefficients_and_truncation():
    _, c4 = central_difference_coefficients(4)
    np.testing.assert_allclose(c4 * 12, [1, -8, 0, 8, -1], rtol=0, atol=1e-14)  # exact weights
    _, c6 = central_difference_coefficients(6)
    np.testing.assert_allclose(c6 * 60, [-1, 9, -45, 0, 45, -9, 1], rtol=0, atol=1e-13)
    # D_h f - f' = K h^p f^(p+1): K = 1/6 (3-point), -1/30 (5-point), 1/140 (7-point)
    assert truncation_coefficient(2) == pytest.approx(1 / 6, rel=1e-15)
    assert truncation_coefficient(4) == pytest.approx(-1 / 30, rel=1e-15)
    assert truncation_coefficient(6) == pytest.approx(1 / 140, rel=1e-15)


@pytest.mark.parametrize("order", ORDERS)
def test_exact_on_polynomials_up_to_order(order):
    rng = np.random.default_rng(order)
    h = 0.5
    t = 100.0 + h * np.arange(40)
    x = (t - 110.0) / 10.0  # scaled variable keeps the polynomial values O(1)
    a = rng.normal(size=order + 2)
    for degree in range(order + 1):
        p = np.polynomial.Polynomial(a[:degree + 1])
        idx, d = central_derivative(t, p(x), order)
        exact = p.deriv()(x[idx]) / 10.0
        # exact in exact arithmetic; rounding of sum c_j y_j / h with |y| <= ~5: ~1e-13
        np.testing.assert_allclose(d, exact, rtol=0, atol=1e-11)
    # one degree more: the error is exactly the truncation term K h^p f^(p+1)
    p = np.polynomial.Polynomial(a)
    idx, d = central_derivative(t, p(x), order)
    fp1 = p.deriv(order + 1)(x[idx]) / 10.0 ** (order + 1)  # constant
    err = d - p.deriv()(x[idx]) / 10.0
    np.testing.assert_allclose(err, truncation_coefficient(order) * h ** order * fp1,
                               rtol=1e-6, atol=1e-11)


@pytest.mark.parametrize("order", [2, 4, 6])
def test_error_scales_as_h_to_the_order(order):
    errs = []
    hs = np.array([0.2, 0.1, 0.05])
    for h in hs:
        t = np.arange(0.0, 6.0, h)
        idx, d = central_derivative(t, np.sin(t), order)
        errs.append(np.max(np.abs(d - np.cos(t[idx]))))
    slope = np.polyfit(np.log(hs), np.log(errs), 1)[0]
    assert abs(slope - order) < 0.1  # observed within 0.01 of the order
    # and the size is the leading term |K| h^p max|f^(p+1)| (max|sin^(p+1)| ~ 1 on [0, 6])
    assert errs[-1] == pytest.approx(abs(truncation_coefficient(order)) * hs[-1] ** order,
                                     rel=0.05)


def test_ends_dropped_and_vector_input():
    t = np.arange(20) * 2.0
    y = np.stack([t ** 2, 3 * t, np.ones_like(t)], axis=1)
    idx, d = central_derivative(t, y, 6)
    assert idx == slice(3, 17) and d.shape == (14, 3)
    np.testing.assert_allclose(d, np.stack([2 * t[idx], np.full(14, 3.0), np.zeros(14)], 1),
                               rtol=0, atol=1e-12)


def test_noise_gain_matches_white_noise():
    rng = np.random.default_rng(0)
    t = np.arange(200000) * 5.0
    _, d = central_derivative(t, rng.normal(size=t.size), 4)
    # std of the output for unit white noise; 2e5 samples: sampling error ~0.2 %, 2 % margin
    assert np.std(d) == pytest.approx(noise_gain(4, 5.0), rel=0.02)


def test_rejects_bad_input():
    t = np.arange(10) * 5.0
    with pytest.raises(EstimationError, match="`t` must be uniformly sampled"):
        central_derivative(np.r_[t[:5], t[5:] + 0.1], np.zeros(10), 4)
    with pytest.raises(EstimationError, match="`t` holds 4 samples"):
        central_derivative(t[:4], np.zeros(4), 4)
    with pytest.raises(EstimationError, match="`order` must be one of"):
        central_derivative(t, np.zeros(10), 5)  # central differences have even order
    with pytest.raises(EstimationError, match="`y` must have 10 rows"):
        central_derivative(t, np.zeros(9), 4)
