"""Closed-form inertia ("linear", issue 4 item 1) and the third-degree moments (item 3)."""

import warnings

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.core.dynamics.gravity import force_torque_mass_moments
from flybyinv.core.invert.attitude_batch import torque_columns
from flybyinv.errors import EstimationError, ObservabilityWarning
from flybyinv.invert import LinearOptions
from flybyinv.invert import moments3 as M3
from flybyinv.invert.common.adequacy import ModelErrorWarning
from flybyinv.invert.common.stencil import spaced_derivative
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.inertia.linear import linear
from flybyinv.observe import NoiseModel, observe

GM = S.GM


def _obs(sim, window, noise=None, seed=0):
    return observe(sim.trajectory, sim.body.com_offset, window=window,
                   noise=NoiseModel.none() if noise is None else noise, rng=seed,
                   meta={"gm": GM})


def _truth_ratios():
    from flybyinv.body.mass_model import normalised_ratios
    return normalised_ratios(S.ellipsoid_inertia())


# ----------------------------------------------------------------- torque / moments kernels

def test_torque_columns_are_the_mass_moment_torque(rubble):
    sim, _ = rubble
    T = np.array(sim.body.inertia_integrals)
    r = np.array([3.1e7, -2.2e7, 1.3e7])
    C, dC = torque_columns(r, 3, True)
    for degree in (2, 3):
        _, tau = force_torque_mass_moments(r, T, degree, GM)
        hi = 10 if degree == 2 else 20
        # same sums in another order: agreement to rounding (observed 1e-15 relative)
        np.testing.assert_allclose(GM * C[:, :hi] @ T[:hi], tau, rtol=1e-12)
    for i in range(3):  # gradient by central differences (step 1 m on 4e7 m: error ~1e-8)
        e = np.zeros(3)
        e[i] = 1.0
        fd = (torque_columns(r + e, 3, False)[0] - torque_columns(r - e, 3, False)[0]) / 2.0
        np.testing.assert_allclose(fd, dC[:, i, :], rtol=0, atol=1e-7 * np.abs(dC).max())


def test_moments3_null_space_gives_no_torque():
    N = M3.null_space()
    B = M3.observable_basis()
    np.testing.assert_allclose(N.T @ N, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(B.T @ B, np.eye(7), atol=1e-14)
    np.testing.assert_allclose(N.T @ B, 0.0, atol=1e-14)
    rng = np.random.default_rng(0)
    for _ in range(5):
        C, _ = torque_columns(rng.normal(size=3) * 4e7, 3, False)
        C3 = C[:, 10:20]
        # harmonic 1/r: the trace parts of T3 produce exactly no torque (rounding only)
        assert np.abs(C3 @ N).max() <= 1e-12 * np.abs(C3).max()
        assert np.linalg.matrix_rank(np.vstack([torque_columns(rng.normal(size=3), 3, False)[0]
                                                [:, 10:20] for _ in range(10)])) == 7


def test_spaced_derivative_is_the_stencil_on_a_polynomial():
    t = np.arange(0.0, 400.0, 5.0)
    y = np.stack([t ** 4, t ** 2, t], axis=1) * 1e-9
    idx, yd, _, _ = spaced_derivative(y, 5.0, 4, 3)
    exact = np.stack([4 * t ** 3, 2 * t, np.ones_like(t)], axis=1)[idx] * 1e-9
    # the five-point stencil is exact for polynomials of degree <= 4
    np.testing.assert_allclose(yd, exact, rtol=1e-9, atol=1e-18)


# ----------------------------------------------------------------- noise-free accuracy

def test_noise_free_matching_model_recovers_ratios(scipy_perigee):
    # scipy fixture: MacCullagh torque, Kepler orbit, c known. Done-when: <= 1e-8 relative.
    est = linear(observation_window(scipy_perigee, None), gm=GM, truth=_truth_ratios(),
                 options=LinearOptions(com_offset=S.COM))
    assert est.success and est.meta["stencil_spacing"] == 1
    assert np.all(np.abs(est.errors) < 1e-8), est.errors
    assert est.covariance.shape == (5, 5) and est.covariance_reason == ""
    assert len(est.meta["singular_values"]) == 5


def test_noise_free_degree4_truth_needs_moments3(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 1.0e4, tp + 1.0e4)), None)
    truth = np.array(sim.body.normalised_ratios)
    m3 = M3.normalised_moments3(sim.body)
    with_m3 = linear(win, gm=GM, truth=truth,
                     options=LinearOptions(com_offset=sim.body.com_offset, moments3=True,
                                           moments3_truth=m3))
    without = linear(win, gm=GM, truth=truth,
                     options=LinearOptions(com_offset=sim.body.com_offset, moments3=False))
    assert without.torque_degree == 2 and with_m3.torque_degree == 3
    # matching model (octupole estimated): <= 1e-8 relative (observed ~1e-11)
    assert np.all(np.abs(with_m3.errors) < 1e-8), with_m3.errors
    # the octupole torque (~1e-6 of the quadrupole near perigee) is the model-error floor
    assert np.max(np.abs(without.errors)) > 1e-7
    # the observable part of the moments themselves, noise-free: ~1e-4 m of ~10 m
    err = np.array(with_m3.meta["moments3"]["errors"])
    assert np.max(np.abs(err)) < 1e-2


