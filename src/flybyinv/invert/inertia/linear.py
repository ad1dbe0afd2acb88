"""Closed-form inertia: the Euler residual (paper Eq. 12) solved as weighted linear least squares.

Model (docs/design.md §5 conventions, tensor normalised to ``Ixx = 1``)::

    e_k = Ihat omega_dot_k + omega_k × Ihat omega_k - tau_2(Ihat; r_Bk) - GM C_3(r_Bk) m
        = A_k p,      p = [Ixx = 1, Iyy, Izz, Ixy, Ixz, Iyz, u],

with ``tau_2 = 3 GM/|r|^5 (r_B × Ihat r_B)`` (MacCullagh), ``r_B = R^T r_o + c`` (the Earth ->
centre-of-mass vector in B: ``c`` the centre-of-mass offset) and, with ``moments3=True``, the
octupole torque of the seven observable degree-3 moments ``m = B3 u`` (m;
:mod:`flybyinv.invert.common.moments3`). ``e`` is linear and homogeneous in the inertia components; fixing
``Ixx = 1`` makes it an ordinary weighted least-squares problem in the five ratios (and ``u``).

Derivative. ``omega_dot`` by the central stencil of :mod:`flybyinv.invert.common.stencil` applied with a
**spacing of k samples** (step ``k h``): ``omega_dot_i = sum_j c_j (omega_{i+jk} - omega_{i-jk}) /
(k h)``; the paper's five-point stencil (``order=4``) by default. Two errors compete:

* a short step amplifies the omega noise (``sigma sqrt(sum c^2) / (k h)``), and that noise sits in
  the design matrix itself (the ``Ihat omega_dot`` columns): an errors-in-variables (EIV) bias
  ``b = -H^-1 sum_k E[dB_k^T W_k de_k]`` that grows as ``1/k^2`` (with the paper's k = 1 and 5 s
  it is ~3 % of the ratios on the 0–40,000 s window and ~1e-6 near perigee). It is predicted
  from the noise model and subtracted (``eiv_correction``, leading order; when it exceeds
  3 sigma the correction is not trusted: status -3);
* a long step adds the stencil truncation ``K (k h)^order omega^(order+1)``, growing as
  ``k^order``; it is *estimated from the data* as ``(D_2k - D_k) / (2^order - 1)`` (Richardson)
  and propagated to the ratios.

``spacing="auto"`` (default) evaluates ``k = 1, 2, 4, ...`` (stencil span up to a tenth of the
window) and keeps the k minimising ``sum_ratios (sigma^2 + truncation^2 + (0.1 EIV)^2)``; it
picks k = 32 (160 s; 16 for the ellipsoid) on the perigee window and k = 128 (640 s) on the
paper's far window, all at 5 s cadence. The candidates are scored from the longest step down
and the search stops at a score 10x the best (the noise and EIV terms only grow as the step
shrinks): the candidates it skips cannot win (issue 23). Noise-free data use k = 1. The chosen
k, the scores, the predicted EIV bias and the estimated truncation are in ``meta``.

Weights and covariance. Each residual's 3×3 noise covariance ``C_k`` is propagated from the
observation sigmas (omega through the stencil and the gyroscopic term, attitude and position
through the torque); rows are weighted by ``C_k^-1`` (two reweighting passes). The stencil makes
neighbouring residuals correlated (they share omega samples), and the solution's covariance
accounts for it exactly to first order (sandwich): ``x = x_true - sum_k G_k^T de_k`` with
``G = W B H^-1``, and ``Cov x = sum_s Y_s Sigma_s Y_s^T`` over every noise variable ``s`` (each
omega sample enters up to ``order + 1`` residuals). Singular values of the column-scaled
whitened design are the observability diagnostic.

Bias and correlated errors in the error bar (issue 7; :mod:`.linear_errors`):
``Cov = Cov_noise + Cov_c + b_t b_t^T + diag((0.3 b_eiv)^2)`` — the offset's uncertainty as a
consider covariance (it shifts every torque row together: without it Q/dof = 1.52 on the
calibration harness), the Richardson truncation ``b_t`` (4-10 sigma at 600 s cadence) shrunk by
its own noise (positive-part James-Stein), and 30 % of the EIV correction; the second-order
attitude term of the weights is in the sandwich too, with a warning when it carries over a
quarter of a ratio's variance (nearly noise-free omega). ``meta['sigma_noise_only']`` keeps the
noise part. A left-out octupole is absorbed into the ratios and cannot be tested on the arc;
``octupole_bound`` bounds its bias (:mod:`.linear_errors`).

Torque degree: ``moments3`` False (default), True or "auto" (fit the degree-3 moments, keep them
when significant: :func:`flybyinv.invert.common.trust.fit_torque_degree`; not the default here,
see the ``moments3`` option); the estimate's ``torque_degree`` says which was used.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ...body.mass_model import RATIO_NAMES
from ...errors import EstimateWarning
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.options import boolean, integer, member, option, options_class, real
from ..common.stencil import ORDERS, auto_spacing, check_uniform
from ..common.trust import (
    TRUST_STATUS,
    fit_torque_degree,
)
from ..common.wls import (
    WlsOptions,
    geometry,
    observability_status,
    relative_errors,
    sigma_floors,
    warn_status,
)
from ..orbit import resolve_com
from . import linear_errors as E
from .linear_solve import StencilSolve

STATUS = {
    1: "solved: closed-form weighted least squares",
    -1: "not observable: the observed angular acceleration is below the noise/rounding floor "
        "(no measurable dynamical response, e.g. an isotropic body or a principal-axis spin "
        "far from Earth)",
    -2: "not observable: the design is ill-conditioned in the ratios (formal 1-sigma above "
        "`std_max`)",
    -3: "not observable: errors-in-variables regime (the predicted bias from the noise in the "
        "design exceeds 3 sigma, beyond what the leading-order correction can remove); use a "
        "longer window, a longer stencil step or method='batch'",
}
STATUS.update(TRUST_STATUS)

# --------------------------------------------------------------------------- engine

def _spacing(name, v):
    integer(1, auto=True)(name, v)


@options_class
class LinearOptions(WlsOptions):
    """Options of ``invert_inertia(method="linear")``: the closed-form weighted least squares of
    the Euler equation (module docstring). ``moments3`` defaults to False here: the stencil
    truncation aliases into the octupole columns (spurious "significant" moments of ~5e3 m on
    a body with none), so the significance rule cannot choose for this estimator; the
    model-adequacy test (status -5) flags a missing octupole instead."""

    method = "linear"
    order: int = option(4, "int", "stencil order (4: the paper's five-point stencil)",
                        check=member(ORDERS))
    spacing: int | str = option("auto", "int or 'auto'", "stencil step in samples; 'auto': the "
                                "data-driven ladder (module docstring)", check=_spacing)
    trunc_tol: float = option(1e-9, "float", "truncation bound ``|K| (k h / tau)^order`` of the "
                              "starting spacing (weights' tensor only)",
                              check=real(positive=True))
    reweight: int = option(2, "int", "reweighting passes (the weights depend on the tensor)",
                           check=integer(0))
    eiv_correction: bool = option(True, "bool", "subtract the predicted leading-order "
                                  "errors-in-variables bias (off on noise-free data)",
                                  check=boolean())
    systematics: bool = option(True, "bool", "add the predicted truncation and "
                               "errors-in-variables biases to the covariance", check=boolean())
    octupole_bound: float | None = option(None, "float or None", "a-priori bound on "
                                          "``|T3| / Ixx`` "
                                          "(m; 0.3 x the body's largest radius is generous): at "
                                          "degree 2 the worst-case octupole bias is bounded and "
                                          "flagged (status -6)",
                                          check=real(nonneg=True, none=True))

    def for_body(self, body_or_bounds, *, moments3_truth=None, digits: int | None = None):
        """These options with the octupole bound of a known body (its shape model or its
        bounding box (3, 2) m; :func:`~.linear_errors.octupole_bound_for`) when no bound is set
        and the degree-3 moments are not fitted: the one rule the CLI and the campaigns use to
        bound the bias of the octupole a degree-2 fit leaves out (issue 7)."""
        if self.octupole_bound is not None or self.moments3 is True:
            return self
        if hasattr(body_or_bounds, "points"):
            bound = E.octupole_bound_for(body_or_bounds, moments3=moments3_truth)
        else:
            bound = E.octupole_bound_for(bounds=body_or_bounds, moments3=moments3_truth)
        return self.replace(octupole_bound=bound if digits is None else round(bound, digits))


def linear(win, *, gm, truth=None, gen=None, seed=None,
           options: LinearOptions | None = None) -> InertiaEstimate:
    """Engine of ``invert_inertia(method="linear")`` (closed form; module docstring;
    :class:`LinearOptions`).

    With ``moments3="auto"`` the fit runs with the degree-3 moments and, when they are not
    significant, again without them (:func:`_linear_fixed`). With ``moments3="auto"`` and an
    ``octupole_bound`` the degree follows the a-priori bound instead (issue 7 item 3, the rule
    of the Cramér–Rao bound): degree 2 unless an octupole within the bound could bias it by more
    than ``BIAS_MAX_FRAC`` sigma (or the degree-3 shift test rejects it), else degree 3."""
    o = LinearOptions() if options is None else options
    kw = {"win": win, "gm": gm, "truth": truth, "seed": seed, "options": o}
    if o.moments3 == "auto" and o.octupole_bound is not None:
        return E.degree_by_bound(_linear_fixed, kw, float(o.octupole_bound))
    return fit_torque_degree(_linear_fixed, o.moments3, **kw)


def _linear_fixed(*, win, gm, truth=None, seed=None, options: LinearOptions, degree3: bool):
    """The closed-form fit at the torque degree ``degree3`` (True: 3) (:class:`LinearOptions`).
    """
    o = options
    order, spacing, com_offset, systematics = o.order, o.spacing, o.com_offset, o.systematics
    reweight, eiv_correction, octupole_bound = o.reweight, o.eiv_correction, o.octupole_bound
    t_wall = time.perf_counter()
    h = check_uniform(win.t)
    s_r, _s_v, s_a, s_w, noise_free = sigma_floors(win)
    c, c_source, com_est = resolve_com(win, com_offset, gm)
    R, s, r_b = geometry(win, c)
    ctx = StencilSolve(win, h, order, gm, degree3, s, r_b, R, s_w, s_a, s_r)
    if not degree3 and not noise_free:
        # the octupole checks below need the degree-3 torque-column gradients: computed once,
        # the degree-2 ones are their first five columns (bit for bit; issue 23)
        ctx.fixed.torque_columns(3)
    k0, tau = auto_spacing(win, h, order, noise_free, o.trunc_tol, gm)
    if spacing != "auto":
        k0 = int(spacing)
    # tensor for the weights: unit-weighted solve, then reweighted passes at k0
    sol = ctx.solve(k0, weights=False)
    for _ in range(reweight):
        ctx.set_tensor(sol["x"])
        sol = ctx.solve(k0)
    if ctx.maps is None:
        ctx.set_tensor(sol["x"])
    ladder = None
    if spacing == "auto" and not noise_free:
        # data-driven step: minimise sigma^2 + truncation^2 + (0.1 EIV)^2 over k = 1, 2, 4, ...
        # (truncation of D_k estimated as (D_2k - D_k) / (2^order - 1); absolute ratio errors),
        # from the longest step down: below the best step the noise and EIV terms only grow as
        # the step shrinks (as k^-2 and faster), above it the truncation grows as k^order, so
        # once a shorter step scores 10x the best no shorter one can win (on the far window the
        # best is the longest: 4 solves instead of 8)
        ladder = {}
        best = None
        for k in ctx.ladder()[::-1]:
            cand = ctx.solve(k, diagnostics=True)
            ladder[k] = cand["score"]
            if best is None or cand["score"] < best["score"]:
                best = cand
            elif cand["score"] > 10.0 * best["score"]:
                break
        ladder = dict(sorted(ladder.items()))
        k0 = best["k"]
        sol = best
    else:
        sol = ctx.solve(k0, diagnostics=True)
    k, x, cov, eiv = sol["k"], sol["x"], sol["cov"], sol["eiv"]
    white, sv, chi2, singular = (sol[key] for key in ("white", "sv", "chi2", "singular"))
    x_uncorrected = x.copy()
    if eiv_correction and not noise_free:
        x = x - eiv
    idx, wd, S_st = sol["idx"], sol["wd"], sol["S_st"]
    n_x = x.size
    cov_noise = cov
    # the offset's uncertainty (joint fit, or a given estimate with a covariance) as a consider
    # covariance: r_B = R^T r_o + c shifts every torque row together
    cov_c, consider = E.com_covariance(com_est, com_offset), None
    if cov_c is not None:
        S_c = np.tensordot(sol["G"], ctx.maps["Gt"][idx], axes=([0, 1], [0, 1]))  # dx/dc
        add, consider = E.offset_consider(S_c, cov_c)
        cov = cov + add
    b_sys = np.zeros(n_x)
    if systematics and not noise_free:
        trunc_noise = np.zeros((n_x, n_x)) if sol["idx2"] is None else E.truncation_noise(
            sol["G"], ctx.maps["Ihat"], idx, sol["idx2"], sol["offs"], sol["cw"], k, h, order,
            s_w, win.t.size)  # of the chosen step only (the ladder does not need it)
        b_sys = E.shrunk_bias(sol["trunc"], trunc_noise)
        cov = cov + np.outer(b_sys, b_sys) + np.diag((0.3 * eiv) ** 2)
    ratios = x[:5]
    sig = np.sqrt(np.clip(np.diag(cov)[:5], 0, None))
    if singular:
        sig = np.full(5, np.inf)
    # response test (as paper_pso): RMS |omega_dot| against the derivative noise floor
    response = float(np.sqrt(np.mean(np.sum(wd ** 2, axis=1))))
    floor = float(np.sqrt(np.mean(np.sum(S_st, axis=1))))
    status = observability_status(sig, response / max(floor, 1e-300), o.snr_min, o.std_max,
                                  singular)
    sig_noise = np.sqrt(np.clip(np.diag(cov_noise)[:5], 0, None))
    if status > 0 and not noise_free and np.any(np.abs(eiv[:5]) > 3.0 * sig_noise):
        status = -3
    warn_status(status, STATUS)
    fs = fit_statistics(white, n_x, stride=order * k + 1, noise_free=noise_free)
    meta = {
        "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_window": int(win.t.size),
        "n_equations": int(idx.size), "time_step_s": h, "stencil_order": order,
        "stencil_spacing": k, "stencil_step_s": k * h, "dynamical_time_scale_s": tau,
        "gm": gm, "com_offset_used": None if c is None else c.tolist(),
        "com_offset_source": c_source, "moments3": None, "singular_values": sv.tolist(),
        "condition_number": float(1.0 / sv[-1]) if sv[-1] > 0 else math.inf,
        "sigma": sig.tolist(), "fit": fs, "eiv_bias_predicted": eiv[:5].tolist(),
        "sigma_noise_only": sig_noise.tolist(),
        "systematics_in_covariance": bool(systematics and not noise_free),
        "torque_degree": 3 if degree3 else 2,
        "truncation_bias_estimated": sol["trunc"][:5].tolist(), "spacing_scores": ladder,
        "truncation_bias_in_covariance": b_sys[:5].tolist(),
        "com_offset_consider": consider,
        "eiv_corrected": bool(eiv_correction and not noise_free),
        "x_uncorrected": x_uncorrected[:5].tolist(),
        "response_rms_rad_s2": response, "response_floor_rad_s2": floor,
        "noise_free": noise_free, "covariance_note":
            "first-order propagation of the observation sigmas, stencil correlation included "
            "(sandwich); on noise-free data the sigmas are the rounding floor",
    }
    if com_est is not None:
        meta["com_fit"] = {"c": com_est["c"], "sigma_c": com_est["sigma_c"]}
    if degree3:
        meta["moments3"] = M3.summarise(x[5:], cov[5:, 5:], o.moments3_truth)
        meta["moments3"]["covariance_coordinates"] = cov[5:, 5:].tolist()
    meta["second_order_share"] = sol["second_order_share"]
    if sol["second_order_share"] > E.SECOND_ORDER_SHARE_MAX:
        msg = (f"linear: {100 * sol['second_order_share']:.0f} % of a ratio's variance comes "
               f"from the second-order attitude-noise term (the angular velocity is nearly "
               f"noise-free next to the attitude, and one torque direction per sample is "
               f"insensitive to attitude errors to first order): that sigma is a model estimate, "
               f"measured 1.5-1.8x optimistic at 1e-4 rad of attitude noise and more above; use "
               f"method='batch'")
        meta.setdefault("flags", []).append({"status": int(status), "message": msg})
        warnings.warn(msg, EstimateWarning, stacklevel=4)
    status = check_model(meta, status, fs, "linear")
    meta["octupole_bound"] = octupole_bound
    if not degree3 and not noise_free and status > 0:
        ctx3 = StencilSolve(win, h, order, gm, True, s, r_b, R, s_w, s_a, s_r,
                            fixed=ctx.fixed)
        ctx3.set_tensor(np.r_[x[:5], np.zeros(ctx3.B3.shape[1])])
        status = E.octupole_checks(meta, status, lambda: ctx3.solve(k, diagnostics=True), x,
                                   cov_noise, cov, octupole_bound)
    return InertiaEstimate(
        x=ratios, names=RATIO_NAMES, truth=truth, errors=relative_errors(ratios, truth),
        fitness=chi2, nit=1 + reweight, nfev=ctx.nsolve, wall_time=time.perf_counter() - t_wall,
        method="linear", seed=seed, status=status, message=STATUS[status], history_x=ratios[None],
        history_f=np.array([chi2]), covariance=cov[:5, :5], covariance_reason="", meta=meta)
