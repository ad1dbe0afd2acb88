"""Estimates that say when not to trust them (issue 7 items 1-4, 8): search-box bounds, the
model-adequacy test (false-alarm and detection rates), the torque degree, and the paper's COM fit
on its checked surrogate objective."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).parents[1]))  # _synthetic.py

import _synthetic as S

import flybyinv.invert as inv
from flybyinv.body.mass_model import normalised_ratios
from flybyinv.errors import EstimateWarning, ObservabilityWarning
from flybyinv.invert.common.adequacy import P_MODEL, ModelErrorWarning, fit_statistics
from flybyinv.invert.common.trust import STATUS_AT_BOUND, STATUS_MODEL_REJECTED
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.offset.kepler_fit import KeplerFit, PolynomialKeplerFit
from flybyinv.observe import NoiseModel, observe

GM = S.GM


def _elongated_inertia():
    """Principal moments 1 : 3.1 : 3.2 (a ~3 : 1 prolate body along x), frame tilted 0.03 rad."""
    P = Rotation.from_rotvec([0.03, -0.02, 0.025]).as_matrix()
    return 1.0e17 * P @ np.diag([1.0, 3.1, 3.2]) @ P.T


@pytest.fixture(scope="module")
def elongated():
    I = _elongated_inertia()
    return S.simulate(np.arange(0.0, 8000.0 + 1.0, 5.0), inertia=I, t_before=4000.0), I


def test_elongated_body_is_recovered_by_the_physical_box(elongated):
    obs, I = elongated
    truth = normalised_ratios(I)
    assert truth[0] > 3.0 and truth[1] > 3.0  # outside the paper's (1/3, 3) box
    est = inv.invert_inertia(obs, truth=I, rng=0, com_offset=S.COM)
    assert est.success and est.meta["bound_hits"] == []
    # noise-free, matching model: PSO convergence only (observed ~1e-10)
    assert np.max(np.abs(est.errors)) < 1e-6


def test_a_solution_on_the_box_edge_fails_loudly(elongated):
    obs, I = elongated
    with pytest.warns(EstimateWarning, match=r"I(yy|zz)/Ixx = 3 at the upper bound 3 of the search box"):
        est = inv.invert_inertia(obs, truth=I, rng=0, com_offset=S.COM,
                                 diag_bounds=(1.0 / 3.0, 3.0))
    assert est.status == STATUS_AT_BOUND and not est.success
    assert est.message == inv.INERTIA_STATUS[STATUS_AT_BOUND]
    d = est.to_dict()
    assert d["success"] is False and d["flags"][0]["status"] == STATUS_AT_BOUND
    assert d["torque_degree"] == 2


def test_offset_outside_its_box_fails_loudly():
    obs = S.with_noise(S.simulate(np.arange(0.0, 4000.0 + 1.0, 20.0), t_before=2000.0), 0)
    box = np.array([[30.0, 100.0], [-50.0, 50.0], [-50.0, 50.0]])  # truth rho_x = 20 m outside
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservabilityWarning)
        with pytest.warns(EstimateWarning, match="rho_x = 30 at the lower bound 30"):
            est = inv.invert_com_offset(obs, bounds=box, rng=0, max_iter=300)
    # a 4000 s arc is also status -2 (not observable: the paper's own check); an earlier
    # negative status is kept and the bound is recorded as a flag
    assert not est.success and est.flags[0]["status"] == STATUS_AT_BOUND


# ----------------------------------------------------------------- the paper's COM objective

@pytest.fixture(scope="module")
def com_case():
    return S.with_noise(S.simulate(np.arange(0.0, 20000.0 + 1.0, 10.0), t_before=10000.0), 4)


def test_surrogate_is_the_paper_objective(com_case):
    win = observation_window(com_case, None)
    box = np.array([[-120.0, 120.0], [-250.0, 250.0], [-170.0, 170.0]])
    exact = KeplerFit(win.t, win.r_o, win.v_o, win.q, win.omega, GM)
    poly = PolynomialKeplerFit(exact, box)
    X = box[:, 0] + np.random.default_rng(5).random((40, 3)) * (box[:, 1] - box[:, 0])
    je, jp = exact(X), poly(X)
    # agreement 1e-7 relative over the box (observed ~1e-9: the interpolant's remainder and the
    # exact objective's rounding; the check in paper_pso uses the same bound)
    np.testing.assert_allclose(jp, je, rtol=1e-7)
    fast = inv.invert_com_offset(com_case, bounds=box, rng=1)
    slow = inv.invert_com_offset(com_case, bounds=box, rng=1, objective="exact")
    assert fast.meta["objective"].startswith("cubic surrogate")
    assert slow.meta["objective"] == "exact"
    # same minimum of Eq. 16 up to the PSO's own convergence (ftol 1e-12 over 100 iterations)
    assert abs(fast.fitness - slow.fitness) <= 1e-8 * slow.fitness
    assert np.max(np.abs(fast.x - slow.x)) < 0.05  # m, against ~m-level scatter


def test_noise_free_data_use_the_exact_objective():
    obs = S.simulate(np.arange(0.0, 4000.0 + 1.0, 20.0), t_before=2000.0)
    est = inv.invert_com_offset(obs, bounds=np.array([[-120.0, 120.0]] * 3), rng=0,
                                max_iter=100)
    assert est.meta["objective"] == "exact"  # no statistical scale for the surrogate check


# ----------------------------------------------------------------- model adequacy

def test_adequacy_false_alarm_and_detection_rates():
    # white residuals (model-matched): each of the two tests rejects at P_MODEL, so the
    # false-alarm rate is ~2 P_MODEL = 2e-3; 4000 fits resolve it to +-7e-4 (1 sigma)
    rng = np.random.default_rng(0)
    n, d = 2000, 6
    alarms = sum(fit_statistics(rng.normal(size=(n, d)), 11)["model_error_suspected"]
                 for _ in range(4000))
    assert alarms / 4000 < 5 * P_MODEL
    # a smooth residual (a missing torque near perigee: a Gaussian bump of 4 sigma x 100 samples
    # in one component) is found every time
    t = np.arange(n)
    bump = 4.0 * np.exp(-0.5 * ((t - n / 2) / 50.0) ** 2)
    hits = 0
    for _ in range(200):
        w = rng.normal(size=(n, d))
        w[:, 2] += bump
        hits += fit_statistics(w, 11)["model_error_suspected"]
    assert hits == 200


@pytest.fixture(scope="module")
def rubble_perigee(rubble):
    sim, tp = rubble
    b = NoiseModel.paper_baseline()
    quiet = NoiseModel(position=b.position * 0.01, velocity=b.velocity * 0.01,
                       attitude=b.attitude * 0.01, angular_velocity=b.angular_velocity * 0.01)
    obs = {name: observe(sim.trajectory, sim.body.com_offset, window=(tp - w, tp + w),
                         noise=noise, rng=3, meta={"gm": GM})
           for name, w, noise in (("baseline", 1.0e4, b), ("quiet", 4.0e3, quiet))}
    return sim, obs


@pytest.mark.parametrize("method, case", [("batch", "baseline"), ("integral", "quiet")])
def test_missing_degree3_torque_near_perigee_is_flagged(rubble_perigee, method, case):
    # rubble-pile Apophis (|T3/Ixx| ~ 10 m), degree-3 moments left out near perigee: observed
    # biases 15-70 sigma (batch, baseline noise) and 12-41 sigma (integral, noise x 0.01)
    sim, obs = rubble_perigee
    with pytest.warns(ModelErrorWarning, match="moments3=True"):
        est = inv.invert_inertia(obs[case], method=method, moments3=False, truth=sim.body)
    assert est.status == STATUS_MODEL_REJECTED and not est.success
    assert est.torque_degree == 2


def test_batch_default_fits_the_octupole_when_the_data_see_it(rubble_perigee):
    sim, obs = rubble_perigee
    with warnings.catch_warnings():
        warnings.simplefilter("error", EstimateWarning)
        est = inv.invert_inertia(obs["baseline"], method="batch", truth=sim.body)
    assert est.torque_degree == 3 and est.meta["torque_degree_rule"]["kept"]
    truth = np.array(sim.body.normalised_ratios)
    z = (np.asarray(est.x) - truth) / np.sqrt(np.diag(est.covariance))
    assert np.all(np.abs(z) < 3.5), z  # observed |z| <= 2.0 (15-70 sigma with moments off)


def test_batch_default_keeps_degree_2_for_a_body_without_octupole():
    obs = S.with_noise(S.simulate(np.arange(0.0, 1000.0 + 1.0, 10.0), t_before=500.0), 7)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = inv.invert_inertia(obs, method="batch")
    # ellipsoid: T3 = 0; the significance test keeps the moments in ~0.1 % of draws
    assert est.torque_degree == 2 and not est.meta["torque_degree_rule"]["kept"]


# ----------------------------------------------------------------- predicted bias (600 s cadence)

@pytest.fixture(scope="module")
def sparse(rubble):
    sim, _ = rubble
    return sim, observe(sim.trajectory, sim.body.com_offset, window=(2.0e4, 1.2e5),
                        cadence=600.0, noise=NoiseModel.paper_baseline(), rng=2,
                        meta={"gm": GM})


def test_integral_quadrature_bias_at_sparse_cadence_fails_loudly(sparse):
    # one observation per 600 s across perigee: Simpson's error biases the ratios by 5-11 sigma
    # (20 draws, docs/method-notes.md); the Richardson estimate flags it (status -6)
    sim, obs = sparse
    with pytest.warns(EstimateWarning, match="quadrature"):
        est = inv.invert_inertia(obs, method="integral", truth=sim.body)
    assert est.status == -6 and not est.success
    assert max(est.meta["bias_over_sigma"]) > 0.3


def test_linear_truncation_enters_the_error_bar_at_sparse_cadence(sparse):
    sim, obs = sparse
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = inv.invert_inertia(obs, method="linear", truth=sim.body)
    assert est.meta["systematics_in_covariance"]
    sig, sig_noise = np.array(est.meta["sigma"]), np.array(est.meta["sigma_noise_only"])
    # the stencil truncation is several noise sigmas here (the 4-10 sigma bias)
    assert np.all(sig >= sig_noise) and np.max(sig / sig_noise) > 2.0
