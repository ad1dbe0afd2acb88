"""The errors-in-variables bias of the paper's Euler-residual minimiser (issue 21): the
prediction of flybyinv.invert.inertia.euler_eiv against the mean over seeded noisy draws, for
two stencil steps."""

import warnings
from dataclasses import replace

import _synthetic as S
import numpy as np
import pytest

from flybyinv.body.mass_model import normalised_ratios
from flybyinv.invert import invert_inertia
from flybyinv.invert.inertia.euler_eiv import predicted_eiv_bias
from flybyinv.observe import NoiseModel
from flybyinv.observe.noise import apply_noise

TRUTH = normalised_ratios(S.ellipsoid_inertia())
NOISE = NoiseModel.paper_baseline()
N_DRAWS = 100
STEPS = (5.0, 20.0)  # the paper's adjacent samples, and four times that


@pytest.fixture(scope="module")
def far():
    """The paper's window far from Earth (6.2e8 -> 3.8e8 m inbound), 40,000 s at 5 s: 8001
    samples, noise-free (scipy fixture: independent of dynamics/)."""
    return S.simulate(np.arange(0.0, 40000.0 + 1.0, 5.0), t_before=100300.0)


def _exact(obs, step):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the status checks are not the subject here
        e = invert_inertia(obs, truth=TRUTH, gm=S.GM, search="exact",
                           diff_step=None if step == 5.0 else step)
    return np.asarray(e.x) - TRUTH


@pytest.fixture(scope="module")
def measured(far):
    """Errors of the exact minimiser (the swarm's target) over N_DRAWS seeded draws of the
    paper's baseline noise, both steps on the same draws; and the noise-free error."""
    errs = {s: [] for s in STEPS}
    for d in range(N_DRAWS):
        (r, v, q, w), (sr, sv, sa, sw) = apply_noise(NOISE, far.r_o, far.v_o, far.q, far.omega,
                                                     np.random.default_rng(2100 + d))
        obs = replace(far, r_o=r, v_o=v, q=q, omega=w, sigma_r=sr, sigma_v=sv, sigma_att=sa,
                      sigma_omega=sw)
        for s in STEPS:
            errs[s].append(_exact(obs, s))
    return {s: (np.array(e), _exact(far, s)) for s, e in errs.items()}


@pytest.mark.parametrize("step", STEPS)
def test_predicted_bias_is_the_measured_one(far, measured, step):
    E, floor = measured[step]
    bias = E.mean(axis=0) - floor          # the noise's part (the floor here is ~1e-12)
    se = E.std(axis=0, ddof=1) / np.sqrt(N_DRAWS)
    pred = predicted_eiv_bias(far, TRUTH, NOISE, gm=S.GM,
                              diff_step=None if step == 5.0 else step)
    # 100 draws: the standard error is 0.2 % (5 s) and 0.7 % (20 s) of the bias (observed:
    # 5 s, Izz/Ixx -1.1842e-3 +- 2.6e-6 against -1.1876e-3 predicted, z = 1.3; 20 s, -7.515e-5
    # +- 5.1e-7 against -7.486e-5, z = -0.6); the prediction must sit within 3 standard errors
    # in every ratio (the five move together along one direction of H: about one 3-sigma test
    # per step).
    assert np.all(np.abs(bias) > 50 * se)
    np.testing.assert_array_less(np.abs(bias - pred.bias), 3 * se)
    # the prediction is the large-sample one; the noise's share of the normal matrix, which
    # separates it from the first order, is small on this body (3.5e-3 at 5 s, 2e-4 at 20 s)
    assert pred.noise_share < 0.01


def test_the_bias_falls_as_the_square_of_the_step(far, measured):
    p5, p20 = (predicted_eiv_bias(far, TRUTH, NOISE, gm=S.GM, diff_step=s).bias
               for s in STEPS)
    # sum d^2 / h^2 scales as 1 / k^2: 16 from 5 s to 20 s, up to the noise's share of the
    # normal matrix (3.5e-3) and the gyroscopic term (1e-7)
    np.testing.assert_allclose(p5 / p20, 16.0, rtol=0.01)
    # and the test above can fail: the 5 s prediction is 15 biases away on the 20 s data
    E, floor = measured[20.0]
    se = E.std(axis=0, ddof=1) / np.sqrt(N_DRAWS)
    assert np.all(np.abs(E.mean(axis=0) - floor - p5) > 100 * se)


def test_a_smaller_noise_variance_predicts_a_proportionally_smaller_bias(far):
    # the vector-norm law has 1/3 of the per-component variance: 1/3 of the bias
    p = predicted_eiv_bias(far, TRUTH, NOISE, gm=S.GM)
    q = predicted_eiv_bias(far, TRUTH, replace(NOISE, angular_velocity_law="vector-norm"),
                           gm=S.GM)
    np.testing.assert_allclose(q.bias / p.bias, 1 / 3, rtol=0.01)
    assert np.max(np.abs(p.gyroscopic / p.derivative)) < 1e-5 and np.all(p.cross == 0)
