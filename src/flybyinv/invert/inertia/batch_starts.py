"""Starts of the batch fit on gapped passes: a degree-2 first pass, then degree 3 from it
(issue 16, item 2; docs/method-notes.md, "Starts of the batch fit").

Why. On the Goldstone plan of the 2029 encounter (two passes, 60 s cadence, a 30-min gap at
perigee) the closed-form start (:func:`~flybyinv.invert.inertia.segmented.linear_start`) has no
third-body torque, and the second pass holds the lunar passage, where the Moon's tidal torque
exceeds the Earth's: that pass's closed form is ~0.2 off in Iyy/Ixx (degree 2; 1.5 with the
octupole), the combined one 1e-2 (thousands of its sigma). From there the degree-3 fit lands in
a wrong basin (its octupole absorbs the misfit), the adequacy test rejects it (status -5) on
most draws; the degree-2 fit from the same start converges, and the degree-3 fit from the
degree-2 solution too.

Strategy (:func:`staged_fit`):

1. Closed-form start at degree 2, per pass (:func:`closed_form_starts`), judged *reliable* when
   its status is positive (every pass's and the combination's) and the passes agree:
   ``max_k |x_i,k - x_j,k| / sqrt(s_i,k^2 + s_j,k^2)`` below the two-sided normal quantile at
   ``P_START / 5`` (3.9 sigma).
2. Degree-2 pass (:func:`degree2_pass`): Levenberg–Marquardt from the closed form. Where it is
   unreliable, from several starts in turn — the combined closed form, each pass's (positive
   status first, then the most precise), then draws ``x_best + s ⊙ z``, ``z ~ N(0, 1)`` from the
   front end's ``rng`` (``s`` the spread of the starts and solutions so far, at least
   ``SPREAD_MIN_SIGMA`` sigma) — until a second start reaches the best minimum (all ratios
   within ``SAME_MINIMUM`` sigma) or ``n_starts`` fits ran. The lowest chi-square wins; a
   distinct minimum (> 1 sigma away) within ``AMBIGUOUS_DCHI2`` of it makes the estimate "not
   observable" (-2): the data cannot tell the two apart.
3. Degree-3 fit from the degree-2 solution (``u = 0``, or the prior's ``u``), same orbit and grid.
4. Torque degree, ``moments3="auto"`` (:func:`choose_degree`). The degree-3 fit is *rejected*
   when its status is not positive while the degree-2 one's is, its least squares stopped at
   ``max_nfev``, or its chi-square exceeds the degree-2 one (a nested model started at the
   degree-2 minimum cannot fit worse unless the solve failed): then the degree-2 answer, said in
   the message and ``meta['start_strategy']['fallback']`` (flagged biased, -6, when degree 3
   was needed by the rule below). Otherwise degree 3 is kept when its moments are significant
   (:func:`~flybyinv.invert.common.trust.moments3_rule`), *or* the ratios moved between the
   fits beyond their sigma — Hausman's ``H = d^T (C3 - C2)^+ d``, ``d = x3 - x2``, against
   chi2(rank) at ``MOMENTS3_P`` — *or* the degree-2 sigma is not protected from an octupole the
   data cannot see (:func:`octupole_sensitivity`: one smaller than ``OCTUPOLE_SMALL_M`` = 10 m
   biases a degree-2 ratio by ``BIAS_MAX_FRAC`` = 0.3 sigma). On the Goldstone plan that is
   0.3-0.9 m: a rubble pile's 15 m octupole, not significant (Wald chi2 3-14 on 7 dof, Hausman
   3-14 on 5), put the degree-2 ratios 4-6 sigma off in 5 of 8 draws with every test passed;
   the degree-3 answer was within 2.4 sigma.
5. Per-pass adequacy (:func:`check_passes`): the fit statistics of each pass at
   ``P_MODEL / n_passes`` (Bonferroni: the same false-alarm rate per estimate). A torque or
   force term missing on one pass (the Moon's on the lunar pass) raises that pass's chi-square
   or leaves structure there that the whole-arc test dilutes.

Everything is recorded in ``meta['start_strategy']``: the closed form's verdict, every start
(source, start, solution, chi-square, evaluations), the draws, the degree-3 verdict, the
fall-back.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
import warnings

import numpy as np
from scipy import stats

from ...errors import EstimationError, ObservabilityWarning
from ..common.adequacy import P_MODEL, ModelErrorWarning, fit_statistics
from ..common.segments import segment_slices
from ..common.trust import (
    MOMENTS3_P,
    STATUS_BIASED,
    STATUS_MODEL_REJECTED,
    flag,
    moments3_mode,
    moments3_rule,
)
from .batch_setup import N_STARTS, normal_inverse
from .linear_errors import BIAS_MAX_FRAC, OCTUPOLE_SMALL_M

SAME_MINIMUM = 0.1
"""Two solutions are the same minimum when every ratio agrees within this many sigma (LM
converges to ~1e-4 sigma; distinct minima of this problem lie many sigma apart)."""

P_START = 1e-3
"""Significance of the disagreement between the passes' closed forms (5 ratios, two-sided)."""

