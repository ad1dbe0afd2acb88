"""Readings of the paper's differentiation (Sec. 2.4.1): stencil step, Savitzky-Golay
pre-smoothing, the exact minimiser of the fitness; and their option rules (issue 21)."""

import warnings

import _synthetic as S
import numpy as np
import pytest

from flybyinv.body.mass_model import normalised_ratios
from flybyinv.errors import EstimationError
from flybyinv.invert import invert_inertia
from flybyinv.invert.common.stencil import (
    central_derivative,
    central_difference_coefficients,
    derivative_kernel,
    filtered_derivative,
    spaced_derivative,
)

TRUTH = normalised_ratios(S.ellipsoid_inertia())


@pytest.mark.parametrize("spacing,window", [(1, None), (3, None), (1, 11), (4, 21)])
def test_kernel_is_one_linear_filter(spacing, window):
    offs, d, s = derivative_kernel(4, spacing, window, 3)
    # d antisymmetric, s symmetric with unit sum: the errors of omega_dot and of the omega
    # used with it are uncorrelated for white noise (sum d s = 0), exactly by symmetry
    np.testing.assert_array_equal(d, -d[::-1])
    np.testing.assert_array_equal(s, s[::-1])
    assert np.sum(s) == pytest.approx(1.0, abs=1e-12)  # scipy's lstsq weights: ~1e-14 each
    assert abs(np.sum(d * s)) < 1e-15
    # it differentiates: sum d_m m = 1 (per unit h) and kills constants
    assert np.sum(d * offs) == pytest.approx(1.0, abs=1e-13)
    assert abs(np.sum(d)) < 1e-15
    if window is None:  # the spaced stencil's noise: sum d^2 = sum c^2 / k^2
        _, c = central_difference_coefficients(4)
        assert np.sum(d * d) == pytest.approx(np.sum(c * c) / spacing ** 2, rel=1e-14)


def test_default_reading_is_the_central_derivative_and_spacing_matches_linear():
    rng = np.random.default_rng(0)
    t = 5.0 * np.arange(300)
    y = rng.normal(size=(300, 3))
    i0, d0 = central_derivative(t, y, 4)
    i1, d1, y1 = filtered_derivative(t, y, 4)
    assert i0 == i1
    np.testing.assert_array_equal(d0, d1)  # the same code: the paper's numbers unchanged
    np.testing.assert_array_equal(y1, y[i0])
    # spacing k: the same weights as the closed-form estimator's spaced stencil (to rounding)
    idx, d, _ = filtered_derivative(t, y, 4, spacing=7)
    idx_l, d_l, _, _ = spaced_derivative(y, 5.0, 4, 7)
    np.testing.assert_array_equal(np.arange(300)[idx], idx_l)
    np.testing.assert_allclose(d, d_l, rtol=0, atol=1e-15)


@pytest.mark.parametrize("spacing,window", [(2, None), (1, 11), (3, 15)])
def test_exact_on_cubics(spacing, window):
    # The five-point stencil is exact on polynomials to degree 4 at any step, and a degree-3
    # Savitzky-Golay filter reproduces cubics: the reading differentiates a cubic exactly
    # (to rounding of O(1) values: 1e-12).
    t = 2.0 * np.arange(120)
    x = (t - 100.0) / 50.0
    p = np.polynomial.Polynomial([0.3, -1.2, 0.7, 0.9])
    idx, d, yu = filtered_derivative(t, p(x)[:, None], 4, spacing, window, 3)
    np.testing.assert_allclose(d[:, 0], p.deriv()(x[idx]) / 50.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(yu[:, 0], p(x[idx]), rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def far():
    """The paper's far window at 5 s (8001 samples), scipy fixture (noise-free)."""
    return S.simulate(np.arange(0.0, 40000.0 + 1.0, 5.0), t_before=100300.0)


def test_exact_search_is_the_swarms_target_and_readings_keep_noise_free_accuracy(far):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pso = invert_inertia(far, truth=TRUTH, rng=3, com_offset=S.COM)
        ex = invert_inertia(far, truth=TRUTH, rng=3, com_offset=S.COM, search="exact")
    assert ex.status == 4 and ex.method == "paper-exact" and ex.nit == 0
    np.testing.assert_array_equal(ex.x, pso.meta["least_squares_x"])
    # the swarm converges to it (observed 2e-10 on noisy data, here 1e-12)
    np.testing.assert_allclose(pso.x, ex.x, rtol=0, atol=1e-8)
    # Noise-free, a longer step or smoothing costs only its truncation: (k h / T)^4 / 30
    # with T ~ 1 / |omega| ~ 1.7e4 s: 3e-10 for 250 s; the model is exact here (known c),
    # so the observed error is that (or the rounding floor, 1e-11); bar 1e-7.
    for reading in ({"diff_step": 250.0}, {"savgol_window": 51}, {"diff_step": 50.0,
                                                                   "savgol_window": 21}):
        e = invert_inertia(far, truth=TRUTH, com_offset=S.COM, search="exact", **reading)
        assert np.max(np.abs(e.errors)) < 1e-7, reading
        assert e.meta["reading"]["diff_step_s"] == reading.get("diff_step", 5.0)


@pytest.mark.parametrize("options,match", [
    ({"diff_step": 7.5}, "`diff_step`.*whole multiple of the cadence"),
    ({"diff_step": -5.0}, "`diff_step` must be a finite number"),
    ({"diff_step": True}, "`diff_step` must be a finite number"),
    ({"savgol_window": 10}, "`savgol_window` must be an odd integer"),
    ({"savgol_window": 1}, "`savgol_window` must be an odd integer"),
    ({"savgol_order": 2}, "`savgol_order` applies only with `savgol_window`"),
    ({"savgol_window": 5, "savgol_order": 5}, "`savgol_order` \\(5\\) must be below"),
    ({"savgol_window": 5, "savgol_order": -1}, "`savgol_order` must be an integer >= 0"),
    ({"search": "grid"}, "`search` must be one of"),
])
def test_reading_options_are_checked_one_rule_each(far, options, match):
    with pytest.raises(EstimationError, match=match):
        invert_inertia(far, rng=0, max_iter=5, **options)


def test_a_filter_longer_than_the_window_is_refused(far):
    short = S.SyntheticObs(**{k: (v[:40] if isinstance(v, np.ndarray) else v)
                              for k, v in vars(far).items()})
    with pytest.raises(EstimationError, match="spans 41 samples.*`diff_step` = 10 samples"):
        invert_inertia(short, rng=0, max_iter=5, diff_step=50.0)
