"""Posterior samplers beyond the Gaussian: emcee (MCMC) and dynesty (nested sampling; issue 18).

Every least-squares fit in flybyinv ends with a Gaussian posterior: the solution ``x0`` and the
covariance ``(J^T J)^-1``. These samplers draw the posterior of the same whitened residuals,

    ln L(x) = -1/2 |r(x)|^2,     ln p(x | d) = ln L(x) + ln prior(x) + const,

so a user can see where the ellipse misleads (curved or bounded directions, weakly constrained
parameters) and, with nested sampling, compare hypotheses by their evidence ``Z = int L prior``.

* :func:`sample_mcmc` -- the affine-invariant ensemble of Foreman-Mackey et al. (2013, PASP 125,
  306; ``emcee``, the sampler AIME used), walkers started from ``N(x0, cov)``, moves a mixture of
  differential-evolution moves (ter Braak 2006; ``emcee.moves.DEMove`` 0.8, ``DESnookerMove``
  0.2), which mix a near-Gaussian posterior faster than the stretch move. **Convergence rule**
  (stated and checked): the chain must be at least ``tau_factor`` (default 50) integrated
  autocorrelation times long for every parameter (Sokal's windowed estimator,
  ``emcee.autocorr.integrated_time``; AIME used 100), and the estimate of ``tau`` must have
  changed by less than ``tau_rtol`` (default 10 %) since the previous check; runs in blocks
  until both hold or ``max_steps``; the first ``2 tau`` steps are dropped as burn-in. Not
  converged: ``status = -1`` and the message says by how much.
* :func:`sample_nested` -- dynamic-free static nested sampling (Skilling 2006; Speagle 2020,
  MNRAS 493, 3132; ``dynesty``) over a uniform box (``bounds``; default ``x0 +- 8 sigma``); the
  log-evidence with dynesty's error, equal-weight posterior samples. Not converged (the
  remaining evidence ``dlogz`` not reached within ``max_calls``): ``status = -1``.

Both are seeded (``rng``: an int or ``numpy.random.Generator``); the same seed gives the same
samples. Sampling uncertainty of the summaries: a standard deviation from ``n_eff`` effective
samples is uncertain by ``1/sqrt(2 n_eff)``, a skewness by ``sqrt(6/n_eff)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ...errors import EstimationError

STATUS = {1: "converged", -1: "not converged"}


@dataclass(frozen=True)
class Posterior:
    """Samples of a posterior and their summary.

    ``samples`` (n, d) equal-weight draws of ``names``; ``mean``, ``std``, ``covariance``;
    ``tau`` the integrated autocorrelation time per parameter (steps; MCMC) and ``n_eff`` the
    effective number of samples; ``log_evidence`` and ``log_evidence_err`` (nested); ``status``
    1 converged, -1 not (``message`` says why); ``n_calls`` likelihood evaluations.
    """

    method: str
    names: tuple
    samples: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    n_eff: float
    status: int
    message: str
    n_calls: int
    wall_time: float
    tau: np.ndarray | None = None
    log_evidence: float | None = None
    log_evidence_err: float | None = None
    meta: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status > 0

    def compare_gaussian(self, x0, cov, *, n_sigma=3.0) -> dict:
        """This posterior against the Gaussian ``N(x0, cov)``, per parameter.

        Returns ``ratio_std`` (sampled std / Gaussian sigma, with its sampling uncertainty
        ``1/sqrt(2 n_eff)``), ``shift`` (mean - x0 in sigma), ``skewness`` and ``excess_kurtosis``
        with their uncertainties ``sqrt(6/n_eff)``, ``sqrt(24/n_eff)``, and ``differs``: True
        where any of them is more than ``n_sigma`` of its uncertainty from the Gaussian value
        (ratio 1, shift 0 within ``1/sqrt(n_eff)``, skewness 0, kurtosis 0).
        """
        sig = np.sqrt(np.clip(np.diag(np.asarray(cov, float)), 0, None))
        z = (self.samples - self.mean) / np.where(self.std > 0, self.std, 1.0)
        skew = np.mean(z ** 3, axis=0)
        kurt = np.mean(z ** 4, axis=0) - 3.0
        n = max(self.n_eff, 2.0)
        u_ratio, u_skew, u_kurt = 1 / math.sqrt(2 * n), math.sqrt(6 / n), math.sqrt(24 / n)
        ratio = self.std / np.where(sig > 0, sig, np.inf)
        shift = (self.mean - np.asarray(x0, float)) / np.where(sig > 0, sig, np.inf)
        differs = ((np.abs(ratio - 1) > n_sigma * u_ratio) | (np.abs(skew) > n_sigma * u_skew)
                   | (np.abs(kurt) > n_sigma * u_kurt)
                   | (np.abs(shift) > n_sigma * ratio / math.sqrt(n)))
        return {"names": self.names, "ratio_std": ratio, "ratio_std_unc": u_ratio * ratio,
                "shift_sigma": shift, "skewness": skew, "skewness_unc": u_skew,
                "excess_kurtosis": kurt, "excess_kurtosis_unc": u_kurt,
                "differs": differs, "n_sigma": n_sigma}


def _rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None:
        raise EstimationError("`rng` is required (an int seed or numpy Generator): every "
                              "sampler run is seeded")
    return np.random.default_rng(rng)


def _checked_start(x0, cov):
    x0 = np.asarray(x0, dtype=float)
    cov = np.asarray(cov, dtype=float)
    if x0.ndim != 1 or cov.shape != (x0.size, x0.size) or not np.all(np.isfinite(cov)):
        raise EstimationError(f"`cov` must be a finite ({x0.size}, {x0.size}) covariance of "
                              f"`x0`, got shape {cov.shape}")
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    if np.any(sig <= 0) or not np.all(np.isfinite(x0)):
        raise EstimationError("`x0` must be finite and `cov` have a positive variance for "
                              "every parameter (a degenerate direction cannot seed a sampler)")
    return x0, 0.5 * (cov + cov.T), sig


def _summary(samples):
    cov = np.atleast_2d(np.cov(samples, rowvar=False))
    return samples.mean(axis=0), np.sqrt(np.diag(cov)), cov


def sample_mcmc(log_prob, x0, cov, *, names=None, rng=None, n_walkers=None, tau_factor=50.0,
                tau_rtol=0.1, block=200, max_steps=20000, pool=None) -> Posterior:
    """Draw ``exp(log_prob)`` with emcee (module docstring: moves, convergence rule).

    Parameters
    ----------
    log_prob : callable
        ``x (d,) -> float``: log-likelihood plus log-prior (``-inf`` outside the support).
    x0, cov : ndarray
        Start: the least-squares solution and its covariance; walkers are drawn from
        ``N(x0, cov)`` (redrawn where ``log_prob`` is ``-inf``).
    names : sequence of str, optional
    rng : int or numpy.random.Generator
        Seed (required).
    n_walkers : int, optional
        Default ``max(2 d + 2, 12)``.
    tau_factor, tau_rtol : float
        Chain length in autocorrelation times, and the stability of ``tau`` between checks.
    block, max_steps : int
        Steps between convergence checks; the most steps run.
    pool : optional
        A ``map``-providing pool (e.g. ``multiprocessing.Pool``) for parallel walkers.
    """
    import emcee

    t_wall = time.perf_counter()
    gen = _rng(rng)
    x0, cov, _sig = _checked_start(x0, cov)
    d = x0.size
    names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(d))
    for nm, v, lo in (("tau_factor", tau_factor, 1), ("block", block, 10),
                      ("max_steps", max_steps, 10)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= lo:
            raise EstimationError(f"`{nm}` must be a number >= {lo}, got {v!r}")
    nw = int(n_walkers) if n_walkers is not None else max(2 * d + 2, 12)
    if nw < 2 * d:
        raise EstimationError(f"`n_walkers` ({nw}) must be >= 2 x the {d} parameters")
    L = np.linalg.cholesky(cov + np.diag(1e-300 + 1e-12 * np.diag(cov)))
    p0 = np.empty((nw, d))
    for i in range(nw):
        for _ in range(100):
            p = x0 + L @ gen.standard_normal(d)
            if np.isfinite(log_prob(p)):
                break
        else:
            raise EstimationError("no walker start inside the prior support near `x0`")
        p0[i] = p
    moves = [(emcee.moves.DEMove(), 0.8), (emcee.moves.DESnookerMove(), 0.2)]
    sampler = emcee.EnsembleSampler(nw, d, log_prob, moves=moves, pool=pool)
    # emcee draws from numpy's global RandomState unless given one: seed it from `gen`
    sampler._random = np.random.RandomState(int(gen.integers(2 ** 31 - 1)))
    state, old_tau, n = p0, None, 0
    converged, tau, why = False, np.full(d, np.inf), ""
    while n < max_steps:
        state = sampler.run_mcmc(state, min(block, max_steps - n), progress=False)
        n = sampler.iteration
        tau = emcee.autocorr.integrated_time(sampler.get_chain(), tol=0)
        long_enough = n >= tau_factor * np.max(tau)
        stable = old_tau is not None and np.all(np.abs(tau - old_tau) <= tau_rtol * tau)
        old_tau = tau
        if long_enough and stable:
            converged = True
            break
    if not converged:
        why = (f"chain of {n} steps is {n / np.max(tau):.1f} autocorrelation times of "
               f"'{names[int(np.argmax(tau))]}' (tau {np.max(tau):.0f}); the rule asks >= "
               f"{tau_factor:g} with tau stable to {100 * tau_rtol:g} %: run longer "
               f"(`max_steps`)")
    burn = int(min(2 * np.max(tau), n // 2)) if np.all(np.isfinite(tau)) else n // 2
    samples = sampler.get_chain(discard=burn, flat=True)
    mean, std, c = _summary(samples)
    n_eff = float(nw * (n - burn) / np.max(tau)) if np.all(np.isfinite(tau)) else 0.0
    acc = float(np.mean(sampler.acceptance_fraction))
    status = 1 if converged else -1
    msg = (f"converged: {n} steps x {nw} walkers, max tau {np.max(tau):.1f} steps "
           f"(chain >= {tau_factor:g} tau), acceptance {acc:.2f}") if converged else \
        f"not converged: {why}"
    return Posterior(method="mcmc", names=names, samples=samples, mean=mean, std=std,
                     covariance=c, n_eff=n_eff, status=status, message=msg,
                     n_calls=int(nw * n), wall_time=time.perf_counter() - t_wall, tau=tau,
                     meta={"n_walkers": nw, "n_steps": int(n), "burn_in": burn,
                           "acceptance": acc, "tau_factor": tau_factor, "tau_rtol": tau_rtol,
                           "moves": "DEMove 0.8, DESnookerMove 0.2"})


def sample_nested(log_like, x0=None, cov=None, *, bounds=None, names=None, rng=None, nlive=150,
                  dlogz=0.1, box_sigma=8.0, max_calls=200000, sample="auto") -> Posterior:
    """Nested sampling with dynesty over a uniform box (module docstring).

    Parameters
    ----------
    log_like : callable
        ``x (d,) -> float`` log-likelihood (the prior is the uniform box).
    x0, cov : ndarray, optional
        Centre and covariance giving the default box ``x0 +- box_sigma sigma``.
    bounds : (d, 2) array, optional
        The box (overrides ``x0``, ``cov``); the evidence is relative to it.
    rng : int or numpy.random.Generator
        Seed (required).
    nlive, dlogz, max_calls : int, float, int
        Live points; the stopping remainder of ``ln Z``; the most likelihood calls.
    """
    import dynesty

    t_wall = time.perf_counter()
    gen = _rng(rng)
    if bounds is None:
        if x0 is None or cov is None:
            raise EstimationError("give `bounds` or `x0` and `cov` for the nested-sampling box")
        x0, cov, sig = _checked_start(x0, cov)
        if not (isinstance(box_sigma, (int, float)) and box_sigma > 0):
            raise EstimationError(f"`box_sigma` must be > 0, got {box_sigma!r}")
        bounds = np.column_stack([x0 - box_sigma * sig, x0 + box_sigma * sig])
    bounds = np.asarray(bounds, dtype=float)
    if bounds.ndim != 2 or bounds.shape[1] != 2 or not np.all(bounds[:, 1] > bounds[:, 0]):
        raise EstimationError(f"`bounds` must be (d, 2) with low < high, got {bounds!r}")
    d = bounds.shape[0]
    names = tuple(names) if names is not None else tuple(f"x{i}" for i in range(d))
    lo, width = bounds[:, 0], bounds[:, 1] - bounds[:, 0]

    def transform(u):
        return lo + width * u

    def ll(x):
        v = log_like(x)
        return v if np.isfinite(v) else -1e300

    ns = dynesty.NestedSampler(ll, transform, d, nlive=int(nlive), rstate=gen, sample=sample,
                               bound="multi")
    ns.run_nested(dlogz=dlogz, maxcall=int(max_calls), print_progress=False)
    res = ns.results
    ncall = int(np.sum(res.ncall))
    # dynesty stops at the first of: remaining evidence < dlogz, or the call budget
    converged = ncall < max_calls
    samples = res.samples_equal(rstate=gen) if hasattr(res, "samples_equal") else \
        dynesty.utils.resample_equal(res.samples, np.exp(res.logwt - res.logz[-1]), rstate=gen)
    w = np.exp(res.logwt - res.logz[-1])
    n_eff = float(np.sum(w) ** 2 / np.sum(w ** 2))
    mean, std, c = _summary(samples)
    status = 1 if converged else -1
    msg = (f"converged: ln Z = {res.logz[-1]:.3f} +- {res.logzerr[-1]:.3f} "
           f"({res.niter} iterations, {ncall} calls, remaining dlogz <= {dlogz})"
           if converged else
           f"not converged: the likelihood-call budget ({max_calls}) ran out before the "
           f"remaining evidence fell below dlogz = {dlogz}; raise `max_calls`")
    return Posterior(method="nested", names=names, samples=samples, mean=mean, std=std,
                     covariance=c, n_eff=n_eff, status=status, message=msg, n_calls=ncall,
                     wall_time=time.perf_counter() - t_wall,
                     log_evidence=float(res.logz[-1]),
                     log_evidence_err=float(res.logzerr[-1]),
                     meta={"nlive": int(nlive), "dlogz": dlogz, "bounds": bounds.tolist(),
                           "n_iter": int(res.niter),
                           "log_prior_volume": float(np.sum(np.log(width)))})