def test_reference_point_as_centre_of_mass_biases(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 1.0e4, tp + 1.0e4)), None)
    truth = np.array(sim.body.normalised_ratios)
    paper_like = linear(win, gm=GM, truth=truth,
                        options=LinearOptions(com_offset=None, moments3=True))
    fitted = linear(win, gm=GM, truth=truth, options=LinearOptions(com_offset="fit", moments3=True))
    # the ~13 m offset at ~4e7 m is a 3e-7 geometry error: the ratios move by >1e-8; the
    # joint-fit offset (noise-free, ~1e-4 m) removes it
    assert np.max(np.abs(paper_like.errors)) > 1e-8
    assert np.all(np.abs(fitted.errors) < 1e-8)
    assert fitted.meta["com_offset_source"].startswith("joint fit")


# ----------------------------------------------------------------- noise and covariance

@pytest.fixture(scope="module")
def noisy_draws(scipy_perigee):
    truth = _truth_ratios()
    ests = []
    for seed in range(16):
        win = observation_window(S.with_noise(scipy_perigee, seed), None)
        ests.append(linear(win, gm=GM, truth=truth, options=LinearOptions(com_offset=S.COM)))
    return truth, ests


def test_scatter_matches_formal_sigma(noisy_draws):
    truth, ests = noisy_draws
    err = np.array([e.x - truth for e in ests])
    sig = np.mean([np.sqrt(np.diag(e.covariance)) for e in ests], axis=0)
    ratio = err.std(axis=0, ddof=1) / sig
    # 16 draws: the sample std has ~18 % relative scatter, so 0.55..1.6 is a ~2.5-sigma band
    # around the exact first-order (sandwich) covariance; the study checks 50 draws to 35 %
    assert np.all((ratio > 0.55) & (ratio < 1.6)), ratio
    # and no bias beyond the scatter (mean within 3.5 standard errors, or below 0.5 sigma)
    mean = err.mean(axis=0)
    assert np.all((np.abs(mean) < 3.5 * err.std(axis=0) / 4.0) | (np.abs(mean) < 0.5 * sig))


def test_spacing_choice_and_errors_in_variables(noisy_draws, scipy_perigee):
    truth, ests = noisy_draws
    # noisy data: a spacing > 1 is chosen by the predicted error budget
    assert all(e.meta["stencil_spacing"] > 1 for e in ests)
    assert all(e.meta["eiv_corrected"] for e in ests)
    # the paper's step (k = 1) on noisy omega: the predicted errors-in-variables bias matches
    # the Monte Carlo mean of the uncorrected solution. Omega noise 1e-6 (10x the baseline,
    # no other noise) makes the bias (~3e-5, ~20 standard errors) resolvable with 16 draws;
    # tolerance 3 standard errors + 10 % of the prediction (leading-order formula)
    noise = NoiseModel(angular_velocity=1e-6)
    unc, corrected, pred = [], [], None
    for seed in range(16):
        win = observation_window(S.with_noise(scipy_perigee, seed, noise), None)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ObservabilityWarning)  # bias > 3 sigma: status -3
            e = linear(win, gm=GM, options=LinearOptions(com_offset=S.COM, spacing=1))
        unc.append(np.array(e.meta["x_uncorrected"]) - truth)
        corrected.append(e.x - truth)
        pred = np.array(e.meta["eiv_bias_predicted"])
    unc, corrected = np.array(unc), np.array(corrected)
    se = unc.std(axis=0, ddof=1) / 4.0
    assert np.abs(pred).max() > 10 * se.max()
    assert np.all(np.abs(unc.mean(axis=0) - pred) < 3 * se + 0.1 * np.abs(pred))
    # after the correction the mean error is within the Monte Carlo resolution
    assert np.all(np.abs(corrected.mean(axis=0)) < 3 * se + 0.1 * np.abs(pred))


