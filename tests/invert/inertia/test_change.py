"""The batch attitude fit with a mass change at t_c and the test of "no change" (issue 20).

Data: ``_change_data`` (tumbling tilted ellipsoid, 8 h through perigee, attitude and angular
velocity every 120 s; package pipeline through ``propagate_with_change``). The orbit is given
(the truth's initial state) so each fit is the attitude problem alone.
"""

import _change_data as D
import _synthetic as S
import numpy as np
import pytest
from scipy import stats

from flybyinv.invert.inertia.change import ChangeProblem, _arcs, fit_change, setup, split_times
from flybyinv.invert.inertia.change_bound import change_bound
from flybyinv.observe import NoiseModel

T_C = D.T_PERIGEE + 3600.0  # perigee + 1 h
DN = (2e-3, -1e-3, 1.5e-3, 5e-4, -4e-4, 3e-4)
KEY = (T_C, DN, (0.01, 0.0, 0.0))


def _truth_x(obs):
    return np.r_[np.zeros(3), obs.omega[0], D.body().normalised_ratios]


def test_change_jacobian_matches_finite_differences():
    obs = D.observations(KEY)
    fit, _ = setup(obs, gm=S.GM, orbit=D.truth_orbit())
    split = split_times(fit.win.t, T_C)
    prob = ChangeProblem(_arcs(fit, T_C, split), T_C, fit.win.q, fit.win.omega, fit.s_att,
                         fit.s_w, fit.win.q[0], split)
    x = np.r_[_truth_x(obs), DN]
    _, J, _, _ = prob.evaluate(x)
    # central differences; rounding and curvature both below ~1e-6 of the column (observed
    # 3e-9 .. 6e-8)
    steps = np.r_[[1e-6] * 3, [1e-11] * 3, [1e-7] * 5, [1e-7] * 6]
    for j, h in enumerate(steps):
        e = np.zeros(17)
        e[j] = h
        fd = (prob.evaluate(x + e)[0] - prob.evaluate(x - e)[0]) / (2 * h)
        assert np.abs(fd - J[:, :, j]).max() < 1e-6 * np.abs(J[:, :, j]).max(), j


def test_noise_free_change_is_recovered():
    obs = D.observations(KEY)
    f = fit_change(obs, gm=S.GM, t_c=T_C, orbit=D.truth_orbit())
    assert f.status == 1
    # done-when: <= 1e-6 of the change's size (observed 4e-9: the degree-4 torque and the
    # coupled orbit the degree-2 Kepler model leaves out)
    assert np.abs(f.delta - np.array(DN)).max() <= 1e-6 * np.abs(DN).max()
    np.testing.assert_allclose(f.ratios_before, D.body().normalised_ratios, rtol=0, atol=1e-9)


def _noisy_fits(key, n, seed0):
    noise = NoiseModel.paper_baseline()
    start = D.body().normalised_ratios
    return [fit_change(D.observations(key, noise=noise, seed=seed0 + k), gm=S.GM, t_c=T_C,
                       orbit=D.truth_orbit(), start=start) for k in range(n)]


@pytest.fixture(scope="module")
def null_fits():
    return _noisy_fits(None, 50, 1000)


def test_no_change_lr_is_chi_square_6(null_fits):
    lr = np.array([f.lr for f in null_fits])
    assert all(f.status == 1 for f in null_fits)
    # 50 draws: the mean of chi2(6) is 6 with sampling sigma sqrt(12/50) = 0.49; 3 sigma
    assert abs(lr.mean() - 6.0) < 3 * 0.49
    # the whole distribution: KS against chi2(6) (rejects a wrong dof or scale at 50 draws)
    assert stats.kstest(lr, stats.chi2(6).cdf).pvalue > 1e-3
    # false alarms at the nominal 10 %: binomial(50, 0.1) = 5 +- 2.1; 3 sigma
    fa = int(np.sum(lr > stats.chi2.isf(0.1, 6)))
    assert abs(fa - 5) <= 6


def test_bound_matches_the_fits_covariance_and_scatter(null_fits):
    obs = D.observations(None, noise=NoiseModel.paper_baseline(), seed=1000)
    b = change_bound(obs, gm=S.GM, t_c=T_C, truth=_truth_x(obs), orbit=D.truth_orbit())
    sig_fit = null_fits[0].sigma
    np.testing.assert_allclose(sig_fit, b.sigma, rtol=1e-3)  # same Jacobian near truth
    d = np.array([f.delta for f in null_fits])
    # scatter of 50 draws: each sigma's sampling error is 1/sqrt(2*49) = 10 %; 3.5 sigma
    ratio = d.std(axis=0, ddof=1) / b.sigma
    assert np.all(np.abs(ratio - 1.0) < 0.35), ratio


def test_change_at_the_5_sigma_threshold_is_detected():
    obs = D.observations(None, noise=NoiseModel.paper_baseline(), seed=0)
    b = change_bound(obs, gm=S.GM, t_c=T_C, truth=_truth_x(obs), orbit=D.truth_orbit())
    g = np.array(DN) / np.linalg.norm(DN)           # the change's direction
    a5 = 5.0 * b.directed_sigma(g)               # the map's threshold along g
    dN = tuple(a5 * g)
    fits = _noisy_fits((T_C, dN, (0.0, 0.0, 0.0)), 50, 2000)
    z = np.array([f.directed(g)["z"] for f in fits])
    # the directed statistic at a 5 sigma change is N(5, 1): detection at the 3-sigma
    # false-alarm level (z > 3, p = 1.3e-3) expected in 97.7 % of draws; done-when >= 90 %
    assert np.mean(z > 3.0) >= 0.90
    assert abs(z.mean() - 5.0) < 3.0 / np.sqrt(50) * 1.2  # mean of N(5, 1) over 50, 3.6 sigma


def test_rigid_batch_flags_a_change_at_the_maps_size():
    import warnings

    from flybyinv.invert import BatchOptions
    from flybyinv.invert.common.trust import STATUS_MASS_CHANGE
    from flybyinv.invert.inertia.batch import batch
    from flybyinv.invert.inertia.change_bound import P_FLAG
    grid = T_C + np.array([-3600.0, 0.0, 3600.0])
    obs = D.observations(None, noise=NoiseModel.paper_baseline(), seed=0)
    b = change_bound(obs, gm=S.GM, t_c=T_C, truth=_truth_x(obs), orbit=D.truth_orbit())
    g = np.array(DN) / np.linalg.norm(DN)
    # the map's size for an unknown change on this grid: 90 % power at the flag's p
    a = b.omnibus_threshold(g, p=P_FLAG, power=0.9, n_times=grid.size)
    kw = {"gm": S.GM, "options": BatchOptions(orbit=D.truth_orbit(), moments3=False,
                                              mass_change_check=tuple(grid))}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = batch(D.observations((T_C, tuple(a * g), (0.0, 0.0, 0.0)),
                                   noise=NoiseModel.paper_baseline(), seed=7), **kw)
        quiet = batch(D.observations(None, noise=NoiseModel.paper_baseline(), seed=7), **kw)
    assert est.status == STATUS_MASS_CHANGE < 0
    assert "change in the mass distribution" in est.message
    assert "not a missing torque term" in est.message
    assert est.meta["mass_change_check"]["t_c_best_s"] == T_C
    assert quiet.status > 0 and not quiet.meta["mass_change_check"]["significant"]
