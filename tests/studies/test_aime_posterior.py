"""Corner plots and the Gaussian-vs-sampled statement (issue 18 item 3).

The statement's power and size on known distributions (seeded, 4000 draws: a std ratio's
sampling sigma 1.1 %, a skewness's 0.039): Gaussian draws must be called agreeing, lognormal
draws (skewness ~ 1.75 at sigma_ln = 0.5) must be called differing in that parameter. Then the
`flybyinv aime --sample` path end to end on a reduced data set with a short chain: the figure is
written as PNG + PDF and the report says the chain has not converged.
"""

import json

import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.common.posterior import Posterior
from flybyinv.report.corner import corner_figure, gaussian_statement
from flybyinv.studies.aime import aime_case
from flybyinv.studies.aime_posterior import aime_posterior, format_posterior


def _posterior(samples):
    c = np.cov(samples, rowvar=False)
    return Posterior(method="test", names=("a", "b"), samples=samples, mean=samples.mean(0),
                     std=np.sqrt(np.diag(c)), covariance=c, n_eff=float(len(samples)),
                     status=1, message="", n_calls=0, wall_time=0.0)


def test_statement_agrees_on_gaussian_and_names_the_skewed_parameter(tmp_path):
    gen = np.random.default_rng(0)
    cov = np.array([[1.0, 0.5], [0.5, 2.0]])
    g = gen.multivariate_normal([0.0, 1.0], cov, 4000)
    # n_sigma 4: two parameters x four statistics, each a false alarm with p < 7e-5
    cmp = _posterior(g).compare_gaussian([0.0, 1.0], cov, n_sigma=4.0)
    assert not np.any(cmp["differs"]) and "agrees" in gaussian_statement(cmp)
    s = g.copy()
    s[:, 1] = np.exp(0.5 * gen.standard_normal(4000))
    cmp = _posterior(s).compare_gaussian([0.0, np.exp(0.125)], cov, n_sigma=4.0)
    assert cmp["differs"][1]
    text = gaussian_statement(cmp)
    assert "differ" in text and "b (" in text and "a (" not in text
    assert "NOT converged" in gaussian_statement(cmp, converged=False)
    paths = corner_figure(s, ("a", "b"), [0.0, 1.0], cov, tmp_path / "c")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    assert all(p.stat().st_size > 1000 for p in paths)
    with pytest.raises(ValueError, match="names"):
        corner_figure(s, ("a",), [0.0, 1.0], cov, tmp_path / "d")


def test_aime_sample_writes_its_corner_and_says_not_converged(tmp_path, capsys):
    from flybyinv.cli import main

    assert main(["aime", "--parameters", "aime-k2", "--sample", "mcmc", "--sample-steps", "20",
                 "--stride", "16", "--seed", "2", "--figures", str(tmp_path),
                 "--no-information", "--json"]) == 0
    post = json.loads(capsys.readouterr().out)["posterior"]
    assert post["status"] == -1 and "not converged" in post["message"]
    assert post["statement"].startswith("The sampler has NOT converged")
    assert sorted(p.rsplit(".", 1)[1] for p in post["figures"]) == ["pdf", "png"]
    assert set(post["std_ratio"]) == {"gamma0", "K22", "K20"}
    assert "| K22 |" in format_posterior(post)
    with pytest.raises(EstimationError, match="stride"):
        aime_posterior(aime_case("asymmetric"), parameters="aime-k2", stride=0)