# ----------------------------------------------------------------- unobservable cases

def test_sphere_is_not_observable():
    # isotropic body: no torque, no precession, omega constant -> status -1 and a warning
    t = np.arange(0.0, 4000.0 + 1.0, 5.0)
    obs = S.with_noise(S.simulate(t, inertia=np.eye(3) * 1e15, t_before=2000.0), 0)
    with pytest.warns(ObservabilityWarning, match="not observable"):
        est = inv.invert_inertia(obs, method="linear", com_offset=S.COM)
    assert est.status == -1 and not est.success


def test_principal_axis_spin_far_from_earth_is_not_observable():
    # spin about the tilted principal axis of largest inertia, ~5e8 m from Earth: the
    # angular velocity stays constant within the noise (no response) or the ratios are
    # ill-conditioned; either way status < 0
    from scipy.spatial.transform import Rotation
    axis = Rotation.from_rotvec(S.FRAME_TILT).as_matrix()[:, 0]
    t = np.arange(0.0, 4000.0 + 1.0, 5.0)
    clean = S.simulate(t, omega0=5.82e-5 * axis, t_before=1.0e5)
    with pytest.warns(ObservabilityWarning):
        est = linear(observation_window(S.with_noise(clean, 1), None), gm=GM,
                     options=LinearOptions(com_offset=S.COM))
    assert est.status < 0


def test_too_short_window_is_not_observable(rubble):
    sim, _ = rubble
    obs = _obs(sim, (0.0, 400.0), NoiseModel.paper_baseline(), seed=0)  # 81 samples at 5e8 m
    with pytest.warns(ObservabilityWarning):
        est = inv.invert_inertia(obs, method="linear", truth=sim.body)
    assert est.status == -2
    with pytest.raises(EstimationError, match="spacing"):
        inv.invert_inertia(obs, method="linear", spacing=30)


# ----------------------------------------------------------------- front end

def test_front_end_and_options(scipy_perigee):
    est = inv.invert_inertia(scipy_perigee, method="linear", truth=S.ellipsoid_inertia(),
                             com_offset=S.COM, moments3=True)
    assert est.method == "linear" and est.covariance.shape == (5, 5)
    assert est.meta["moments3"]["covariance"] is not None
    assert est.to_dict()["covariance"] is not None
    with pytest.raises(EstimationError, match="`spacing`"):
        inv.invert_inertia(scipy_perigee, method="linear", spacing=0)
    with pytest.raises(EstimationError, match="`com_offset`"):
        inv.invert_inertia(scipy_perigee, method="linear", com_offset="guess")
    with pytest.raises(EstimationError, match="unknown option"):
        inv.invert_inertia(scipy_perigee, method="linear", particles=3)


def test_model_error_warning_class_is_a_user_warning():
    assert issubclass(ModelErrorWarning, UserWarning)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ModelErrorWarning.__doc__


# ----------------------------------------------------------------- honest sigma (issue 7)

def test_shrunk_bias_removes_noise_and_keeps_a_real_bias():
    """Positive-part James-Stein on 5-vectors: a pure-noise estimate keeps on average
    E[(z^2 - 3)_+^2 / z^2] = 1.40 (z^2 ~ chi2(5), by quadrature) of its whitened squared norm,
    against 5 for the raw outer product (2000 seeded draws: sampling error of the mean ~0.05,
    so < 1.6 is > 4 of them); a 20-sigma bias is kept to > 95 % (1 - 3/400 ~ 0.99)."""
    from flybyinv.invert.inertia.linear_errors import shrunk_bias
    rng = np.random.default_rng(7)
    cov = np.diag([1.0, 4.0, 0.25, 1.0, 9.0])
    L = np.linalg.cholesky(cov)
    kept = [float(np.sum(np.linalg.solve(L, shrunk_bias(L @ rng.standard_normal(5), cov)) ** 2))
            for _ in range(2000)]
    assert 1.2 < np.mean(kept) < 1.6  # raw outer product: 5.0 in these units
    big = 20.0 * np.sqrt(np.diag(cov))
    assert np.all(shrunk_bias(big, cov) / big > 0.95)
    assert np.all(shrunk_bias(np.zeros(5), cov) == 0)


