"""Posteriors of interior hypotheses beyond the Gaussian; evidence and Bayes factors (issue 18).

:func:`flybyinv.interior.fit.fit_hypothesis` ends with a Gaussian: the least-squares parameters
and the covariance of the column-scaled Fisher matrix. Where that matrix is nearly singular --
a lump's radius against its contrast and distance (eigenvalues 3e-13 to 4e-10, docs/interior.md),
densities near a positivity bound -- the ellipse misleads. This module samples the same
likelihood through the public hypothesis API only (``BoundHypothesis.predict``, ``lower``,
``upper``, ``violations``; ``MomentData.whiten``):

    ln L(x) = -1/2 |W (predict(x) - y)|^2,    prior uniform on [lower, upper] and zero where
    ``violations(x)`` is not empty (a lump or core leaving the shape),

with :func:`flybyinv.invert.common.posterior.sample_mcmc` (emcee; convergence: chain >= 50
integrated autocorrelation times, stated and checked) or :func:`~flybyinv.invert.common.
posterior.sample_nested` (dynesty over the hypothesis' own box, giving the evidence ``ln Z``).
:func:`compare_evidence` puts ``ln Z`` and the Bayes factors ``ln B = ln Z_i - ln Z_best`` beside
chi2, AIC and BIC. The evidence depends on each hypothesis' parameter box (a uniform prior over
it): a Bayes factor is a statement about those boxes as much as about the data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InteriorError
from ..invert.common.posterior import Posterior, sample_mcmc, sample_nested
from .fit import fit_hypothesis
from .hypotheses import Hypothesis

METHODS = ("mcmc", "nested")


@dataclass(frozen=True)
class HypothesisPosterior:
    """A hypothesis' least-squares fit and sampled posterior (``posterior``); ``status`` < 0
    when the sampler did not converge or the fit failed (``message``)."""

    name: str
    fit: object
    posterior: Posterior
    status: int
    message: str

    def compare(self, n_sigma=3.0) -> dict:
        """Gaussian (fit) vs sampled posterior, per parameter
        (:meth:`~flybyinv.invert.common.posterior.Posterior.compare_gaussian`)."""
        return self.posterior.compare_gaussian(self.fit.x, self.fit.covariance, n_sigma=n_sigma)


def _bound(hypothesis, shape):
    if isinstance(hypothesis, Hypothesis):
        if shape is None:
            raise InteriorError(f"hypothesis {hypothesis.name!r}: give the `shape` it lives in")
        return hypothesis.bind(shape)
    return hypothesis


def _start_covariance(fit, bh):
    """The fit's covariance, with sigmas that are infinite or wider than a tenth of the box
    replaced (correlations kept where finite): a degenerate direction cannot seed walkers."""
    cov = np.array(fit.covariance, dtype=float)
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    width = (np.ones(sig.size) if bh is None else np.asarray(bh.upper) - np.asarray(bh.lower))
    cap = np.where(np.isfinite(width), width / 10.0, np.abs(fit.x) + 1.0)
    ok = np.isfinite(sig) & (sig > 0)
    new = np.where(ok, np.minimum(sig, cap), cap)
    corr = np.where(np.outer(ok, ok) & np.isfinite(cov),
                    cov / np.outer(np.where(ok, sig, 1), np.where(ok, sig, 1)), 0.0)
    np.fill_diagonal(corr, 1.0)
    w, V = np.linalg.eigh(corr)
    corr = (V * np.clip(w, 1e-6, None)) @ V.T
    return corr * np.outer(new, new)


def sample_hypothesis(data, hypothesis, shape=None, *, method="mcmc", rng=None, fit=None,
                      sampler_options=None) -> HypothesisPosterior:
    """Sample a hypothesis' posterior (module docstring).

    Parameters
    ----------
    data : MomentData
    hypothesis : Hypothesis or BoundHypothesis
        With ``shape`` unless bound.
    method : {"mcmc", "nested"}
    rng : int or numpy.random.Generator
        Seed (required).
    fit : HypothesisFit, optional
        The least-squares fit to start from (default: :func:`fit_hypothesis` with seed 0).
    sampler_options : dict, optional
        Passed to the sampler (``max_steps``, ``n_walkers``, ``nlive``, ...).
    """
    if method not in METHODS:
        raise InteriorError(f"`method` must be one of {METHODS}, got {method!r}")
    bh = _bound(hypothesis, shape)
    if len(bh.names) == 0:
        raise InteriorError(f"hypothesis {bh.hypothesis.name!r} has no free parameter to sample")
    if fit is None:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_hypothesis(data, bh, rng=0)
    blocks = data.blocks
    lo, hi = np.asarray(bh.lower, float), np.asarray(bh.upper, float)

    def log_like(x):
        r = data.whiten(bh.predict(x, blocks) - data.y)
        return -0.5 * float(r @ r)

    def log_post(x):
        if np.any(x < lo) or np.any(x > hi) or bh.violations(x):
            return -np.inf
        return log_like(x)

    opts = dict(sampler_options or {})
    if method == "mcmc":
        post = sample_mcmc(log_post, fit.x, _start_covariance(fit, bh), names=bh.names, rng=rng,
                           **opts)
    else:
        if not np.all(np.isfinite(hi - lo)):
            raise InteriorError(f"hypothesis {bh.hypothesis.name!r}: nested sampling needs "
                                f"finite parameter bounds")
        post = sample_nested(log_post, bounds=np.column_stack([lo, hi]), names=bh.names,
                             rng=rng, **opts)
    status = post.status if fit.status > 0 or post.status < 0 else 1
    msg = post.message if post.status < 0 else (f"{method} {post.message}; least squares: "
                                                 f"{fit.message}")
    return HypothesisPosterior(bh.hypothesis.name, fit, post, status, msg)


def compare_evidence(data, hypotheses, shape=None, *, rng=None, sampler_options=None) -> list:
    """Nested-sampling evidence of each hypothesis beside chi2, AIC and BIC.

    Returns one dict per hypothesis, sorted by ``ln Z``: ``name``, ``chi2``, ``dof``, ``aic``,
    ``bic``, ``ln_z``, ``ln_z_err``, ``ln_bayes_factor`` (vs the best; its uncertainty the two
    ``ln_z_err`` in quadrature), ``status``. Seeds: one per hypothesis from
    ``SeedSequence(rng).spawn``. A hypothesis without free parameters has ``ln Z = ln L``.
    """
    if rng is None or isinstance(rng, np.random.Generator):
        raise InteriorError("`rng` must be an int seed (one stream per hypothesis is spawned)")
    seeds = [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(rng).spawn(
        len(hypotheses))]
    rows = []
    for h, s in zip(hypotheses, seeds):
        bh = _bound(h, shape)
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_hypothesis(data, bh, rng=0)
        if len(bh.names) == 0:
            lnz, err, status = -0.5 * fit.chi2, 0.0, fit.status
        else:
            hp = sample_hypothesis(data, bh, method="nested", rng=s, fit=fit,
                                   sampler_options=sampler_options)
            lnz, err, status = (hp.posterior.log_evidence, hp.posterior.log_evidence_err,
                                hp.status)
        rows.append({"name": bh.hypothesis.name, "chi2": fit.chi2, "dof": fit.dof,
                     "aic": fit.aic, "bic": fit.bic, "ln_z": lnz, "ln_z_err": err,
                     "status": status})
    rows.sort(key=lambda r: -r["ln_z"])
    best = rows[0]
    for r in rows:
        r["ln_bayes_factor"] = r["ln_z"] - best["ln_z"]
        r["ln_bayes_factor_err"] = float(np.hypot(r["ln_z_err"], best["ln_z_err"]))
    return rows