AMBIGUOUS_DCHI2 = float(stats.chi2.isf(P_START, 1))
"""A distinct minimum whose chi-square exceeds the best by less than this (10.8: a likelihood
ratio test at ``P_START``) cannot be rejected: the estimate is ambiguous."""

NOISE_FREE_SCALE = 1e-9
"""On noise-free data, the scale of "the same minimum" and of the random spread (the noise-free
tests ask 1e-8 of the truth; LM reaches ~1e-12)."""

STAGED_TOL = {"xtol": 1e-10, "ftol": 1e-10}
"""LM tolerances of the staged fits: a step that lowers chi-square by less than 1e-10 of it
(5e-7 on the Goldstone plan) ends the fit. The continuous-arc path's 1e-12 / 1e-14 only added
rejected trial steps there (the same solution to the last bit on 4 draws, 1-2 evaluations
more per fit)."""

SPREAD_MIN_SIGMA = 10.0
"""Least spread (in the best solution's sigma) of the random starts."""


def closed_form_starts(fit):
    """Degree-2 start candidates ``[(source, ratios (5,))]`` and the closed form's record.

    ``fit``: the :class:`~flybyinv.invert.inertia.batch_fit.ArcFit` (its ``start`` when given:
    the only candidate, trusted as the user's choice)."""
    if fit.options.start is not None:
        x = np.array(getattr(fit.options.start, "x", fit.options.start), dtype=float)
        return [("given", x)], {"reliable": True, "reasons": ["start given"]}
    lin = fit.closed_form(False)
    if lin is None or not np.all(np.isfinite(lin.x)):
        raise EstimationError("the batch fit needs starting ratios: the closed-form start "
                              "failed (non-uniform sampling?); pass `start=` (5,) ratios")
    cands = [("linear (closed form)", np.array(lin.x, dtype=float))]
    reasons = []
    if lin.status <= 0:
        reasons.append(f"closed-form status {lin.status}: {lin.message}")
    rec = {"x": np.asarray(lin.x).tolist(), "status": int(lin.status)}
    passes = [p for p in (lin.meta.get("segments") or []) if isinstance(p, dict)]
    if len(passes) > 1 and not fit.noise_free:  # noise-free sigmas are rounding floors
        z_max = 0.0
        for a, b in itertools.combinations(passes, 2):
            s2 = np.square(a["sigma"]) + np.square(b["sigma"])
            with np.errstate(divide="ignore", invalid="ignore"):
                z = np.abs(np.subtract(a["x"], b["x"])) / np.sqrt(s2)
            z_max = max(z_max, float(np.nanmax(np.where(np.isfinite(z), z, np.inf))))
        z_crit = float(stats.norm.isf(P_START / (2 * 5)))
        rec.update(pass_disagreement_sigma=z_max, pass_disagreement_limit=z_crit)
        if z_max > z_crit:
            reasons.append(f"the passes' closed forms disagree by {z_max:.3g} sigma "
                           f"(limit {z_crit:.2f})")
        order = sorted(passes, key=lambda p: (p["status"] <= 0, float(np.sum(p["sigma"]))))
        cands += [(f"linear (closed form), pass {p['window_s'][0]:.0f}-{p['window_s'][1]:.0f} s",
                   np.array(p["x"], dtype=float)) for p in order]
        rec["passes"] = passes
    rec.update(reliable=not reasons, reasons=reasons)
    return cands, rec


