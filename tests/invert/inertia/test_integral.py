"""Integral form of the Euler equation ("integral", issue 4 item 2)."""

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.body.mass_model import normalised_ratios
from flybyinv.errors import EstimationError, ObservabilityWarning
from flybyinv.invert import IntegralOptions
from flybyinv.invert import moments3 as M3
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.inertia.integral import integral, simpson_weights
from flybyinv.observe import observe

GM = S.GM


def test_simpson_weights_integrate_cubics_exactly():
    q = simpson_weights(8, 0.5)
    x = np.arange(9) * 0.5
    assert np.isclose(q @ (x ** 3 - 2 * x), 4.0 ** 4 / 4 - 4.0 ** 2)


def test_noise_free_matching_model(scipy_perigee):
    truth = normalised_ratios(S.ellipsoid_inertia())
    est = integral(observation_window(scipy_perigee, None), gm=GM, truth=truth,
                   options=IntegralOptions(com_offset=S.COM))
    # done-when bar for the closed forms: <= 1e-8 relative (Simpson error ~(h/tau)^4 / 180)
    assert est.success and np.all(np.abs(est.errors) < 1e-8), est.errors


def test_noise_free_degree4_truth_with_moments3():
    from flybyinv.dynamics import time_of_perigee
    from flybyinv.scenarios import load_scenario, simulate
    sc = load_scenario("paper-apophis-rubble-pile").replace(
        body={"n_points": 5000}, propagation={"duration": 1.12e5},
        observation={"window": [0.0, 1.12e5]})
    sim = simulate(sc)
    tp = 5.0 * round(time_of_perigee(np.array(sim.trajectory.r_c[0]),
                                     np.array(sim.trajectory.v_c[0]), GM) / 5.0)
    obs = observe(sim.trajectory, sim.body.com_offset, window=(tp - 1.0e4, tp + 1.0e4),
                  meta={"gm": GM})
    est = inv.invert_inertia(obs, method="integral", truth=sim.body, moments3=True,
                             moments3_truth=M3.normalised_moments3(sim.body))
    assert np.all(np.abs(est.errors) < 1e-8), est.errors
    assert est.meta["moments3"]["sigma"] is not None


def test_scatter_matches_formal_sigma(scipy_perigee):
    truth = normalised_ratios(S.ellipsoid_inertia())
    err, sig = [], []
    for seed in range(16):
        est = integral(observation_window(S.with_noise(scipy_perigee, seed), None), gm=GM,
                       options=IntegralOptions(com_offset=S.COM))
        err.append(est.x - truth)
        sig.append(np.sqrt(np.diag(est.covariance)))
    err = np.array(err)
    ratio = err.std(axis=0, ddof=1) / np.mean(sig, axis=0)
    # 16 draws: ~18 % scatter of the sample std, band of ~2.5 sigma
    assert np.all((ratio > 0.55) & (ratio < 1.6)), ratio


def test_sphere_not_observable_and_options(scipy_perigee):
    t = np.arange(0.0, 4000.0 + 1.0, 5.0)
    obs = S.with_noise(S.simulate(t, inertia=np.eye(3) * 1e15, t_before=2000.0), 0)
    with pytest.warns(ObservabilityWarning, match="not observable"):
        est = inv.invert_inertia(obs, method="integral", com_offset=S.COM)
    assert est.status == -1
    with pytest.raises(EstimationError, match="`window_intervals`"):
        inv.invert_inertia(scipy_perigee, method="integral", window_intervals=7)
    with pytest.raises(EstimationError, match="sub-windows"):
        inv.invert_inertia(scipy_perigee, method="integral", window_intervals=1600)


def test_offset_uncertainty_enters_the_covariance(scipy_perigee):
    """As for linear: the joint-fit offset error shifts every window's torque integral together
    (on the calibration harness it left the best-determined direction at scatter/sigma 1.40;
    0.90 with the consider term); a given bare vector is taken as exact."""
    import warnings
    obs = S.with_noise(scipy_perigee, 12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = inv.invert_inertia(obs, method="integral")
        given = inv.invert_inertia(obs, method="integral", com_offset=S.COM)
    cons = fit.meta["com_offset_consider"]
    assert cons is not None and all(s > 0 for s in cons["sigma_ratios_from_c"])
    assert given.meta["com_offset_consider"] is None
