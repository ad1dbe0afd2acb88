"""The orbit's uncertainty in the change fit (issue 20): the consider covariance and the Wald
test of "no change" when the orbit is itself estimated (the joint centre-of-mass fit on the
window, as the rigid batch fit does).

Data: ``_change_data`` (tumbling tilted ellipsoid, 8 h through perigee, 120 s); attitude and
angular velocity at paper-baseline noise, position and velocity at 30x it (3e-6 relative,
~100 m at perigee) so the orbit's error moves ``dI/Ixx`` by ~3x the attitude noise's sigma:
large enough that ignoring it fails a test any 50 draws can run.
"""

import warnings

import _change_data as D
import _synthetic as S
import numpy as np
import pytest
from scipy import stats

from flybyinv.invert.inertia.change import ChangeProblem, _arcs, fit_change, setup, split_times
from flybyinv.observe import NoiseModel

T_C = D.T_PERIGEE + 3600.0
DN = (2e-3, -1e-3, 1.5e-3, 5e-4, -4e-4, 3e-4)
RADAR_X = 30.0
NOISE = NoiseModel(position=1e-7 * RADAR_X, velocity=1e-7 * RADAR_X, attitude=1e-4,
                   angular_velocity=1e-7, kind="relative", name="radar x30")


def test_orbit_jacobian_matches_finite_differences():
    # data with the change, evaluated at the truth: the residuals vanish, so the Gauss-Newton
    # Jacobian (rotation vector of small residuals) is the residuals' derivative
    obs = D.observations((T_C, DN, (0.0, 0.0, 0.0)))
    fit, _ = setup(obs, gm=S.GM, orbit=D.truth_orbit(), start=D.body().normalised_ratios)
    split = split_times(fit.win.t, T_C)

    def problem():
        return ChangeProblem(_arcs(fit, T_C, split), T_C, fit.win.q, fit.win.omega, fit.s_att,
                             fit.s_w, fit.win.q[0], split)

    x = np.r_[np.zeros(3), obs.omega[0], D.body().normalised_ratios, DN]
    Jo = problem().orbit_jacobian(x, _arcs(fit, T_C, split, orbit_columns=True))
    orbit = fit.orbit
    state = np.r_[orbit[0], orbit[1]]
    # central differences, 10 m and 1 mm/s: observed 3e-7 .. 6e-7 of the column (curvature);
    # a wrong chain through t_c (the jump's A, the direct forcing) is O(1)
    for j, h in enumerate([10.0] * 3 + [1e-3] * 3):
        res = []
        for sgn in (1.0, -1.0):
            st = state.copy()
            st[j] += sgn * h
            fit.orbit = (st[:3], st[3:], *orbit[2:])
            res.append(problem().evaluate(x)[0])
        fit.orbit = orbit
        fd = (res[0] - res[1]) / (2 * h)
        assert np.abs(fd - Jo[:, :, j]).max() < 1e-5 * np.abs(Jo[:, :, j]).max(), j


def test_given_orbit_without_covariance_keeps_the_lr():
    f = fit_change(D.observations((T_C, DN, (0.0, 0.0, 0.0))), gm=S.GM, t_c=T_C,
                   orbit=D.truth_orbit())
    assert f.consider is None and f.statistic == f.lr
    np.testing.assert_array_equal(f.covariance, f.covariance_noise_only)


@pytest.fixture(scope="module")
def estimated_orbit_fits():
    start = D.body().normalised_ratios
    fits = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(50):
            fits.append(fit_change(D.observations(None, noise=NOISE, seed=3000 + k), gm=S.GM,
                                   t_c=T_C, orbit=None, start=start))
    return fits


def test_consider_covariance_calibrates_the_test_with_an_estimated_orbit(estimated_orbit_fits):
    fits = estimated_orbit_fits
    assert all(f.status == 1 and f.consider is not None for f in fits)
    assert all(f.meta["orbit_source"].startswith("joint") for f in fits)
    wald = np.array([f.statistic for f in fits])
    lr = np.array([f.lr for f in fits])
    # the Wald statistic with the total covariance is chi2(6): mean 6 +- sqrt(12/50) = 0.49
    # (3 sigma), KS against chi2(6)
    assert abs(wald.mean() - 6.0) < 3 * 0.49, wald.mean()
    assert stats.kstest(wald, stats.chi2(6).cdf).pvalue > 1e-3
    # false alarms at the nominal 5 %: binomial(50, 0.05) = 2.5 +- 1.5; <= 3 sigma above
    assert np.sum(wald > stats.chi2.isf(0.05, 6)) <= 7
    # the fixed-orbit LR ignores the orbit's error: over-dispersed far past any chi2(6) draw
    # (observed mean ~100; > 6 + 20 sigma is what "overconfident" means here)
    assert lr.mean() > 6.0 + 20 * 0.49, lr.mean()
    # the consider covariance is the scatter: each sigma of dI/Ixx over 50 draws within 35 %
    # (sampling 10 % per sigma, 3.5 sigma); the noise-only sigma is far too small
    d = np.array([f.delta for f in fits])
    ratio = d.std(axis=0, ddof=1) / fits[0].sigma
    assert np.all(np.abs(ratio - 1.0) < 0.35), ratio
    assert np.max(d.std(axis=0, ddof=1) / np.sqrt(np.diag(fits[0].covariance_noise_only))) > 2.0
    # the directed z (its sigma from the total covariance) is N(0, 1): sd within 35 %
    g = np.array(DN) / np.linalg.norm(DN)
    z = np.array([f.directed(g)["z"] for f in fits])
    assert abs(z.std(ddof=1) - 1.0) < 0.35 and abs(z.mean()) < 3 / np.sqrt(50) * 1.2
