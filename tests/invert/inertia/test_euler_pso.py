"""Inertia from the Euler residual + PSO (paper Sec. 2.4.1, Eq. 12; Sec. 2.5)."""

import json
import warnings

import _synthetic as S
import numpy as np
import pytest

from flybyinv.body.mass_model import normalised_ratios
from flybyinv.core.invert.euler import euler_design_matrix
from flybyinv.errors import ObservabilityWarning
from flybyinv.invert import INERTIA_STATUS, invert_inertia
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.inertia.euler_pso import (
    EulerResidual,
    fitness_naive,
    physical,
    prepare,
    prior_box,
)


@pytest.fixture(scope="module")
def perigee_fit(scipy_perigee):
    w, wd, rb, _, _ = prepare(observation_window(scipy_perigee, None))
    return EulerResidual(w, wd, rb, S.GM), (w, wd, rb)


def test_precomputed_equals_naive(perigee_fit):
    fit, data = perigee_fit
    box = prior_box()
    X = np.random.default_rng(0).uniform(box[:, 0], box[:, 1], size=(200, 5))
    # Away from the minimum both are sums of O(|A p|^2) terms: they agree to rounding
    # (observed 1e-14); the brief's bar is 1e-10.
    np.testing.assert_allclose(fit(X), fitness_naive(X, *data, S.GM), rtol=1e-10)


def test_precomputed_cost_is_independent_of_samples():
    rng = np.random.default_rng(1)
    X = rng.uniform(0.5, 1.5, size=(50, 5))
    for n in (1000, 100000):
        w = rng.normal(size=(n, 3)) * 6e-5
        wd = rng.normal(size=(n, 3)) * 1e-9
        r = rng.normal(size=(n, 3)) * 4e7
        fit = EulerResidual(w, wd, r, S.GM)
        assert fit.n_samples == n
        assert fit.r_factor.shape == (6, 6)
        # the object keeps no per-sample array: the fitness touches 36 numbers per particle
        arrays = [v for v in vars(fit).values() if isinstance(v, np.ndarray)]
        assert all(a.size <= 36 for a in arrays)
        assert fit(X).shape == (50,)
    # same answer as the naive sum for the 1e5-sample case, to the same 1e-10
    np.testing.assert_allclose(fit(X[:3]), fitness_naive(X[:3], w, wd, r, S.GM), rtol=1e-10)


def test_qr_form_keeps_precision_near_the_minimum():
    # Consistent synthetic data: the residual at the truth is rounding-level.
    rng = np.random.default_rng(2)
    n = 400
    w = rng.normal(size=(n, 3)) * 6e-5
    r = rng.normal(size=(n, 3)) * 4e7
    truth = np.array([0.48, 0.84, 0.021, 0.0056, -0.018])
    A = euler_design_matrix(w, np.zeros((n, 3)), r, S.GM).reshape(n, 3, 6)
    I = np.array([[1, truth[2], truth[3]], [truth[2], truth[0], truth[4]],
                  [truth[3], truth[4], truth[1]]])
    wd = -(A @ np.r_[1.0, truth]) @ np.linalg.inv(I).T  # I wd + w x Iw - tau = 0
    fit = EulerResidual(w, wd, r, S.GM)
    delta = 1e-10 * np.array([1.0, -2.0, 0.5, 1.5, -1.0])
    Rt = fit.r_factor[:5, :5]
    expected = np.sum((Rt @ delta) ** 2)  # F(truth + d) - F(truth) = |R_theta d|^2 exactly
    qr_rise = fit(truth + delta)[0] - fit(truth)[0]
    M = euler_design_matrix(w, wd, r, S.GM).reshape(-1, 6)
    G = M.T @ M  # Gram form p^T G p, p = [1, theta] in [Ixx, ...] order
    p0, p1 = np.r_[1.0, truth], np.r_[1.0, truth + delta]
    gram_rise = p1 @ G @ p1 - p0 @ G @ p0
    # QR form: components R_theta (theta - theta_ls) carry ~eps/1e-10 relative error, so the
    # rise is resolved to ~1e-5 (observed 1e-6). The Gram form's cancellation error is
    # ~eps * F at O(1) distance, far above the rise here (observed 7e2 times the rise).
    assert qr_rise == pytest.approx(expected, rel=1e-4)
    assert abs(gram_rise - expected) > 10 * expected
    np.testing.assert_allclose(fit.least_squares(), truth, rtol=1e-9)


def test_physical_matches_principal_moments():
    rng = np.random.default_rng(3)
    X = rng.uniform([0.2, 0.2, -0.6, -0.6, -0.6], [3.2, 3.2, 0.6, 0.6, 0.6], size=(3000, 5))
    I = np.array([[[1, a, b], [a, y, c], [b, c, z]] for y, z, a, b, c in X])
    lam = np.linalg.eigvalsh(I)
    ref = (lam[:, 0] > 0) & (lam[:, 2] < lam[:, 0] + lam[:, 1])  # PD and A + B > C
    np.testing.assert_array_equal(physical(X), ref)
    assert 0.2 < ref.mean() < 0.8  # both cases well represented