def degree2_pass(fit, prob, cands, reliable, gen, n_starts):
    """The degree-2 fit from the candidates (module docstring, step 2).

    Returns ``(least-squares result, source, start ratios, record)``."""
    x_att = np.r_[np.zeros(3), fit.win.omega[0]]
    runs = []  # (result, source, start, sigma of the ratios at the solution or None)
    queue = list(cands if not reliable else cands[:1])
    draws = []
    confirmed = None if reliable else False

    def sigma_at(k):
        """Sigma of the ratios at solution ``k`` (at least NOISE_FREE_SCALE on noise-free
        data, whose sigmas are rounding floors)."""
        if runs[k][3] is None:
            cov = normal_inverse(runs[k][0].jac)[0]  # the Jacobian at the solution
            sig = np.sqrt(np.clip(np.diag(cov)[6:11], 1e-300, None))
            runs[k] = (*runs[k][:3], np.maximum(sig, NOISE_FREE_SCALE) if fit.noise_free
                       else sig)
        return runs[k][3]

    def same(i, j):
        return bool(np.max(np.abs(runs[i][0].x[6:11] - runs[j][0].x[6:11]) / sigma_at(i))
                    <= SAME_MINIMUM)

    best = 0
    while len(runs) < max(int(n_starts), 1):
        if queue:
            source, x0 = queue.pop(0)
        elif reliable:
            break
        else:  # random draw about the best, as wide as the starts and solutions disagree
            xb = runs[best][0].x[6:11]
            spread = np.max([np.abs(np.r_[r[2]] - xb) for r in runs]
                            + [np.abs(r[0].x[6:11] - xb) for r in runs], axis=0)
            spread = np.maximum(spread, SPREAD_MIN_SIGMA * sigma_at(best))
            x0 = xb + spread * gen.standard_normal(5)
            draws.append(x0.tolist())
            source = f"random draw {len(draws)} (rng)"
        runs.append((prob.solve(np.r_[x_att, x0], fit.options.max_nfev, **STAGED_TOL), source,
                     np.asarray(x0), None))
        new = len(runs) - 1
        if runs[new][0].cost < runs[best][0].cost:
            best = new
        if reliable:
            break
        others = [k for k in range(len(runs)) if k != best and runs[k][0].status > 0]
        if runs[best][0].status > 0 and any(same(best, k) for k in others):
            confirmed = True
            break
    chi2_best = 2.0 * runs[best][0].cost
    ambiguous = []
    if len(runs) > 1 and not fit.noise_free:
        for k, r in enumerate(runs):
            if k == best or r[0].status <= 0:
                continue
            far = np.max(np.abs(r[0].x[6:11] - runs[best][0].x[6:11]) / sigma_at(best))
            if far > 1.0 and 2.0 * r[0].cost - chi2_best < AMBIGUOUS_DCHI2:
                ambiguous.append({"source": r[1], "x": r[0].x[6:11].tolist(),
                                  "delta_chi2": 2.0 * r[0].cost - chi2_best,
                                  "distance_sigma": float(far)})
    record = {"starts": [{"source": r[1], "x_start": np.asarray(r[2]).tolist(),
                          "x": r[0].x[6:11].tolist(), "chi2": 2.0 * r[0].cost,
                          "nfev": int(r[0].nfev), "lsq_status": int(r[0].status)} for r in runs],
              "best": runs[best][1], "confirmed": confirmed, "random_draws": draws,
              "ambiguous": ambiguous}
    return runs[best][0], runs[best][1], runs[best][2], record


def hausman(est2, est3):
    """Shift of the ratios between the degree-2 and degree-3 fits in their sigma:
    ``H = d^T (C3 - C2)^+ d``, ``d = x3 - x2``, against chi2(rank of ``C3 - C2``) (under the
    degree-2 model both are consistent and degree 2 is efficient, so ``Cov d = C3 - C2``)."""
    d = np.asarray(est3.x) - np.asarray(est2.x)
    w, V = np.linalg.eigh(np.asarray(est3.covariance) - np.asarray(est2.covariance))
    keep = w > 1e-9 * max(float(w.max()), 1e-300)
    h = float(np.sum((V[:, keep].T @ d) ** 2 / w[keep]))
    dof = int(np.sum(keep))
    return {"chi2": h, "dof": dof, "p_value": float(stats.chi2.sf(h, max(dof, 1)))}