def test_offset_uncertainty_enters_the_covariance(scipy_perigee):
    """The joint-fit offset's sigma reaches the ratios (consider covariance); a given bare vector
    is taken as exact (no consider term)."""
    obs = S.with_noise(scipy_perigee, 11)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = inv.invert_inertia(obs, method="linear")
        given = inv.invert_inertia(obs, method="linear", com_offset=S.COM)
    cons = fit.meta["com_offset_consider"]
    assert cons is not None and all(s > 0 for s in cons["sigma_ratios_from_c"])
    assert given.meta["com_offset_consider"] is None
    # with the consider term the sigma is at least the noise-only one
    assert np.all(np.sqrt(np.diag(fit.covariance)) >= np.array(fit.meta["sigma_noise_only"]))


def test_attitude_only_noise_warns_that_sigma_is_a_model_estimate(scipy_perigee):
    """Noise-free omega, attitude noise 1e-4 rad: the fit leans on the torque direction that is
    insensitive to attitude errors to first order, and its sigma rests on the second-order model
    (measured share 0.64 here; calibration 1.5-1.8x optimistic): it must say so."""
    noise = NoiseModel(position=0, velocity=0, attitude=1e-4, angular_velocity=0,
                       kind="relative", name="attitude only")
    with pytest.warns(Warning, match="second-order attitude-noise term"):
        est = inv.invert_inertia(S.with_noise(scipy_perigee, 2, noise), method="linear",
                                 com_offset=S.COM)
    assert est.meta["second_order_share"] > 0.25


def test_octupole_bound_flags_the_degree2_bias_near_perigee(rubble):
    """Rubble pile (real degree-3 moments, |T3/Ixx| = 20 m, R_max = 237 m), +-1.5e4 s about
    perigee, noise x 0.1: the degree-2 fit is ~16 sigma off and its residuals cannot show it.
    With the a-priori bound 0.3 R_max = 71 m the bias bound (measured 84-172 sigma) flags it
    (status -6); moments3=True is right within its own sigma (5 sigma: one draw, five ratios).
    Without a bound the estimate records that it assumed no octupole."""
    sim, tp = rubble
    noise = NoiseModel(position=1e-8, velocity=1e-8, attitude=1e-5, angular_velocity=1e-8,
                       kind="relative", name="baseline x 0.1")
    obs = _obs(sim, (tp - 1.5e4, tp + 1.5e4), noise, seed=0)
    truth = np.array(sim.body.normalised_ratios)
    with pytest.warns(Warning, match="octupole within"):
        e2 = inv.invert_inertia(obs, method="linear", octupole_bound=71.0)
    assert e2.status == -6 and not e2.success
    assert max(e2.meta["octupole_check"]["bias_bound_over_sigma"]) > 10
    assert np.max(np.abs(e2.x - truth) / np.sqrt(np.diag(e2.covariance))) > 5  # the bias it warns of
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e3 = inv.invert_inertia(obs, method="linear", moments3=True)
    assert np.all(np.abs(e3.x - truth) / np.sqrt(np.diag(e3.covariance)) < 5)
    # no bound: the estimate still says how small an octupole would bias it (measured ~0.2 m)
    with pytest.warns(Warning, match="the sigma assumes no octupole torque"):
        e0 = inv.invert_inertia(obs, method="linear")
    assert e0.meta["octupole_bound"] is None and e0.status == 1
    assert min(e0.meta["octupole_check"]["octupole_for_threshold_m"]) < 10.0
    # moments3="auto" with the bound: the degree follows it (degree 3 here), same answer as True
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ea = inv.invert_inertia(obs, method="linear", moments3="auto", octupole_bound=71.0)
    assert ea.torque_degree == 3 and "degree 3" in ea.meta["torque_degree_rule"]
    np.testing.assert_allclose(ea.x, e3.x, rtol=0, atol=1e-12)


