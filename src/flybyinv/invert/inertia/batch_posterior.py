"""The batch attitude fit's posterior beyond the Gaussian: emcee and dynesty (issue 18 item 3).

:func:`flybyinv.invert.inertia.batch.fit_attitude_arc` ends with the least-squares solution of
``x = [phi0 (3), omega0 (3), ratios (5), u (7, with moments3)]`` and the covariance of its
whitened residuals. :func:`sample_batch` fits the same data at a fixed torque degree (the
closed-form start, one LM solve: the batch fit's fast path), then samples

    ln L(x) = -1/2 |r(x)|^2,   r the batch fit's whitened attitude and angular-velocity residuals

on the fit's own RK4 grid, propagated without sensitivities (one propagation per evaluation),
with flat priors, by :func:`flybyinv.invert.common.posterior.sample_mcmc` (emcee, walkers from
``N(x_LS, cov)``; convergence: chain >= ``tau_factor`` (50) integrated autocorrelation times and
tau stable to 10 %, checked; otherwise ``status = -1`` and a message) or
:func:`~flybyinv.invert.common.posterior.sample_nested` (dynesty over ``x_LS +- box_sigma
sigma``, the evidence). The orbit is held at the fit's (the likelihood is conditional on it), so
the Gaussian it is compared with is the fit's *noise-only* covariance
(``meta["covariance_noise_only"]``), not the consider covariance that adds the orbit's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.observe.observables import quat_multiply_many, quats_to_rotvecs
from ...errors import EstimationError
from ..common.posterior import Posterior, sample_mcmc, sample_nested
from ..common.wls import sigma_floors

METHODS = ("mcmc", "nested")


@dataclass(frozen=True)
class BatchPosterior:
    """The least-squares ``estimate`` (InertiaEstimate), its solution ``x``, the noise-only
    covariance ``covariance`` of the whole ``x`` and the sampled ``posterior``; ``status`` < 0
    when the sampler did not converge (``message``); ``log_likelihood`` the sampled
    ``x -> ln L``."""

    estimate: object
    names: tuple
    x: np.ndarray
    covariance: np.ndarray
    posterior: Posterior
    status: int
    message: str
    log_likelihood: object = None

    @property
    def sigma(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.covariance), 0, None))

    def compare(self, n_sigma=3.0) -> dict:
        """Gaussian (LS) vs sampled, per parameter (:meth:`Posterior.compare_gaussian`)."""
        return self.posterior.compare_gaussian(self.x, self.covariance, n_sigma=n_sigma)


def batch_log_likelihood(win, arc, n_m):
    """``x -> ln L`` of the batch fit's data on ``arc`` (``q_ref`` the first observed q)."""
    from ...core.rotation import quat_multiply, rotvec_to_quat

    _s_r, _s_v, s_att, s_w, _nf = sigma_floors(win)
    q_obs = np.ascontiguousarray(win.q)
    w_obs = np.asarray(win.omega)
    q_ref = np.asarray(win.q[0], dtype=float)
    z0 = np.zeros((6, 11 + n_m))
    conj = np.array([1.0, -1.0, -1.0, -1.0])

    def log_like(x):
        q0 = quat_multiply(q_ref, rotvec_to_quat(np.ascontiguousarray(x[0:3])))
        q, w, _ = arc.propagate(q0, x[3:6], x[6:11], x[11:11 + n_m], z0, sens=False)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(w))):
            return -np.inf
        e = quats_to_rotvecs(quat_multiply_many(q * conj, q_obs)) / s_att
        dw = (w_obs - w) / s_w
        return -0.5 * float(np.sum(e * e) + np.sum(dw * dw))

    return log_like


def sample_batch(win, *, gm, method="mcmc", rng=None, moments3=False, orbit=None,
                 fit_options=None, sampler_options=None) -> BatchPosterior:
    """Sample the batch attitude fit's posterior (module docstring).

    Parameters
    ----------
    win : ObservationWindow
        The data (:func:`flybyinv.invert.common.validate.observation_window`).
    gm : float
    method : {"mcmc", "nested"}
    rng : int or numpy.random.Generator
        Seed (required).
    moments3 : bool
        Fit (and sample) the seven degree-3 moment coordinates as well.
    orbit : optional
        The centre-of-mass orbit as :func:`fit_attitude_arc` takes it (None: the joint fit).
    fit_options : dict, optional
        Further :class:`~flybyinv.invert.inertia.batch_setup.BatchOptions` (``max_step``,
        ``dense``, ...).
    sampler_options : dict, optional
        Passed to the sampler (``max_steps``, ``n_walkers``, ``block``, ``nlive``, ...).
    """
    from .batch import _fit_fixed
    from .batch_setup import BatchOptions

    if method not in METHODS:
        raise EstimationError(f"`method` must be one of {METHODS}, got {method!r}")
    if not isinstance(moments3, bool):
        raise EstimationError(f"`moments3` must be True or False here, got {moments3!r}")
    if rng is None:
        raise EstimationError("`rng` is required (an int seed or numpy Generator): every "
                              "sampler run is seeded")
    options = BatchOptions.from_mapping(
        {"orbit": orbit, "consider_orbit": False, "perturbations": None, **(fit_options or {})},
        source="`fit_options`")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est, _q, _w, rec = _fit_fixed(win=win, gm=gm, truth=None, seed=None, options=options,
                                      degree3=moments3)
    n_m = 7 if moments3 else 0
    x = np.asarray(rec["x"], dtype=float)
    cov = np.asarray(est.meta["covariance_noise_only"], dtype=float)
    names = tuple(est.meta["parameters"])
    log_like = batch_log_likelihood(win, rec["arc"], n_m)
    opts = dict(sampler_options or {})
    if method == "mcmc":
        post = sample_mcmc(log_like, x, cov, names=names, rng=rng, **opts)
    else:
        post = sample_nested(log_like, x, cov, names=names, rng=rng, **opts)
    if post.status < 0:
        status, msg = post.status, post.message
    else:
        status = 1 if est.status > 0 else est.status
        msg = f"{method} {post.message}; least squares: {est.message}"
    return BatchPosterior(est, names, x, cov, post, status, msg, log_like)
