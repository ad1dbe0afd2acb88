"""Centre of mass with the initial state estimated ("joint", issue 4 item 5)."""

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.errors import EstimationError, ObservabilityWarning
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.offset.joint import joint, paper_objective_lsq
from flybyinv.invert.orbit import joint_fit, orbit_stm
from flybyinv.observe import NoiseModel, observe

GM = S.GM
BOX = np.array([[-300.0, 300.0], [-150.0, 150.0], [-120.0, 120.0]])


def _obs(sim, window, noise=None, seed=0, cadence=None):
    return observe(sim.trajectory, sim.body.com_offset, window=window, cadence=cadence,
                   noise=NoiseModel.none() if noise is None else noise, rng=seed,
                   meta={"gm": GM})


def test_state_transition_matrix_against_kepler_differences():
    from flybyinv.core.kepler import kepler_propagate
    r0, v0 = S.perigee_state(3.0e4)
    dt = np.linspace(0.0, 6.0e4, 301)
    r, _, Phi = orbit_stm(r0, v0, dt, GM, central=True)
    r_ref, _ = kepler_propagate(r0, v0, dt, GM)
    # same universal-variable solution, warm-started: agreement to ~1e-13 relative
    np.testing.assert_allclose(r, r_ref, rtol=0, atol=1e-12 * np.abs(r_ref).max())
    e = np.zeros(3)
    e[1] = 10.0
    rp, _ = kepler_propagate(r0 + e, v0, dt, GM)
    rm, _ = kepler_propagate(r0 - e, v0, dt, GM)
    # a 10 m step: the linear map holds to ~1e-6 of the column
    np.testing.assert_allclose((rp - rm) / 20.0, Phi[:, 0:3, 1], atol=1e-5)


def test_noise_free_offset_to_a_millimetre(rubble):
    sim, tp = rubble
    win = observation_window(_obs(sim, (tp - 2.0e4, tp + 2.0e4)), None)
    est = joint(win, gm=GM, bounds=BOX, truth=sim.body.com_offset)
    # done-when: <= 1e-3 m (the Keplerian model ignores the body's quadrupole force on the
    # orbit; observed ~5e-5 m)
    assert est.success and np.all(np.abs(est.errors) < 1e-3), est.errors
    tr = sim.trajectory
    i = int(np.argmin(np.abs(np.asarray(tr.t) - win.t[0])))
    np.testing.assert_allclose(est.meta["initial_state"][:3], tr.r_c[i], rtol=0, atol=1e-2)
    assert np.array(est.meta["covariance_full"]).shape == (9, 9)


@pytest.mark.parametrize("cadence, n_draws, window", [(5.0, 10, 1.0e4), (600.0, 24, 5.0e4)])
def test_scatter_matches_formal_sigma(rubble, cadence, n_draws, window):
    sim, tp = rubble
    c = np.array(sim.body.com_offset)
    err, sig = [], []
    for seed in range(n_draws):
        win = observation_window(_obs(sim, (tp - window, tp + window),
                                      NoiseModel.paper_baseline(), seed, cadence), None)
        est = joint(win, gm=GM, bounds=BOX)
        err.append(est.x - c)
        sig.append(np.sqrt(np.diag(est.covariance)))
    err, sig = np.array(err), np.mean(sig, axis=0)
    ratio = err.std(axis=0, ddof=1) / sig
    # 10 (24) draws: the sample std scatters by ~24 % (15 %): bands of ~2.5 sigma
    lo, hi = (0.45, 1.6) if n_draws < 20 else (0.6, 1.4)
    assert np.all((ratio > lo) & (ratio < hi)), ratio
    if cadence == 600.0:  # done-when at one observation per 10 minutes over 1e5 s: <= 3 m
        assert np.all(np.sqrt(np.mean(err ** 2, axis=0)) < 3.0)


def test_paper_objective_least_squares_is_the_pso_minimum(rubble):
    sim, _ = rubble
    obs = _obs(sim, (0.0, 4000.0), NoiseModel.paper_baseline(), 1, cadence=20.0)
    win = observation_window(obs, None)
    _, J_ls = paper_objective_lsq(win, gm=GM, bounds=BOX)
    with pytest.warns(ObservabilityWarning):  # a 4000 s arc far out: the paper's own check
        est = inv.invert_com_offset(obs, bounds=BOX, method="paper-pso", rng=0, max_iter=400)
    # same objective (Eq. 16): the PSO cannot beat the least-squares minimum (up to its own
    # convergence, J within 1e-6 relative)
    assert est.fitness >= J_ls * (1 - 1e-6)


def test_non_rotating_body_offset_is_not_observable():
    # no rotation: R c is a constant vector; only the gravity gradient (a constant shift is not
    # a Kepler orbit) tells it from r_c(t0): ~1e-3 m of signal over 4000 s at 6e8 m, against
    # ~60 m position noise -> formal sigma far beyond the box: status -2
    t = np.arange(0.0, 4000.0 + 1.0, 20.0)
    clean = S.simulate(t, inertia=np.eye(3) * 1e15, omega0=np.zeros(3), t_before=1.0e5)
    obs = S.with_noise(clean, 0)
    with pytest.warns(ObservabilityWarning, match="not observable"):
        est = joint(observation_window(obs, None), gm=GM, bounds=BOX)
    assert est.status == -2


def test_front_end_joint_and_batch(rubble):
    sim, tp = rubble
    obs = _obs(sim, (tp - 4000.0, tp + 4000.0), NoiseModel.paper_baseline(), 2)
    j = inv.invert_com_offset(obs, bounds=sim.body, method="joint", truth=sim.body)
    b = inv.invert_com_offset(obs, bounds=sim.body, method="batch", truth=sim.body)
    assert j.method == "joint" and b.method == "batch"
    sj = np.sqrt(np.diag(j.covariance))
    # the fitted attitude changes the offset by far less than its sigma (attitude noise moves
    # R c by ~1e-4 rad x 13 m = 1 mm against metre-level sigmas)
    assert np.all(np.abs(b.x - j.x) < 0.05 * sj)
    assert np.all(np.abs(j.errors) < 5 * sj)
    pos_only = inv.invert_com_offset(obs, bounds=sim.body, method="joint", velocities=False)
    assert np.all(np.sqrt(np.diag(pos_only.covariance)) > sj)
    with pytest.raises(EstimationError, match="`std_max_frac`"):
        inv.invert_com_offset(obs, bounds=sim.body, method="joint", std_max_frac=-1.0)
    with pytest.raises(EstimationError, match="at least 4"):
        joint_fit(observation_window(_obs(sim, (0.0, 10.0)), None), gm=GM)
    # the batch offset's max_step: None (default, the checked graded steps) or seconds > 0
    for bad in (0.0, -5.0, float("inf"), True, "5"):
        with pytest.raises(EstimationError, match="`max_step`"):
            inv.invert_com_offset(obs, bounds=sim.body, method="batch", max_step=bad)
