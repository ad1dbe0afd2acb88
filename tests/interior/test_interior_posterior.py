"""Interior posteriors beyond the Gaussian (issue 18 item 3): the lumpy model's trade-off.

AIME's test lump scaled to the built-in shape, radius free: the column-scaled Fisher matrix has
an eigenvalue ~5e-10 of its largest (docs/interior.md: radius against contrast and distance), so
the Gaussian ellipse reaches far outside what the model allows (lumps inside the shape, contrast
and radius within bounds). The sampled posterior is cut by that support: its marginals are
narrower than the Gaussian's by an order of magnitude -- the non-Gaussian shape the Fisher
matrix hides. The chain is short for a 60 s test (tau ~ 200 steps along the ridge), so the
sampler must say it has *not* converged; the truncation claim needs no convergence (a factor
> 2 on every walker's spread, measured ~20). Bayes factors: nested evidence on a 2-hypothesis
comparison with few free parameters.
"""

import warnings

import numpy as np
import pytest

from flybyinv.errors import InteriorError
from flybyinv.interior import bilobed, fit_hypothesis, homogeneous, lumps, simulated
from flybyinv.interior.posterior import compare_evidence, sample_hypothesis

SCALE = 225.0 / 1839.0
LUMP = {"x": 500 * SCALE, "y": 0.0, "z": 0.0, "radius": 300 * SCALE, "contrast": 0.5}


@pytest.fixture(scope="module")
def lumpy(ctx, cov):
    truth = lumps(1).with_fixed(**{f"lump1__{k}": v for k, v in LUMP.items()}).bind(ctx)
    data = simulated(truth.raw_moments([]), cov, rng=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_hypothesis(data, lumps(1), ctx, rng=0)
    return data, fit


def test_lumpy_posterior_is_cut_where_the_fisher_matrix_is_degenerate(ctx, lumpy):
    data, fit = lumpy
    bh = lumps(1).bind(ctx)
    J = data.whiten(bh.jacobian(fit.x, data.blocks))
    Js = J / np.linalg.norm(J, axis=0)
    w, V = np.linalg.eigh(Js.T @ Js)
    assert w[0] / w[-1] < 1e-8                       # the eigenvalues say: degenerate
    weak = int(np.argmax(np.abs(V[:, 0])))           # parameter leading the weakest direction
    # the Gaussian puts a large share of its mass where the model has none (seeded, 2000 draws:
    # a fraction's binomial sigma <= 1.1 %; measured 0.50). A Gaussian well inside the support
    # (sigma << distance to the bounds) would put < 1 % there: 0.25 is > 20 binomial sigma apart
    # from both, whichever local fit the multi-start returns.
    g = np.random.default_rng(0).multivariate_normal(fit.x, fit.covariance, 2000)
    outside = np.mean([bool(np.any(x < bh.lower) or np.any(x > bh.upper) or bh.violations(x))
                       for x in g])
    assert outside > 0.25
    hp = sample_hypothesis(data, lumps(1), ctx, rng=1, fit=fit,
                           sampler_options={"max_steps": 700, "block": 350})
    assert hp.status == -1 and "not converged" in hp.message   # the rule is checked
    ratio = hp.posterior.std / fit.sigma
    assert ratio[weak] < 0.5 and np.all(ratio < 0.5), ratio    # measured ~0.05
    assert hp.compare()["differs"][weak]


def test_evidence_of_a_hypothesis_without_parameters_and_bad_seed(ctx, cov):
    # hypotheses with free parameters: tests/interior/test_bayes_factor.py (one free contrast
    # each, ~5 s per hypothesis; each likelihood call is one exact-moment evaluation, ~10 ms)
    truth = bilobed().with_fixed(lobe__split=20.0, lobe__contrast=0.3).bind(ctx)
    data = simulated(truth.raw_moments([]), cov, rng=4)
    rows = compare_evidence(data, [homogeneous()], ctx, rng=9)
    assert rows[0]["ln_z"] == pytest.approx(-0.5 * rows[0]["chi2"], rel=1e-12)
    assert rows[0]["ln_bayes_factor"] == 0.0 and set(rows[0]) >= {"aic", "bic", "ln_z_err"}
    with pytest.raises(InteriorError, match="rng"):
        compare_evidence(data, [homogeneous()], ctx)
