"""Batch least squares of the attitude arc ("batch", issue 4 item 4)."""

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.errors import EstimationError, ObservabilityWarning
from flybyinv.invert import BatchOptions
from flybyinv.invert import moments3 as M3
from flybyinv.invert.attitude import AttitudeArc
from flybyinv.invert.common.adequacy import ModelErrorWarning
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.crb import cramer_rao_bound
from flybyinv.invert.inertia.batch import BatchProblem, batch
from flybyinv.invert.offset.joint import joint
from flybyinv.observe import NoiseModel, observe

GM = S.GM


def _obs(sim, window, noise=None, seed=0):
    return observe(sim.trajectory, sim.body.com_offset, window=window,
                   noise=NoiseModel.none() if noise is None else noise, rng=seed,
                   meta={"gm": GM})


def _truth_state(sim, t0):
    tr = sim.trajectory
    i = int(np.argmin(np.abs(np.asarray(tr.t) - t0)))
    return tr.r_c[i], tr.v_c[i]


def test_variational_jacobian_matches_finite_differences(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 1000.0, tp + 1000.0)), None)
    r0, v0 = _truth_state(sim, win.t[0])
    n = win.t.size
    arc = AttitudeArc(win.t, (r0, v0, win.t[0]), GM, orbit_columns=True)
    prob = BatchProblem(arc, win.q, win.omega, np.full((n, 3), 1e-4), np.full((n, 3), 1e-11),
                        win.q[0], 7)
    u = M3.observable_basis().T @ M3.normalised_moments3(sim.body)
    x = np.r_[0.0, 0.0, 0.0, win.omega[0], sim.body.normalised_ratios, u]
    _, J, _, _ = prob.evaluate(x, orbit=True)
    # central differences; steps chosen where the rounding (~1e-16 of the residual scale) and
    # the curvature are both below ~1e-5 of the column (observed 1e-6 .. 5e-5)
    steps = np.r_[[1e-6] * 3, [1e-11] * 3, [1e-7] * 5, [1.0] * 7]
    for j, h in enumerate(steps):
        e = np.zeros(x.size)
        e[j] = h
        fd = (prob.evaluate(x + e)[0] - prob.evaluate(x - e)[0]) / (2 * h)
        assert np.abs(fd - J[:, :, j]).max() < 2e-4 * np.abs(J[:, :, j]).max(), j


def test_noise_free_recovers_ratios_and_needs_moments3(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 1.0e4, tp + 1.0e4)), None)
    truth = np.array(sim.body.normalised_ratios)
    est = batch(win, gm=GM, truth=truth,
                options=BatchOptions(moments3=True,
                                     moments3_truth=M3.normalised_moments3(sim.body)))
    # done-when: <= 1e-8 relative with the matching model (observed ~1e-12)
    assert est.success and np.all(np.abs(est.errors) < 1e-8), est.errors
    no_m3 = batch(win, gm=GM, truth=truth, options=BatchOptions(moments3=False))
    assert np.max(np.abs(no_m3.errors)) > 1e-7  # the octupole model-error floor
    assert est.covariance.shape == (5, 5)


@pytest.fixture(scope="module")
def perigee_draws(rubble):
    """8 baseline-noise draws on perigee ± 1e4 s: joint orbit, batch with the octupole."""
    sim, tp = rubble
    truth = np.array(sim.body.normalised_ratios)
    box = np.array([[-300.0, 300.0]] * 3)
    out = []
    for seed in range(8):
        win = observation_window(_obs(sim, (tp - 1.0e4, tp + 1.0e4),
                                      NoiseModel.paper_baseline(), seed), None)
        orbit = joint(win, gm=GM, bounds=box)
        out.append(batch(win, gm=GM, truth=truth, options=BatchOptions(orbit=orbit, moments3=True)))
    return truth, out


