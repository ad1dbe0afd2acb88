"""Steps from the dynamics with dense output (issue 9, Speed): the propagation and the batch fit
against the samples' 5 s grid."""

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.core.invert.attitude_batch import propagate_attitude
from flybyinv.core.observe.observables import quat_multiply_many, quats_to_rotvecs
from flybyinv.errors import EstimationError
from flybyinv.invert import BatchOptions
from flybyinv.invert import moments3 as M3
from flybyinv.invert.attitude import AttitudeArc, checked_arc, graded_steps
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.common.wls import inertia_matrix, that_vector
from flybyinv.invert.inertia.batch import batch
from flybyinv.observe import NoiseModel, observe

GM = 3.986004418e14


def _case(sim, tp, half=1.0e4):
    """Truth start state, samples and the propagation inputs on perigee +- ``half`` s."""
    obs = observe(sim.trajectory, sim.body.com_offset, window=(tp - half, tp + half),
                  noise=NoiseModel.none(), rng=0, meta={"gm": GM})
    win = observation_window(obs, None)
    tr = sim.trajectory
    i = int(np.argmin(np.abs(np.asarray(tr.t) - win.t[0])))
    orbit = (np.array(tr.r_c[i]), np.array(tr.v_c[i]), win.t[0])
    u = M3.observable_basis().T @ M3.normalised_moments3(sim.body)
    Z0 = np.zeros((6, 18 + 6))
    Z0[0:3, 0:3] = np.eye(3)
    Z0[3:6, 3:6] = np.eye(3)
    return win, orbit, (win.q[0], win.omega[0], np.array(sim.body.normalised_ratios), u), Z0


def _whitened(q_a, w_a, q_b, w_b, s_att, s_w):
    dq = quat_multiply_many(q_a * np.array([1.0, -1.0, -1.0, -1.0]), np.ascontiguousarray(q_b))
    return np.concatenate([quats_to_rotvecs(dq) / s_att, (w_a - w_b) / s_w], axis=1)


def test_sample_grid_through_the_dense_kernel_is_the_old_kernel_bit_for_bit(rubble):
    sim, tp = rubble
    win, orbit, (q0, w0, ratios, u), Z0 = _case(sim, tp, 2000.0)
    arc = AttitudeArc(win.t, orbit, GM, max_step=5.0, orbit_columns=True)
    q, w, Z = arc.propagate(q0, w0, ratios, u, Z0, orbit=True)
    B3 = M3.observable_basis()
    ref = propagate_attitude(arc.node_t, arc.node_r, arc.node_dr, 2 * np.arange(win.t.size),
                             q0, w0, Z0, inertia_matrix(ratios), that_vector(ratios, B3 @ u), 3,
                             B3, 7, GM, True, arc.node_H)
    assert np.array_equal(q, ref[0]) and np.array_equal(w, ref[1]) and np.array_equal(Z, ref[2])


def test_dense_output_agrees_with_the_cadence_steps_and_its_error_estimate(rubble):
    """Graded steps (up to ~170 s across perigee) against RK4 at the 5 s cadence on perigee
    +- 1e4 s (4001 samples), the samples between the nodes by Hermite interpolation."""
    sim, tp = rubble
    win, orbit, state, Z0 = _case(sim, tp)
    q0, w0, ratios, u = state
    ref = AttitudeArc(win.t, orbit, GM, max_step=5.0, orbit_columns=True)
    q_r, w_r, Z_r = ref.propagate(q0, w0, ratios, u, Z0, orbit=True)
    w_max = float(np.max(np.linalg.norm(win.omega, axis=1)))
    bounds = graded_steps(win.t, orbit, GM, w_max, kappa=0.005)
    arc = AttitudeArc(win.t, orbit, GM, max_step=np.inf, orbit_columns=True, step=bounds)
    assert arc.node_t.size < 0.2 * ref.node_t.size  # > 5x fewer RK4 steps
    q, w, Z = arc.propagate(q0, w0, ratios, u, Z0, orbit=True)
    # RK4 + Hermite errors ~ h^4: measured 3e-12 rad and 3e-11 relative omega at kappa 0.005;
    # the bounds are ~30x those, 1e-6 and 1e-2 of the paper's baseline sigmas (1e-4 rad, 1e-7
    # relative): a grid that broke the dense output (wrong node, wrong theta) fails by orders
    e_att = np.max(np.abs(quats_to_rotvecs(quat_multiply_many(
        q * np.array([1.0, -1.0, -1.0, -1.0]), q_r))))
    e_w = np.max(np.abs(w - w_r)) / w_max
    assert e_att < 1e-10 and e_w < 1e-9
    # sensitivities (the Jacobian): each column to 1e-6 of its size (measured ~1e-9)
    scale = np.abs(Z_r).max(axis=(0, 1))
    assert np.all(np.abs(Z - Z_r).max(axis=(0, 1)) < 1e-6 * scale)
    # the a-posteriori estimate (step halving) is the true error within a factor 2, and the
    # grid it picks keeps the whitened error below its tolerance
    s_att = np.full(win.q[:, 1:].shape, 1e-4)
    s_w = np.repeat(1e-7 * np.linalg.norm(win.omega, axis=1)[:, None], 3, axis=1)
    picked, info = checked_arc(win.t, orbit, GM, state, s_att, s_w, omega_max=w_max)
    assert picked.dense and info["error_norm"] <= 0.01
    q_p, w_p, _ = picked.propagate(q0, w0, ratios, u, Z0[:, :18])
    true_norm = float(np.linalg.norm(_whitened(q_p, w_p, q_r, w_r, s_att, s_w)))
    assert 0.5 < info["error_norm"] / true_norm < 2.0, (info, true_norm)


