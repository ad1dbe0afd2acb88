"""When not to trust an estimate: search-box bounds, predicted bias, the torque degree to fit.

Shared status codes (the same number means the same thing for every estimator; each comes with
an :class:`~flybyinv.errors.EstimateWarning` or its subclass
:class:`~flybyinv.invert.common.adequacy.ModelErrorWarning`, and an entry in
the estimate's ``flags``)::

    -4  at a search bound: the optimiser stopped within ``bound_tol`` of a bound of its box (the
        truth may lie outside; the message names the parameter and the bound)
    -5  model rejected: the fit statistics reject the model (reduced chi-square / residual
        structure; :mod:`flybyinv.invert.common.adequacy`)
    -6  biased: a predicted bias exceeds ``bias_max_frac`` of sigma (estimators that do not fold
        their bias into the covariance)
    -7  force-model mismatch: the data were made with terms (Earth J2, Moon, Sun) that the
        estimator does not model (the front end compares the data's observation model with
        what the estimator flies)
    -8  mass change: the arc before and after some t_c disagree with one rigid body (the
        change test of :mod:`flybyinv.invert.inertia.change`, run by the batch fit's
        ``mass_change_check``); replaces -5, whose "missing torque term" it explains

Noise-free data (every sigma 0) keep their status but carry the flag :data:`NOISE_FREE` and
``meta['noise_free_data']``: the fit is exact to its model, and its covariance (taken at the
rounding-floor weights, ~1e-16) is no statistical uncertainty; reports print no sigma for it.

A status already negative (not observable, ...) is kept; the flag is still recorded.

Torque degree (issue 7 item 3). ``moments3="auto"`` (the default of the batch fits; available
to linear and integral, whose default stays False: see docs/method-notes.md) fits the seven observable degree-3 moments and keeps them when the data see them:
the fitted octupole coordinates ``u`` are jointly significant, ``u^T C_u^-1 u`` above the
chi-square(7) quantile at ``MOMENTS3_P`` — i.e. the octupole torque the arc carries exceeds its
noise, the data-side form of the rule the Cramér–Rao bound applies to a known body. Otherwise the
degree-2 model is refitted (smaller sigma, no bias beyond a fraction of sigma).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

from ...errors import EstimateWarning, EstimationError

STATUS_AT_BOUND = -4
STATUS_MODEL_REJECTED = -5
STATUS_BIASED = -6
STATUS_FORCE_MODEL = -7
STATUS_MASS_CHANGE = -8
NOISE_FREE = ("noise-free data (every sigma 0): the estimate is exact to its model; its formal "
              "covariance, at the rounding-floor weights, is not a statistical uncertainty, and "
              "the model-adequacy test has no noise scale to reject a model error")

TRUST_STATUS = {
    STATUS_AT_BOUND: "at a search bound: the optimiser stopped at the edge of its box, the truth "
                     "may lie outside (widen the bound named in the estimate's flags, e.g. "
                     "`diag_bounds`, or pass the body's real extent)",
    STATUS_MODEL_REJECTED: "model rejected: the fit statistics reject the model (a torque term "
                           "is missing, e.g. moments3=True, or the noise model is wrong)",
    STATUS_BIASED: "biased: a predicted bias exceeds `bias_max_frac` of sigma",
    STATUS_FORCE_MODEL: "force-model mismatch: the data were made with perturbations (Earth "
                        "J2, Moon, Sun) this estimator does not model; it is biased at the "
                        "data's precision",
    STATUS_MASS_CHANGE: "possible change in the mass distribution: the attitude before and "
                        "after a time t_c fits two rigid bodies significantly better than one "
                        "(fit it with flybyinv.invert.inertia.change.fit_change)",
}
"""Status -> message of the shared trust checks (merged into every estimator's table)."""

BOUND_TOL = 1e-4
"""Default ``bound_tol``: a coordinate within this fraction of the box width of a bound is
"at the bound" (a PSO particle parked on a bound sits there to ~1e-12)."""

MOMENTS3_P = 1e-3
"""Significance of the degree-3 moments in ``moments3="auto"`` (chi-square, 7 dof)."""

MOMENTS3_MIN_M = 1e-6
"""On noise-free data ``moments3="auto"`` keeps the moments when ``max |T3/Ixx|`` exceeds this
(m), the rule :func:`flybyinv.invert.crb.cramer_rao_bound` applies to a known body."""


def flag(meta: dict, status: int, code: int, message: str, category=EstimateWarning,
         stacklevel: int = 4) -> int:
    """Record a failed check in the builder's ``meta['flags']`` (the estimate lifts it into its
    ``flags``), warn, and return the new status."""
    meta.setdefault("flags", []).append({"status": int(code), "message": message})
    warnings.warn(message, category, stacklevel=stacklevel)
    return code if status > 0 else status


def bound_hits(x, box, names, tol_frac=BOUND_TOL, skip=()) -> list[str]:
    """Descriptions of the coordinates of ``x`` within ``tol_frac`` of the box width of a bound.

    ``skip``: indices of bounds that are not information (none by default)."""
    x = np.asarray(x, dtype=float)
    box = np.asarray(box, dtype=float)
    width = box[:, 1] - box[:, 0]
    hits = []
    for i, name in enumerate(names):
        if i in skip:
            continue
        for side, b in (("lower", box[i, 0]), ("upper", box[i, 1])):
            if abs(x[i] - b) <= tol_frac * width[i]:
                hits.append(f"{name} = {x[i]:.6g} at the {side} bound {b:.6g} of the search box")
    return hits


def check_bounds(meta, status, what, x, box, names, tol_frac=BOUND_TOL) -> int:
    """Status -4 and an EstimateWarning when ``x`` is at a bound of ``box``."""
    hits = bound_hits(x, box, names, tol_frac)
    meta["bound_hits"] = hits
    if hits:
        status = flag(meta, status, STATUS_AT_BOUND,
                      f"{what}: {'; '.join(hits)} — the solution is at the edge of its prior "
                      "box and may be limited by it; widen the box", stacklevel=5)
    return status


def check_bias(meta, status, what, bias, sigma, names, frac) -> int:
    """Status -6 and an EstimateWarning when ``|bias| > frac * sigma`` in any coordinate."""
    bias, sigma = np.asarray(bias, dtype=float), np.asarray(sigma, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.abs(bias) / sigma
    bad = [f"{n}: |bias| = {abs(b):.3g} = {r:.2g} sigma" for n, b, r in zip(names, bias, ratio)
           if np.isfinite(r) and r > frac]
    meta["bias_over_sigma"] = np.where(np.isfinite(ratio), ratio, np.nan).tolist()
    if bad:
        status = flag(meta, status, STATUS_BIASED,
                      f"{what}: predicted bias above {frac:g} sigma ({'; '.join(bad)})",
                      stacklevel=5)
    return status


def moments3_mode(value) -> str:
    """``moments3`` option -> "on" | "off" | "auto" (raises on anything else)."""
    if value is True or value is np.True_:
        return "on"
    if value is False or value is np.False_:
        return "off"
    if value == "auto":
        return "auto"
    raise EstimationError(f"`moments3` must be True, False or 'auto', got {value!r}")


def moments3_significance(u, cov_u) -> tuple[float, float]:
    """``(chi2, p)`` of ``u^T C_u^-1 u`` against chi-square(len(u)): are the moments seen?"""
    u = np.asarray(u, dtype=float)
    C = np.asarray(cov_u, dtype=float)
    try:
        chi2 = float(u @ np.linalg.lstsq(C, u, rcond=1e-14)[0])
    except np.linalg.LinAlgError:
        return 0.0, 1.0
    if not np.isfinite(chi2):
        return 0.0, 1.0
    return chi2, float(stats.chi2.sf(chi2, u.size))


def keep_moments3(u, cov_u, p=MOMENTS3_P) -> tuple[bool, dict]:
    """The ``moments3="auto"`` decision and its record for ``meta['torque_degree_rule']``."""
    chi2, pv = moments3_significance(u, cov_u)
    keep = pv < p
    return keep, {"rule": f"degree-3 moments kept when u^T C_u^-1 u exceeds the chi2(7) "
                          f"quantile at p = {p:g}", "chi2": chi2, "p_value": pv, "kept": keep}


def moments3_rule(est) -> tuple[bool, dict]:
    """Whether the degree-3 fit ``est`` sees its moments: ``u^T C_u^-1 u`` significant at
    ``MOMENTS3_P`` (:func:`keep_moments3`), or on noise-free data ``max |T3/Ixx|`` above
    ``MOMENTS3_MIN_M`` (the Cramér–Rao bound's rule: the sigmas are rounding floors)."""
    m3 = est.meta["moments3"]
    if est.meta.get("noise_free"):
        size = float(np.max(np.abs(m3["x"])))
        keep = size > MOMENTS3_MIN_M
        return keep, {"rule": f"noise-free data: degree-3 moments kept when max |T3/Ixx| > "
                              f"{MOMENTS3_MIN_M:g} m (as the Cramér–Rao bound)",
                      "max_abs_m": size, "kept": keep}
    return keep_moments3(m3["coordinates"], m3["covariance_coordinates"])


def fit_torque_degree(fit, moments3, warm=None, **kw):
    """Run ``fit(degree3=bool, **kw)`` at the degree ``moments3`` asks for ("auto": with the
    degree-3 moments, again without them when they are not significant). The returned estimate's
    warnings are re-issued (those of a discarded fit are not) and the rule is recorded in
    ``meta['torque_degree_rule']``. ``fit`` may return a tuple whose first item is the
    estimate. ``fit`` must put the moments' coordinates and their
    covariance in ``meta['moments3']['coordinates' | 'covariance_coordinates']``.
    ``warm``: optional ``callable(first result) -> dict`` of keyword overrides for the degree-2
    refit (e.g. start it from the degree-3 solution instead of recomputing the start)."""
    mode = moments3_mode(moments3)
    if mode != "auto":
        return fit(degree3=mode == "on", **kw)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = fit(degree3=True, **kw)
    keep, rule = moments3_rule(res[0] if isinstance(res, tuple) else res)
    if not keep:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = fit(degree3=False, **{**kw, **(warm(res) if warm is not None else {})})
    for w in caught:
        warnings.warn(w.message, w.category, stacklevel=4)
    (res[0] if isinstance(res, tuple) else res).meta["torque_degree_rule"] = rule
    return res
