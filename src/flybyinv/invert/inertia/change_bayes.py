"""The Bayes factor of "no change" against "change" for the batch change fit (issue 20).

Models: ``H0`` (``dN = 0``, the rigid body) and ``H1`` (``dN ~ N(0, P)``, ``P = tau^2 I`` on
the six ``dI/Ixx-`` components, ``tau`` = ``prior_sigma``: the a-priori size of a change);
the other parameters (attitude, spin, ratios) shared, with the same flat prior in both, so it
cancels. With the likelihood Gaussian in ``dN`` about the fit ``d`` with covariance ``C`` (the
Laplace approximation; exact for a model linear in its parameters), the nuisance parameters
marginalised by the same Laplace step (``C`` is their marginal covariance), ::

    ln B01 = ln Z0 - ln Z1 = 1/2 ln det(I + C^-1 P) - 1/2 T + 1/2 d^T (C + P)^-1 d

with ``T`` the test statistic ``chi2_rigid - chi2_change`` (``= d^T C^-1 d`` in the linear
model; the fit's :attr:`~.change.ChangeFit.statistic`, which takes the orbit's consider
covariance when there is one). For these nested models it equals the Savage–Dickey density
ratio ``B01 = p(dN = 0 | data, H1) / p(dN = 0 | H1)`` (posterior ``N(m, S)``, ``S = (C^-1 +
P^-1)^-1``, ``m = S C^-1 d``), computed both ways: :func:`bayes_factor` returns each, and
``tests/invert/inertia/test_change_bayes.py`` checks them against the closed-form evidences of a
linear-Gaussian model.

The Bayes factor depends on ``tau`` (Lindley: a wider prior favours "no change" at fixed data);
:data:`PRIOR_SIGMA` is a stated default, not a fitted one, and the study reports a range.
"""

from __future__ import annotations

import math

import numpy as np

PRIOR_SIGMA = 1e-5
"""Default prior width ``tau`` of each ``dI/Ixx`` component under "change": the change of a
~5e5 kg slide moved 100 m on Apophis (``dN`` ~ 2e-11 per kg, ``flybyinv study change``), ~200 m^3
of rock: the scale of the landslides the tidal models discuss."""

PRIOR_SIGMAS = (1e-6, 1e-5, 1e-4, 1e-3)
"""The range of ``tau`` the study reports."""


def _logdet(A):
    sign, ld = np.linalg.slogdet(A)
    if sign <= 0:
        raise np.linalg.LinAlgError("matrix not positive definite")
    return float(ld)


def bayes_factor(delta, covariance, statistic=None, *, prior_sigma=PRIOR_SIGMA,
                 prior_covariance=None) -> dict:
    """``B01`` ("no change" over "change") of a change estimate ``delta`` (k,) with covariance
    ``covariance`` (k, k) (module docstring).

    ``statistic``: ``chi2_rigid - chi2_change`` (default ``d^T C^-1 d``);
    ``prior_covariance`` (k, k) overrides ``prior_sigma^2 I``. Returns ``{"ln_B01",
    "ln_B10", "B10", "ln_B01_savage_dickey", "prior_sigma", "posterior_mean",
    "posterior_sigma"}``; ``ln_B01`` uses ``statistic``, the Savage–Dickey form the Gaussian
    ``d, C`` alone (they agree when ``statistic = d^T C^-1 d``)."""
    d = np.asarray(delta, dtype=float)
    C = np.asarray(covariance, dtype=float)
    k = d.size
    P = (prior_sigma ** 2 * np.eye(k) if prior_covariance is None
         else np.asarray(prior_covariance, dtype=float))
    # scale to unit diagonal of C (its entries span decades) before the determinants
    s = np.sqrt(np.diag(C))
    Cs, Ps, ds = C / np.outer(s, s), P / np.outer(s, s), d / s
    Ci_d = np.linalg.solve(Cs, ds)
    T = float(ds @ Ci_d) if statistic is None else float(statistic)
    ld_ratio = _logdet(Cs + Ps) - _logdet(Cs)          # ln det(I + C^-1 P)
    ln_b01 = 0.5 * ld_ratio - 0.5 * T + 0.5 * float(ds @ np.linalg.solve(Cs + Ps, ds))
    # Savage-Dickey: posterior density at 0 over prior density at 0
    Spost = np.linalg.inv(np.linalg.inv(Cs) + np.linalg.inv(Ps))
    Spost = 0.5 * (Spost + Spost.T)
    m = Spost @ Ci_d
    ln_post0 = -0.5 * float(m @ np.linalg.solve(Spost, m)) - 0.5 * _logdet(Spost)
    ln_prior0 = -0.5 * _logdet(Ps)                     # the (2 pi)^-k/2 cancel
    ln_sd = ln_post0 - ln_prior0
    return {"ln_B01": ln_b01, "ln_B10": -ln_b01,
            "B10": math.exp(min(-ln_b01, 700.0)), "ln_B01_savage_dickey": ln_sd,
            "prior_sigma": None if prior_covariance is not None else float(prior_sigma),
            "posterior_mean": (m * s).tolist(),
            "posterior_sigma": (np.sqrt(np.diag(Spost)) * s).tolist()}