def test_bad_step_boundaries_are_refused(rubble):
    sim, tp = rubble
    win, orbit, _, _ = _case(sim, tp, 200.0)
    with pytest.raises(EstimationError, match="`step` boundaries"):
        AttitudeArc(win.t, orbit, GM, step=np.array([win.t[0], win.t[0]]))
    obs = observe(sim.trajectory, sim.body.com_offset, window=(tp - 200.0, tp + 200.0),
                  meta={"gm": GM})
    for bad, name in (({"step_tol": 0.0}, "step_tol"), ({"start_stride": 0}, "start_stride"),
                      ({"dense": "yes"}, "dense"), ({"share_start": 1}, "share_start")):
        with pytest.raises(EstimationError, match=f"`{name}`"):
            inv.invert_inertia(obs, method="batch", **bad)


def test_noise_free_or_very_precise_data_keep_the_sample_grid(rubble):
    sim, tp = rubble
    win, orbit, state, _ = _case(sim, tp, 2000.0)
    tiny = np.full((win.t.size, 3), 1e-15)
    arc, info = checked_arc(win.t, orbit, GM, state, tiny, tiny * 1e-5,
                            omega_max=float(np.max(np.linalg.norm(win.omega, axis=1))))
    assert not arc.dense and info["kappa"] is None and arc.step == pytest.approx(5.0)


@pytest.mark.parametrize("window, degree, start", [
    ((-4000.0, 4000.0), 3, "linear (closed form)"),  # across perigee: the octupole is kept
    ((-2.0e4, -1.0e4), 2, "degree-3 fit (shared start)"),  # inbound: the degree-2 refit
])
def test_fast_batch_matches_the_old_path_within_a_small_fraction_of_sigma(rubble, window,
                                                                           degree, start):
    """Seeded baseline-noise draws: the fast path (graded steps, shared start) and the old one
    (5 s grid, two closed-form starts) converge to the same minimum; the step rule bounds the
    shift by 0.01 sigma (measured <= 5e-4), the issue's requirement is < 0.05 sigma."""
    sim, tp = rubble
    obs = observe(sim.trajectory, sim.body.com_offset, window=(tp + window[0], tp + window[1]),
                  noise=NoiseModel.paper_baseline(), rng=11, meta={"gm": GM})
    win = observation_window(obs, None)
    truth = np.array(sim.body.normalised_ratios)
    fast = batch(win, gm=GM, truth=truth)
    old = batch(win, gm=GM, truth=truth,
                options=BatchOptions(dense=False, max_step=5.0, share_start=False, start_stride=1))
    assert fast.meta["dense_output"] and not old.meta["dense_output"]
    assert fast.meta["step_grid"]["steps"] < win.t.size / 4
    assert fast.torque_degree == old.torque_degree == degree
    assert fast.meta["start"] == start
    sig = np.sqrt(np.diag(old.covariance))
    assert np.max(np.abs(fast.x - old.x) / sig) < 0.05
    np.testing.assert_allclose(np.sqrt(np.diag(fast.covariance)), sig, rtol=1e-3)


@pytest.mark.parametrize("spin, perigee, cadence, span", [
    (8.7e-4, 2.0e7, 10.0, 6000.0),  # 2 h period, perigee at 20,000 km
    (5.82e-5, 3.8e7, 60.0, 40000.0),  # coarse tracking: 60 s samples (old grid: 5 s steps)
    (3.0e-3, 3.8e7, 2.0, 3000.0),  # 35 min period, dense sampling
])
def test_fast_path_on_other_bodies_spins_and_tracking(spin, perigee, cadence, span):
    """Geometries and spins none of the rule's constants were measured on (tilted ellipsoid,
    scipy DOP853 truth, perigee mid-arc, baseline noise): same minimum to < 0.05 sigma."""
    t = np.arange(0.0, span + 1e-9, cadence)
    w0 = spin * np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])
    r0, v0 = S.perigee_state(span / 2, perigee=perigee)
    obs = S.with_noise(S.simulate(t, omega0=w0, r0=r0, v0=v0), 3)
    fast = inv.invert_inertia(obs, method="batch")
    old = inv.invert_inertia(obs, method="batch", dense=False, max_step=5.0, share_start=False,
                             start_stride=1)
    assert fast.status == old.status == 1 and fast.meta["dense_output"]
    # the check halves the steps until the whitened error is <= 0.01 (measured 1e-3 .. 4e-3)
    assert fast.meta["step_grid"]["error_norm"] <= 0.01
    sig = np.sqrt(np.diag(old.covariance))
    assert np.max(np.abs(fast.x - old.x) / sig) < 0.05  # measured <= 3.4e-4