def test_noise_free_prior_box_near_perigee(scipy_perigee):
    truth = normalised_ratios(S.ellipsoid_inertia())
    est = invert_inertia(scipy_perigee, truth=truth, rng=0, com_offset=S.COM)
    assert est.success and est.method == "paper-pso"
    # With the known offset the model is exact: the remaining error is the stencil truncation
    # (h/T)^4/30 ~ 1e-13 and PSO convergence; observed 3e-12, the brief's bar is 1e-5.
    assert np.max(np.abs(est.errors)) < 1e-8
    # Without it, r_o instead of r_c (20 m at 3.8e7 m, 5e-7 in the torque direction) is the
    # documented model error: observed 8e-6 relative on Ixy/Ixx (1.7e-7 absolute).
    est = invert_inertia(scipy_perigee, truth=truth, rng=0)
    assert np.max(np.abs(est.errors)) < 5e-5
    assert np.max(np.abs(est.errors * truth)) < 1e-6  # absolute, ratio units


def test_noise_free_package_pipeline(flyby_obs, flyby_body, t_perigee):
    # The paper's window: the first 40000 s from its Table 2 start (6e8 -> 3e8 m). The
    # r_o model error is smaller here (torque weak; free precession carries the information).
    est = invert_inertia(flyby_obs, window=(0.0, 40000.0), truth=flyby_body, rng=1)
    assert est.success
    assert np.max(np.abs(est.errors)) < 1e-5  # observed 7e-8
    win = (t_perigee - 4000.0, t_perigee + 4000.0)
    est = invert_inertia(flyby_obs, window=win, truth=flyby_body, rng=1,
                         com_offset=flyby_body.com_offset)
    # degree-4 mass-moment torque vs MacCullagh: (a/r)^2 ~ 4e-11; observed 5e-10
    assert np.max(np.abs(est.errors)) < 1e-8


def test_truth_centred_start_and_polish(scipy_perigee):
    truth = normalised_ratios(S.ellipsoid_inertia())
    est = invert_inertia(scipy_perigee, truth=truth, rng=2, start="truth-centred",
                         com_offset=S.COM, max_iter=300)
    assert est.meta["start"] == "truth-centred"
    assert np.max(np.abs(est.errors)) < 1e-6  # 300 iterations from +-10 %: observed 1e-9
    pol = invert_inertia(scipy_perigee, truth=truth, rng=2, com_offset=S.COM, max_iter=50,
                         polish=True)
    assert pol.method == "paper-pso+polish" and pol.meta["polish"]["applied"]
    np.testing.assert_allclose(pol.x, pol.meta["least_squares_x"], rtol=0, atol=0)
    assert np.max(np.abs(pol.errors)) < 1e-8  # the exact minimiser of the same fitness


def test_isotropic_body_is_not_observable():
    t = np.arange(0.0, 4001.0, 5.0)
    obs = S.simulate(t, inertia=np.eye(3) * 1e15, t_before=2000.0)
    with pytest.warns(ObservabilityWarning, match="not observable"):
        est = invert_inertia(obs, rng=0, max_iter=100)
    assert est.status == -1 and not est.success
    assert est.message == INERTIA_STATUS[-1]


def test_principal_spin_far_from_earth_with_noise_is_not_observable():
    # Principal-axis spin (omega along z of an untilted ellipsoid) at 6e8 m: the only
    # response is the gravity-gradient torque, omega_dot ~ 4e-12 rad/s^2, below the stencil's
    # noise floor for the paper's angular-velocity noise (1e-7 relative -> ~1e-12 rad/s^2).
    t = np.arange(0.0, 4001.0, 5.0)
    obs = S.simulate(t, inertia=S.ellipsoid_inertia(tilt=np.zeros(3)),
                     omega0=np.array([0.0, 0.0, 5.82e-5]), t_before=100300.0)
    sig = np.full_like(obs.omega, 1e-7 * 5.82e-5)
    noisy_declared = S.SyntheticObs(**{**vars(obs), "sigma_omega": sig})
    with pytest.warns(ObservabilityWarning):
        est = invert_inertia(noisy_declared, rng=0, max_iter=100)
    assert est.status < 0
    with warnings.catch_warnings():  # noise-free, the same weak torque is measurable
        warnings.simplefilter("error", ObservabilityWarning)
        assert invert_inertia(obs, rng=0, max_iter=100).status > 0


def test_result_fields_and_json(scipy_perigee):
    est = invert_inertia(scipy_perigee, rng=7, max_iter=60, truth=S.ellipsoid_inertia())
    assert est.seed == 7 and est.nit == 60 and est.status == 3
    assert est.history_x.shape == (61, 5) and est.history_f.shape == (61,)
    assert est.nfev == 50 * 61 and est.covariance is None and est.covariance_reason
    assert est.meta["stencil_points"] == 5 and est.meta["n_samples_used"] == 1601 - 4
    assert not est.x.flags.writeable
    d = json.loads(json.dumps(est.to_dict()))
    assert d["names"][0] == "Iyy/Ixx" and d["family"] == "inertia"