def octupole_sensitivity(est2, est3):
    """The octupole ``|T3/Ixx|`` (m) that biases the degree-2 ratios by ``BIAS_MAX_FRAC``
    sigma: ``x_m,i = BIAS_MAX_FRAC sigma_2,i / |K_i|`` with ``K = P_23 P_33^-1`` the regression
    of the ratios on the moment coordinates in the degree-3 fit's noise covariance ``P`` (the
    degree-2 ratios are biased by ``-K u`` for a true octupole ``u``; as ``linear``'s
    :func:`~flybyinv.invert.inertia.linear_errors.octupole_sensitivity`). ``unprotected`` when
    the smallest is below ``OCTUPOLE_SMALL_M`` (a ~100 m irregular body has ~8 m)."""
    P = np.asarray(est3.meta["covariance_noise_only"], dtype=float)
    K = P[6:11, 11:] @ np.linalg.pinv(P[11:, 11:], hermitian=True)
    per_m = np.linalg.norm(K, axis=1)
    x_m = BIAS_MAX_FRAC * np.sqrt(np.diag(est2.covariance)) / np.maximum(per_m, 1e-300)
    return {"bias_per_m": per_m.tolist(), "octupole_for_threshold_m": x_m.tolist(),
            "small_m": OCTUPOLE_SMALL_M, "unprotected": bool(np.min(x_m) < OCTUPOLE_SMALL_M)}


def choose_degree(est2, est3):
    """``(keep degree 3, rule record, fall-back reasons)`` (module docstring, step 4)."""
    reasons = []
    if est3.status <= 0 and est2.success:
        reasons.append(f"status {est3.status} ({est3.message})")
    if est3.meta["lsq_status"] == 0:
        reasons.append("its least squares stopped at max_nfev")
    prior = est3.meta.get("moments3_prior")
    prior0 = 0.0 if prior is None else float(np.sum(np.square(np.divide(prior["u"],
                                                                        prior["sigma"]))))
    if est3.fitness > est2.fitness + prior0 + max(1.0, 1e-9 * est2.fitness):
        reasons.append(f"its chi-square {est3.fitness:.6g} exceeds the degree-2 fit's "
                       f"{est2.fitness:.6g}")
    keep, rule = moments3_rule(est3)
    rule = dict(rule, significant=bool(keep))
    if not est3.meta.get("noise_free"):
        rule["hausman"] = hausman(est2, est3)
        rule["octupole_check"] = octupole_sensitivity(est2, est3)
        rule["rule"] += (f"; or when the ratios move between the degree-2 and degree-3 fits "
                         f"beyond their sigma (Hausman chi2 at p = {MOMENTS3_P:g}); or when an "
                         f"octupole smaller than {OCTUPOLE_SMALL_M:g} m would bias the degree-2 "
                         f"ratios by {BIAS_MAX_FRAC:g} sigma")
        keep = (keep or rule["hausman"]["p_value"] < MOMENTS3_P
                or rule["octupole_check"]["unprotected"])
    if reasons:
        keep = False
        rule["fallback"] = "degree-3 fit rejected: " + "; ".join(reasons)
    rule["kept"] = bool(keep)
    return bool(keep), rule, reasons


def check_passes(meta, status, white, t, n_params, noise_free):
    """Status -5 when the residuals of one pass reject the model (module docstring, step 5);
    the per-pass statistics in ``meta['fit_per_pass']`` (nothing on a continuous arc)."""
    slices = segment_slices(t)
    if len(slices) < 2:
        return status
    p = P_MODEL / len(slices)
    rows = []
    for sl in slices:
        m = sl.stop - sl.start
        fs = fit_statistics(white[sl], round(n_params * m / len(t)), noise_free=noise_free,
                            p_threshold=p)
        rows.append({"window_s": [float(t[sl.start]), float(t[sl.stop - 1])], **{
            k: fs[k] for k in ("chi2", "dof", "chi2_reduced", "chi2_pvalue", "binned_pvalue",
                               "model_error_suspected", "p_threshold")}})
    meta["fit_per_pass"] = rows
    bad = [r for r in rows if r["model_error_suspected"]]
    if bad:
        what = "; ".join(f"{r['window_s'][0]:.0f}-{r['window_s'][1]:.0f} s: reduced chi-square "
                         f"{r['chi2_reduced']:.3g} (p = {r['chi2_pvalue']:.2g}), binned p = "
                         f"{r['binned_pvalue']:.2g}" for r in bad)
        status = flag(meta, status, STATUS_MODEL_REJECTED,
                      f"batch: the residuals of a pass reject the model ({what}; threshold "
                      f"{p:.2g} per pass): a force or torque term missing on that pass, or its "
                      "noise model wrong", ModelErrorWarning, stacklevel=5)
    return status