def test_octupole_bound_far_from_earth_is_not_flagged(rubble):
    """The paper's far window (0-40,000 s, beyond 3e8 m) at baseline noise: the same 71 m bound
    can bias the ratios by at most ~0.12 sigma (measured), below the 0.3 threshold."""
    sim, _ = rubble
    obs = _obs(sim, (0.0, 4.0e4), NoiseModel.paper_baseline(), seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = inv.invert_inertia(obs, method="linear", octupole_bound=71.0)
    assert est.status == 1
    assert max(est.meta["octupole_check"]["bias_bound_over_sigma"]) < 0.3
    # no bound: an octupole would need ~175 m (measured) to bias it by 0.3 sigma; no warning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        e0 = inv.invert_inertia(obs, method="linear")
    assert min(e0.meta["octupole_check"]["octupole_for_threshold_m"]) > 10.0
    assert not [w for w in caught if "octupole" in str(w.message)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ea = inv.invert_inertia(obs, method="linear", moments3="auto", octupole_bound=71.0)
    assert ea.torque_degree == 2 and "degree 2" in ea.meta["torque_degree_rule"]


def test_octupole_bound_is_validated(scipy_perigee):
    obs = S.with_noise(scipy_perigee, 0)
    for bad in (-1.0, float("nan"), "big", True):
        with pytest.raises(EstimationError, match="octupole_bound"):
            inv.invert_inertia(obs, method="linear", octupole_bound=bad)


def test_triangular_3x3_solves_match_lapack():
    """The vectorised substitutions of the weighted solve against numpy's batched LAPACK solve,
    on 500 random well-conditioned Cholesky factors: agreement to 1e-12 relative (a few ulps of
    the condition number <= ~100 of these factors)."""
    from flybyinv.invert.common.wls import _lower_solve3, _upper_solve3
    rng = np.random.default_rng(3)
    M = rng.standard_normal((500, 3, 3))
    L = np.linalg.cholesky(M @ np.swapaxes(M, 1, 2) + 0.5 * np.eye(3))
    B = rng.standard_normal((500, 3, 7))
    ref_l = np.linalg.solve(L, B)
    ref_u = np.linalg.solve(np.swapaxes(L, 1, 2), B)
    np.testing.assert_allclose(_lower_solve3(L, B), ref_l, rtol=1e-12, atol=1e-12 * np.abs(ref_l).max())
    np.testing.assert_allclose(_upper_solve3(L, B), ref_u, rtol=1e-12, atol=1e-12 * np.abs(ref_u).max())


def test_stacked_3x3_kernels_match_numpy():
    """The compiled stacked products of the closed form (issue 23) against numpy's: each entry
    is a sum of three products, so they agree to a few ulps of the sum of |terms| (a wrong index
    or a transposed factor is O(1) off); the weighted solve's 2-D forms of G and the residuals
    give numpy's own values."""
    from flybyinv.core.invert.euler_noise import congruence3, matmul3
    from flybyinv.invert.common.wls import gyro_jacobian, skew, weighted_solve
    rng = np.random.default_rng(4)
    A, B = rng.standard_normal((2, 400, 3, 3))
    var = rng.random((400, 3))
    eps = np.finfo(float).eps
    np.testing.assert_array_less(np.abs(matmul3(A, B) - A @ B), 4 * eps * (np.abs(A) @ np.abs(B)))
    ref = (A * var[:, None, :]) @ np.swapaxes(A, 1, 2)
    bound = 4 * eps * ((np.abs(A) * var[:, None, :]) @ np.swapaxes(np.abs(A), 1, 2))
    np.testing.assert_array_less(np.abs(congruence3(A, var) - ref), bound)
    Ihat, w = rng.standard_normal((3, 3)), rng.standard_normal((400, 3))
    np.testing.assert_array_equal(gyro_jacobian(Ihat, w), -skew(w @ Ihat.T) + skew(w) @ Ihat)
    # weighted_solve: the 2-D products are the stacked ones, value for value
    Aq = rng.standard_normal((400, 3, 6))
    M = rng.standard_normal((400, 3, 3))
    L = np.linalg.cholesky(M @ np.swapaxes(M, 1, 2) + 0.5 * np.eye(3))
    x, Hinv, G, white, *_ = weighted_solve(Aq, L=L)
    from flybyinv.invert.common.wls import _lower_solve3, _upper_solve3
    Aw = _lower_solve3(L, Aq)
    np.testing.assert_allclose(white, Aw[:, :, 1:] @ x + Aw[:, :, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(G, _upper_solve3(L, Aw[:, :, 1:] @ Hinv), rtol=0, atol=1e-13)