def test_batch_scatter_matches_sigma_and_crb(rubble, perigee_draws):
    sim, tp = rubble
    truth, ests = perigee_draws
    err = np.array([e.x - truth for e in ests])
    sig = np.mean([np.sqrt(np.diag(e.covariance)) for e in ests], axis=0)
    ratio = err.std(axis=0, ddof=1) / sig
    # 8 draws: the sample std scatters by ~27 %; 0.4..1.8 is a ~2.5-sigma band (the study
    # checks 50 draws against 35 %)
    assert np.all((ratio > 0.4) & (ratio < 1.8)), ratio
    crb = cramer_rao_bound(sim, noise=NoiseModel.paper_baseline(),
                           window=(tp - 1.0e4, tp + 1.0e4), moments3=True)
    # the batch is efficient: its formal sigma (with the orbit as consider parameters) equals
    # the joint Cramér–Rao bound within a few per cent (same Fisher information, evaluated at
    # the estimate instead of the truth)
    np.testing.assert_allclose(sig, crb.ratios_sigma, rtol=0.1)
    assert all(e.meta["fit"]["chi2_reduced"] < 1.1 for e in ests)
    assert not any(e.meta["fit"]["model_error_suspected"] for e in ests)


def test_missing_octupole_is_flagged(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 1.5e4, tp + 1.5e4), NoiseModel.paper_baseline(),
                                  3), None)
    truth = np.array(sim.body.normalised_ratios)
    with pytest.warns(ModelErrorWarning, match="reject the model"):
        est = batch(win, gm=GM, truth=truth, options=BatchOptions(moments3=False))
    assert est.meta["fit"]["model_error_suspected"]
    # the bias it warns about: many formal sigmas
    assert np.max(np.abs(est.x - truth) / np.sqrt(np.diag(est.covariance))) > 5


def test_sphere_is_not_observable():
    t = np.arange(0.0, 2000.0 + 1.0, 5.0)
    clean = S.simulate(t, inertia=np.eye(3) * 1e15, t_before=1000.0)
    obs = S.with_noise(clean, 0)
    with pytest.warns(ObservabilityWarning, match="not observable"):
        est = inv.invert_inertia(obs, method="batch", start=np.array([1.0, 1.0, 0, 0, 0]))
    assert est.status == -1


def test_gaps_and_front_end(rubble):
    sim, tp = rubble
    obs = _obs(sim, (tp - 3000.0, tp + 3000.0), NoiseModel.paper_baseline(), 5)
    keep = np.ones(len(obs), bool)
    keep[200:400] = False  # a 1000 s gap: not uniform any more
    gappy = obs._take(keep)
    truth = np.array(sim.body.normalised_ratios)
    est = inv.invert_inertia(gappy, method="batch", truth=sim.body,
                             start=truth * (1 + 1e-5))
    assert est.success
    assert np.all(np.abs(est.x - truth) < 5 * np.sqrt(np.diag(est.covariance)))
    with pytest.raises(EstimationError, match="`max_step`"):
        inv.invert_inertia(obs, method="batch", max_step=0.0)
    with pytest.raises(EstimationError, match="`orbit`"):
        inv.invert_inertia(obs, method="batch", orbit={"r0": [1, 2, 3]})
    with pytest.raises(EstimationError, match="`start`"):
        inv.invert_inertia(obs, method="batch", start=[1.0, 2.0])


def test_shape_model_prior_on_the_octupole(rubble):
    sim, tp = rubble
    obs = _obs(sim, (tp - 4000.0, tp + 4000.0), NoiseModel.paper_baseline(), 6)
    m3 = M3.normalised_moments3(sim.body)
    free = inv.invert_inertia(obs, method="batch", moments3=True)
    tight = inv.invert_inertia(obs, method="batch", moments3=True, moments3_prior=(m3, 0.1))
    # a prior adds information: every ratio's sigma shrinks (towards the no-octupole bound)
    assert np.all(np.diag(tight.covariance) < np.diag(free.covariance))
    assert tight.meta["moments3_prior"]["sigma"] == [0.1] * 7
    with pytest.raises(EstimationError, match="`moments3_prior`"):
        inv.invert_inertia(obs, method="batch", moments3=True, moments3_prior=(m3[:3], 1.0))
