"""The batch attitude fit's sampler (issue 18 item 3): seeded, started from the LS solution.

AIME's geometry (``aime-reference-asymmetric``), 45 attitude and angular-velocity samples at 240 s
around perigee with the paper's baseline noise, orbit given, degree-2 torque (11 unknowns). One
likelihood evaluation is one propagation (~3-8 ms here), so a converged chain (50 tau, tau ~ 20
steps, 24 walkers: ~25,000 evaluations) is a benchmark (bench/bench_aime.py --batch), not a unit
test; the test runs a short chain and asserts what it can: the likelihood is the fit's, the
sampler is seeded and says it has not converged.
"""

import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.common.validate import observation_window
from flybyinv.invert.inertia.batch_posterior import sample_batch
from flybyinv.observe import NoiseModel, observe
from flybyinv.scenarios import load_scenario
from flybyinv.scenarios.simulate import build_scenario_body
from flybyinv.studies.aime import aime_case

WINDOW = (44160.0, 54720.0)


@pytest.fixture(scope="module")
def data():
    run = aime_case("asymmetric")
    traj = run["trajectory"]
    body = build_scenario_body(load_scenario(run["scenario"]))
    obs = observe(traj, body.com_offset, cadence=240.0, window=WINDOW,
                  noise=NoiseModel.paper_baseline(), rng=3, meta={"gm": run["gm"]})
    win = observation_window(obs, None)
    i0 = round(WINDOW[0] / 120.0)
    orbit = {"r0": np.asarray(traj.r_c[i0]), "v0": np.asarray(traj.v_c[i0]), "t0": win.t[0]}
    return win, orbit, run["gm"]


@pytest.fixture(scope="module")
def short(data):
    win, orbit, gm = data
    return sample_batch(win, gm=gm, rng=5, orbit=orbit,
                        sampler_options={"max_steps": 60, "block": 30})


def test_short_chain_starts_from_the_fit_and_says_not_converged(short):
    assert short.estimate.status == 1, short.estimate.message
    assert len(short.names) == 11 and short.x.shape == (11,)
    # the sampled likelihood is the fit's: ln L(x_LS) = -chi2 / 2 (same residuals, same grid;
    # 1e-9 relative: rounding of the two residual paths)
    assert short.log_likelihood(short.x) == pytest.approx(-0.5 * short.estimate.fitness, rel=1e-9)
    assert short.status == -1 and "not converged" in short.message
    assert "autocorrelation" in short.message
    # walkers start from N(x_LS, cov): after 60 steps the spread is still that Gaussian's
    # (1440 samples of 24 walkers; a factor 2 either way is far outside their sampling error)
    ratio = short.posterior.std / short.sigma
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_same_seed_same_chain_and_bad_input(data, short):
    win, orbit, gm = data
    again = sample_batch(win, gm=gm, rng=5, orbit=orbit,
                         sampler_options={"max_steps": 60, "block": 30})
    assert np.array_equal(again.posterior.samples, short.posterior.samples)
    with pytest.raises(EstimationError, match="method"):
        sample_batch(win, gm=gm, rng=1, orbit=orbit, method="hmc")
    with pytest.raises(EstimationError, match="rng"):
        sample_batch(win, gm=gm, orbit=orbit)
    with pytest.raises(EstimationError, match="fit_options"):
        sample_batch(win, gm=gm, rng=1, orbit=orbit, fit_options={"bogus": 1})