def prefer_staged(classic, staged) -> bool:
    """Whether the staged retry beats a rejected closed-form-start fit: trusted where the first
    was not, or a lower chi-square."""
    return (staged.success and not classic.success) or staged.fitness < classic.fitness


def staged_fit(fit, moments3, gen, n_starts=N_STARTS):
    """The staged batch fit (module docstring): ``(estimate, q_fit, omega_fit, shared)``.

    ``fit``: the :class:`~flybyinv.invert.inertia.batch_fit.ArcFit` of the data; ``gen``: the
    random source of the multi-start draws."""
    mode = moments3_mode(moments3)
    cands, cf = closed_form_starts(fit)
    x_att = np.r_[np.zeros(3), fit.win.omega[0]]
    fit.make_arc(x_att, cands[0][1], np.zeros(0), refine="predict")
    prob2 = fit.problem(0)
    res2, source2, x0_2, rec2 = degree2_pass(fit, prob2, cands, cf["reliable"], gen, n_starts)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out, chosen = fit.finish(prob2, res2, source2, x0_2), list(caught)
    record = {"strategy": "staged: degree-2 first pass, then degree 3 from it",
              "closed_form": cf, "degree2": rec2, "fallback": None}
    nprop = prob2.nprop
    if mode != "off":
        prob3 = fit.problem(7)
        u0 = prob3.prior_u if prob3.prior_u is not None else np.zeros(7)
        res3 = prob3.solve(np.r_[res2.x, u0], fit.options.max_nfev, **STAGED_TOL)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out3, w3 = fit.finish(prob3, res3, "degree-2 fit (staged)", res2.x[6:11]), \
                list(caught)
        nprop += prob3.nprop
        record["degree3"] = {"status": out3[0].status, "chi2": out3[0].fitness,
                             "lsq_status": out3[0].meta["lsq_status"],
                             "nfev": out3[0].nfev}
        if mode == "on":
            out, chosen = out3, w3
        else:
            keep, rule, reasons = choose_degree(out[0], out3[0])
            if keep:
                out, chosen = out3, w3
            out[0].meta["torque_degree_rule"] = rule
            if reasons:
                record["fallback"] = rule["fallback"] + "; degree-2 answer"
    for w in chosen:
        warnings.warn(w.message, w.category, stacklevel=3)
    est, q_fit, w_fit, shared = out
    meta, status = est.meta, est.status
    status = check_passes(meta, status, shared["white"], fit.win.t, len(meta["x_full"]),
                          fit.noise_free)
    if rec2["ambiguous"]:
        a = rec2["ambiguous"][0]
        status = flag(meta, status, -2,
                      f"batch: not observable — the start {a['source']!r} reaches a minimum "
                      f"{a['distance_sigma']:.3g} sigma away with a chi-square only "
                      f"{a['delta_chi2']:.3g} higher (limit {AMBIGUOUS_DCHI2:.3g}): the data do "
                      "not tell the two apart", ObservabilityWarning, stacklevel=3)
    rule = meta.get("torque_degree_rule") or {}
    oc = rule.get("octupole_check") or {}
    if record["fallback"] and (rule.get("significant") or oc.get("unprotected")):
        why = ("saw a significant octupole" if rule.get("significant") else
               f"is needed: an octupole of {min(oc['octupole_for_threshold_m']):.3g} m biases "
               f"the degree-2 ratios by {BIAS_MAX_FRAC:g} sigma")
        status = flag(meta, status, STATUS_BIASED,
                      f"batch: the degree-3 fit {why}, but it was rejected; the degree-2 ratios "
                      "may carry an octupole bias their sigma does not hold", stacklevel=3)
    record["propagations_total"] = nprop
    meta["start_strategy"] = record
    message = fit.messages[status] + (f" ({record['fallback']})" if record["fallback"] else "")
    est = dataclasses.replace(est, status=status, message=message, meta=meta,
                              wall_time=time.perf_counter() - fit.t_wall)
    return est, q_fit, w_fit, shared
