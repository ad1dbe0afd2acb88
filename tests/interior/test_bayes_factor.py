"""Bayes factors between interior hypotheses with free parameters (issue 18 item 3).

The truth: the built-in shape in two halves divided by the plane x = 0, the +x half 30 % denser
(``bilobed``, split 0, contrast 0.3); data: its moments with the flyby-sized covariance of the
interior tests (the Cramer-Rao bound of a baseline-noise perigee window). Hypotheses, each with
its density contrast free (uniform prior on the hypothesis' own box, [-1, 20]):

* ``bilobed-x``: the true plane;
* ``bilobed-tilted``: the plane tilted by 0.1 deg about z (a near miss: its best fit leaves
  Delta chi2 ~ 450 at this precision);
* ``homogeneous`` (no free parameter: ln Z = ln L).

Claims: (1) the evidence is right -- for a one-parameter likelihood that is Gaussian far inside
its box, Laplace's ``ln Z = -chi2_min / 2 + ln(sqrt(2 pi) sigma / width)`` holds, to 3 x dynesty's
error + 0.1; (2) the true hypothesis is preferred by a clear margin, ln B >= 5 over the next
(Jeffreys' "strong", odds > 150:1; expected ~ Delta chi2 / 2 ~ 225 with a noise sd of ~ 20, so
5 is > 10 sd from the expectation); (3) chi2, AIC, BIC and ln Z order the three alike.
"""

import dataclasses
import math
import warnings

import numpy as np
import pytest

from flybyinv.interior import bilobed, fit_hypothesis, homogeneous, simulated
from flybyinv.interior.posterior import compare_evidence

TILT = math.radians(0.1)


@pytest.fixture(scope="module")
def evidence(ctx, cov):
    truth = bilobed().with_fixed(lobe__split=0.0, lobe__contrast=0.3).bind(ctx)
    data = simulated(truth.raw_moments([]), cov, rng=4)
    hyps = [dataclasses.replace(bilobed(split=0.0), name="bilobed-x"),
            dataclasses.replace(bilobed(normal=(math.cos(TILT), math.sin(TILT), 0.0), split=0.0),
                                name="bilobed-tilted"),
            homogeneous()]
    rows = compare_evidence(data, hyps, ctx, rng=3,
                            sampler_options={"nlive": 40, "dlogz": 0.2})
    return data, hyps, {r["name"]: r for r in rows}, rows


def test_evidence_matches_laplace(ctx, evidence):
    data, hyps, by, _rows = evidence
    for h in hyps[:2]:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            f = fit_hypothesis(data, h, ctx, rng=0)
        bh = h.bind(ctx)
        width = float(bh.upper[0] - bh.lower[0])
        laplace = -0.5 * f.chi2 + math.log(math.sqrt(2 * math.pi) * f.sigma[0] / width)
        r = by[h.name]
        assert r["status"] == 1
        assert r["ln_z"] == pytest.approx(laplace, abs=3 * r["ln_z_err"] + 0.1), h.name


def test_true_hypothesis_is_preferred_by_a_clear_margin(evidence):
    _data, _hyps, by, rows = evidence
    assert rows[0]["name"] == "bilobed-x" and rows[0]["ln_bayes_factor"] == 0.0
    assert rows[1]["ln_bayes_factor"] <= -5.0 - 3 * rows[1]["ln_bayes_factor_err"]
    order = [r["name"] for r in rows]
    for key in ("chi2", "aic", "bic"):
        assert sorted(by, key=lambda n: by[n][key]) == order, key
    assert all(np.isfinite(r["ln_z_err"]) for r in rows)
