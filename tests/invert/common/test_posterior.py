"""Posterior samplers (issue 18 item 3): emcee and dynesty against the Gaussian and each other.

The 3-parameter AIME problem (gamma0, K22, K20; K3m held at 0) on a reduced arc (every 8th
2-minute sample to 70,000 s, RK4 480 s) so each sampler runs in ~20-30 s on one core. Tolerances
(the issue's): sampled std within 15 % of the Fisher sigma, MCMC and nested within 10 % of each
other; the sampling uncertainty of a std from n_eff >= 500 samples is <= 3 % (1/sqrt(2 n_eff)); MCMC vs nested: <= 4.5 %, so 10 % is 2.2 sigma of the pair at worst, 3 sigma as run (n_eff ~ 650, ~1000).
"""

import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.common.posterior import sample_mcmc, sample_nested
from flybyinv.invert.inertia.spin_sets import fit_spin
from flybyinv.studies.aime import aime_case, spin_data, truth_vector


@pytest.fixture(scope="module")
def small():
    run = aime_case("asymmetric")
    obs = spin_data(run, rng=11, stride=8, window=(0.0, 70000.0))
    return run, obs


KW = {"parameters": "aime-k2", "max_step": 480.0}


@pytest.fixture(scope="module")
def mcmc(small):
    run, obs = small
    return fit_spin(obs, run["spin0"], truth_vector(run, "aime-k2"), method="mcmc", rng=1,
                    sampler_options={"n_walkers": 12, "block": 100}, **KW)


def test_mcmc_matches_fisher(mcmc):
    assert mcmc.status == 1, mcmc.message
    p = mcmc.posterior
    assert p.n_eff > 500 and p.meta["n_steps"] >= 50 * np.max(p.tau)
    sig = np.array([mcmc.sigma[n] for n in mcmc.names])
    assert np.allclose(p.std / sig, 1, atol=0.15)
    # the mean sits on the LS solution: |shift| < 5 sigma / sqrt(n_eff) < 0.3 sigma
    assert np.all(np.abs(p.mean - mcmc.x) < 0.3 * sig)
    # a near-Gaussian problem: the comparison finds no difference at 4 sigma
    cmp = p.compare_gaussian(mcmc.x, mcmc.covariance, n_sigma=4.0)
    assert not np.any(cmp["differs"]), cmp


def test_nested_matches_fisher_and_mcmc(small, mcmc):
    run, obs = small
    ns = fit_spin(obs, run["spin0"], truth_vector(run, "aime-k2"), method="nested", rng=2,
                  sampler_options={"nlive": 200}, **KW)
    assert ns.status == 1, ns.message
    p = ns.posterior
    assert p.n_eff > 300
    sig = np.array([ns.sigma[n] for n in ns.names])
    assert np.allclose(p.std / sig, 1, atol=0.15)
    assert np.allclose(p.std / mcmc.posterior.std, 1, atol=0.10)
    assert np.isfinite(p.log_evidence) and p.log_evidence_err < 1.0


def test_convergence_rule_is_checked(small):
    run, obs = small
    f = fit_spin(obs, run["spin0"], truth_vector(run, "aime-k2"), method="mcmc", rng=3, **KW,
                 sampler_options={"max_steps": 40, "block": 20})
    assert f.status == -1 and "not converged" in f.message and "autocorrelation" in f.message


def test_samplers_are_seeded_and_refuse_bad_input():
    cov = np.diag([1e-4, 4e-4])
    x0 = np.array([1.0, -2.0])
    ci = np.linalg.inv(cov)

    def lp(x):
        return -0.5 * (x - x0) @ ci @ (x - x0)

    a = sample_mcmc(lp, x0, cov, rng=7, max_steps=400)
    b = sample_mcmc(lp, x0, cov, rng=7, max_steps=400)
    assert np.array_equal(a.samples, b.samples)
    with pytest.raises(EstimationError, match="rng"):
        sample_mcmc(lp, x0, cov)
    with pytest.raises(EstimationError, match="cov"):
        sample_nested(lp, x0, np.zeros((2, 2)), rng=1)
    # a Gaussian's evidence over a known box: ln Z = ln((2 pi)^(d/2) |C|^(1/2) / V) (+- 3 err)
    n = sample_nested(lp, x0, cov, rng=5, nlive=200)
    exact = np.log(2 * np.pi) + 0.5 * np.log(np.linalg.det(cov)) - n.meta["log_prior_volume"]
    assert abs(n.log_evidence - exact) < 3 * n.log_evidence_err + 0.05
