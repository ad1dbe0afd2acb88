"""AIME's reference case sampled (issue 18 item 3): posterior, corner plot, Gaussian comparison.

AIME's own answer is an emcee posterior started from a Hessian; :func:`aime_posterior` draws one
noisy spin-only data set of the case (AIME's noise, seeded), fits it by least squares
(:func:`~flybyinv.invert.inertia.spin_sets.fit_spin`) and samples the posterior from that
solution and its covariance (``method="mcmc"``: emcee, chain >= 50 integrated autocorrelation
times, checked; ``"nested"``: dynesty, with the evidence) and compares it with the Gaussian
(:meth:`~flybyinv.invert.common.posterior.Posterior.compare_gaussian`). ``flybyinv aime --sample``
adds the corner plot (PNG + PDF, :func:`flybyinv.report.corner.corner_figure`) and the sentence
saying where they differ (:func:`flybyinv.report.corner.gaussian_statement`): studies/ never
imports report/.
"""

from __future__ import annotations

import numpy as np

from ..errors import EstimationError
from ..invert.inertia.spin_sets import fit_spin
from .aime import A_AIME, spin_data, truth_vector

METHODS = ("mcmc", "nested")


def aime_posterior(case_run, *, parameters="aime", method="mcmc", seed=0, convention="aime",
                   pole_likelihood="aime", max_step=60.0, stride=1, sampler_options=None,
                   n_sigma=3.0):
    """Sample the case's posterior (module docstring).

    ``stride`` keeps every k-th 2-minute sample (1: AIME's data). Returns ``(summary, fit)``:
    a JSON-able summary (``statement`` and ``figures`` left for the caller) and the :class:`~flybyinv.invert.inertia.spin_sets.SpinFit` whose
    ``posterior`` holds the samples.
    """
    if method not in METHODS:
        raise EstimationError(f"`method` must be one of {METHODS}, got {method!r}")
    if isinstance(stride, bool) or not isinstance(stride, (int, np.integer)) or stride < 1:
        raise EstimationError(f"`stride` must be an integer >= 1, got {stride!r}")
    obs = spin_data(case_run, rng=int(seed), stride=int(stride))
    x_true = truth_vector(case_run, parameters, convention)
    f = fit_spin(obs, case_run["spin0"], x_true, parameters=parameters, convention=convention,
                 pole_likelihood=pole_likelihood, a_aime=A_AIME, max_step=max_step,
                 method=method, rng=int(seed) + 1, sampler_options=sampler_options)
    p = f.posterior
    cmp = p.compare_gaussian(f.x, f.covariance, n_sigma=n_sigma)
    names = list(f.names)
    out = {"method": method, "parameters": parameters, "seed": int(seed),
           "stride": int(stride), "n_data_samples": int(obs.t.size), "status": int(f.status),
           "message": p.message if f.status > 0 else f.message, "n_eff": float(p.n_eff), "n_calls": int(p.n_calls),
           "wall_time_s": float(p.wall_time), "names": names,
           "ls_solution": dict(zip(names, f.x.tolist())),
           "formal_sigma": {n: float(f.sigma[n]) for n in names},
           "sampled_mean": dict(zip(names, p.mean.tolist())),
           "sampled_std": dict(zip(names, p.std.tolist())),
           "std_ratio": dict(zip(names, cmp["ratio_std"].tolist())),
           "std_ratio_uncertainty": dict(zip(names, cmp["ratio_std_unc"].tolist())),
           "skewness": dict(zip(names, cmp["skewness"].tolist())),
           "excess_kurtosis": dict(zip(names, cmp["excess_kurtosis"].tolist())),
           "differs": dict(zip(names, [bool(b) for b in cmp["differs"]])),
           "n_sigma": n_sigma, "statement": "", "figures": []}
    if p.tau is not None:
        out["tau"] = dict(zip(names, p.tau.tolist()))
    if p.log_evidence is not None:
        out["log_evidence"] = p.log_evidence
        out["log_evidence_err"] = p.log_evidence_err
    return out, f


def format_posterior(post: dict) -> str:
    """Markdown table of :func:`aime_posterior`."""
    lines = [f"## Sampled posterior ({post['method']}, parameters '{post['parameters']}')", "",
             (f"{post['n_data_samples']} spin samples (seed {post['seed']}, stride "
              f"{post['stride']}); status {post['status']}: {post['message']}; n_eff "
              f"{post['n_eff']:.0f}, {post['n_calls']} likelihood calls, "
              f"{post['wall_time_s']:.0f} s"), "",
             ("| parameter | LS solution | formal sigma | sampled std | std / sigma | skewness | "
              "excess kurtosis | differs |"), "|---" * 8 + "|"]
    for n in post["names"]:
        lines.append(f"| {n} | {post['ls_solution'][n]:.6g} | {post['formal_sigma'][n]:.3e} | "
                     f"{post['sampled_std'][n]:.3e} | {post['std_ratio'][n]:.3f} +- "
                     f"{post['std_ratio_uncertainty'][n]:.3f} | {post['skewness'][n]:+.2f} | "
                     f"{post['excess_kurtosis'][n]:+.2f} | "
                     f"{'yes' if post['differs'][n] else 'no'} |")
    if post["statement"]:
        lines += ["", post["statement"]]
    if post["figures"]:
        lines.append("corner plot: " + ", ".join(post["figures"]))
    return "\n".join(lines)
