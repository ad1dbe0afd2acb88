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
paper's far window, all at 5 s cadence. Noise-free data use k = 1. The chosen k, the scores,
the predicted EIV bias and the estimated truncation are in ``meta``.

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
see the ``moments3`` option); ``meta['torque_degree']`` says which was used.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ...body.mass_model import RATIO_NAMES
from ...core.invert.attitude_batch import (
    torque_and_gradient,
)
from ...core.invert.euler import euler_design_matrix
from ...errors import EstimateWarning, EstimationError
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.stencil import auto_spacing, check_uniform, spaced_derivative
from ..common.trust import (
    TRUST_STATUS,
    fit_torque_degree,
)
from ..common.wls import (
    FLOOR_REL,
    geometry,
    gyro_jacobian,
    inertia_matrix,
    observability_status,
    regularise,
    relative_errors,
    sigma_floors,
    skew,
    that_vector,
    validate_common,
    warn_status,
    weighted_solve,
)
from ..orbit import resolve_com
from . import linear_errors as E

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

def _design(w, wd, r_b, att_var, gm, moments3, B3):
    """Design rows (n, 3, 6 [+ 7]). ``att_var`` (n,): mean attitude variance per component
    (rad^2): the torque columns are divided by their mean shrink under random attitude errors,
    ``E[Y_l(R(e) u)] = exp(-l(l+1) sigma^2 / 2) Y_l(u)`` (degree-l pattern: 1 + 3 sigma^2 for the
    quadrupole, 1 + 6 sigma^2 for the octupole), removing that second-order bias."""
    z = np.zeros_like(w)
    r_b = np.ascontiguousarray(r_b)
    A6 = euler_design_matrix(np.ascontiguousarray(w), np.ascontiguousarray(wd), r_b, float(gm))
    if att_var is not None and np.any(att_var):
        A_tau = euler_design_matrix(z, z, r_b, float(gm))  # -torque columns only
        A6 = A6 + (3.0 * att_var)[:, None, None] * A_tau
    if not moments3:
        return A6
    D = M3.torque3_design(r_b, gm) @ B3  # (n, 3, 7)
    if att_var is not None:
        D = D * (1.0 + 6.0 * att_var)[:, None, None]
    return np.concatenate([A6, -D], axis=2)


def linear(win, *, gm, truth=None, gen=None, seed=None, order=4, spacing="auto",
           com_offset="fit", moments3=False, moments3_truth=None, trunc_tol=1e-9,
           snr_min=10.0, std_max=0.01, reweight=2, eiv_correction=True,
           systematics=True, octupole_bound=None) -> InertiaEstimate:
    """Engine of ``invert_inertia(method="linear")`` (closed form; module docstring).

    With ``moments3="auto"`` the fit runs with the degree-3 moments and, when they are not
    significant, again without them (:func:`_linear_fixed`). With ``moments3="auto"`` and an
    ``octupole_bound`` the degree follows the a-priori bound instead (issue 7 item 3, the rule
    of the Cramér–Rao bound): degree 2 unless an octupole within the bound could bias it by more
    than ``BIAS_MAX_FRAC`` sigma (or the degree-3 shift test rejects it), else degree 3."""
    kw = {"win": win, "gm": gm, "truth": truth, "seed": seed, "order": order,
          "spacing": spacing, "com_offset": com_offset, "moments3_truth": moments3_truth,
          "trunc_tol": trunc_tol, "snr_min": snr_min, "std_max": std_max, "reweight": reweight,
          "eiv_correction": eiv_correction, "systematics": systematics}
    if moments3 == "auto" and octupole_bound is not None:
        return E.degree_by_bound(_linear_fixed, kw, float(octupole_bound))
    return fit_torque_degree(_linear_fixed, moments3, octupole_bound=octupole_bound, **kw)


def _linear_fixed(*, win, gm, truth=None, seed=None, order=4, spacing="auto", com_offset="fit",
                  moments3=False, moments3_truth=None, trunc_tol=1e-9, snr_min=10.0,
                  std_max=0.01, reweight=2, eiv_correction=True, systematics=True,
                  octupole_bound=None):
    """The closed-form fit at a fixed torque degree (options as :func:`linear`).

    Options
    -------
    order : int
        Stencil order (4: the paper's five-point stencil).
    spacing : int or "auto"
        Stencil step in samples (see the module docstring for the automatic choice).
    com_offset : "fit", None, (3,) or ComOffsetEstimate
        Centre-of-mass offset used in ``r_B = R^T r_o + c``: "fit" (default) runs the joint
        orbit + offset fit (:mod:`flybyinv.invert.offset.joint`) on the same window; None uses the
        reference point (the paper; biases the ratios at ~1e-6 near perigee).
    moments3 : bool or "auto"
        Also estimate the seven observable degree-3 moments (``meta['moments3']``); "auto":
        when significant. Default False: the stencil truncation aliases into the octupole
        columns (spurious "significant" moments of ~5e3 m on a body with none), so the
        significance rule cannot choose for this estimator; the model-adequacy test (status
        -5) flags a missing octupole instead.
    moments3_truth : (10,), optional
        True ``T3 / Ixx`` (m) for the errors of the moments (their observable part).
    trunc_tol, snr_min, std_max : float
        Truncation bound ``|K| (k h / tau)^order`` of the starting spacing (only used for the
        weights' tensor; ``tau = min(|r|/|v|, 1/|omega|)``); response test (status -1 below
        ``snr_min`` times the derivative noise); conditioning test (status -2 when a ratio's
        1-sigma exceeds ``std_max``).
    reweight : int
        Reweighting passes (weights depend on the tensor through the gyroscopic and torque
        terms).
    eiv_correction : bool
        Subtract the predicted leading-order errors-in-variables bias (default; off on
        noise-free data).
    systematics : bool
        Add the predicted biases to the covariance (default; module docstring).
    octupole_bound : float, optional
        A-priori bound on ``|T_3| / Ixx`` (m; 0.3 x the body's largest radius is generous): at
        degree 2 the worst-case octupole bias is bounded and flagged (status -6); without it the
        estimate warns when an octupole under 10 m would bias it (:mod:`.linear_errors`).
    """
    t_wall = time.perf_counter()
    h = check_uniform(win.t)
    s_r, _s_v, s_a, s_w, noise_free = sigma_floors(win)
    c, c_source, com_est = resolve_com(win, com_offset, gm)
    R, s, r_b = geometry(win, c)
    ctx = _Context(win, h, order, gm, moments3, s, r_b, R, s_w, s_a, s_r)
    k0, tau = auto_spacing(win, h, order, noise_free, trunc_tol, gm)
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
        # (truncation of D_k estimated as (D_2k - D_k) / (2^order - 1); absolute ratio errors)
        ladder = {}
        best = None
        for k in ctx.ladder():
            cand = ctx.solve(k, diagnostics=True)
            ladder[k] = cand["score"]
            if best is None or cand["score"] < best["score"]:
                best = cand
            elif cand["score"] > 10.0 * best["score"]:
                break  # truncation grows as k^order: no later candidate can win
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
        S_c = np.einsum("kix,kij->xj", sol["G"], ctx.maps["Gt"][idx])  # d x / d c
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
    status = observability_status(sig, response / max(floor, 1e-300), snr_min, std_max,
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
        "torque_degree": 3 if moments3 else 2,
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
    if moments3:
        meta["moments3"] = M3.summarise(x[5:], cov[5:, 5:], moments3_truth)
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
    if not moments3 and not noise_free and status > 0:
        ctx3 = _Context(win, h, order, gm, True, s, r_b, R, s_w, s_a, s_r)
        ctx3.set_tensor(np.r_[x[:5], np.zeros(ctx3.B3.shape[1])])
        status = E.octupole_checks(meta, status, lambda: ctx3.solve(k, diagnostics=True), x,
                                   cov_noise, cov, octupole_bound)
    return InertiaEstimate(
        x=ratios, names=RATIO_NAMES, truth=truth, errors=relative_errors(ratios, truth),
        fitness=chi2, nit=1 + reweight, nfev=ctx.nsolve, wall_time=time.perf_counter() - t_wall,
        method="linear", seed=seed, status=status, message=STATUS[status], history_x=ratios[None],
        history_f=np.array([chi2]), covariance=cov[:5, :5], covariance_reason="", meta=meta)


class _Context:
    """Data of one window and the weighted solve at a given stencil spacing.

    The per-sample noise maps (torque gradient, gyroscopic Jacobian, torque-column gradients)
    depend on the tensor only through the weights; they are computed once, at the tensor of
    the first reweighted solve (``set_tensor``), for every sample, and indexed per spacing."""

    def __init__(self, win, h, order, gm, moments3, s, r_b, R, s_w, s_a, s_r):
        self.win, self.h, self.order, self.gm, self.moments3 = win, h, order, gm, moments3
        self.s, self.r_b, self.R = s, r_b, R
        self.s_w, self.s_a, self.s_r = s_w, s_a, s_r
        self.B3 = M3.observable_basis()
        self.degree = 3 if moments3 else 2
        self.nsolve = 0
        self._cache = {}
        self.maps = None

    def set_tensor(self, x):
        """Per-sample maps at the tensor ``x`` (all samples)."""
        Ihat = inertia_matrix(x[:5])
        That = that_vector(x[:5], self.B3 @ x[5:] if self.moments3 else None)
        tau, Gt = torque_and_gradient(self.r_b, That, self.degree, self.gm)
        w = self.win.omega
        self.maps = {
            "Ihat": Ihat, "tau": tau, "Gt": Gt, "Gam": gyro_jacobian(Ihat, w),
            "Matt": -Gt @ skew(self.s), "Mr": -Gt @ np.swapaxes(self.R, 1, 2),
            "Gcols": E.torque_column_gradients(self.r_b, self.gm, self.moments3, self.B3),
            "Srb": (E.congruence(skew(self.s), self.s_a ** 2)
                    + E.congruence(np.swapaxes(self.R, 1, 2), self.s_r ** 2)),
        }

    def ladder(self):
        n, out, k = self.win.t.size, [], 1
        # the stencil span (order k h) at most a tenth of the window
        while 10 * self.order * k < n and n - 2 * self.order * k > 10 * (6 + 7 * self.moments3):
            out.append(k)
            k *= 2
        return out or [1]

    def _geometry(self, k):
        if k not in self._cache:
            idx, wd, offs, cw = spaced_derivative(self.win.omega, self.h, self.order, k)
            S_st = np.zeros_like(wd)
            for j, cj in zip(offs, cw):
                S_st += cj * cj * (self.s_w[idx + j * k] ** 2 + self.s_w[idx - j * k] ** 2)
            S_st /= (k * self.h) ** 2
            att_var = np.mean(self.win.sigma_att[idx] ** 2, axis=1)
            A = _design(self.win.omega[idx], wd, self.r_b[idx], att_var, self.gm,
                        self.moments3, self.B3)
            self._cache = {k: (idx, wd, offs, cw, S_st, A)}  # keep one spacing in memory
        return self._cache[k]

    def _cov(self, idx, S_st):
        m = self.maps
        Ihat, Gam, Matt, Mr = m["Ihat"], m["Gam"][idx], m["Matt"][idx], m["Mr"][idx]
        C = ((Ihat[None] * S_st[:, None, :]) @ Ihat.T
             + E.congruence(Gam, self.s_w[idx] ** 2) + E.congruence(Matt, self.s_a[idx] ** 2)
             + E.congruence(Mr, self.s_r[idx] ** 2))
        # second order in the attitude error (~ sigma_att^2 |tau|): the first-order torque error
        # has no component along one direction, which must not get an unbounded weight
        C += (self.second_order_var(idx))[:, None, None] * np.eye(3)
        return regularise(C)

    def second_order_var(self, idx):
        """Variance (n,) of the second-order torque error from the attitude noise,
        ``(sigma_att^2 |tau|)^2`` per component, in the weights and in the covariance alike."""
        a2 = np.sum(self.s_a[idx] ** 2, axis=1) * np.linalg.norm(self.maps["tau"][idx], axis=1)
        return a2 ** 2

    def solve(self, k, weights=True, diagnostics=False):
        idx, wd, offs, cw, S_st, A = self._geometry(k)
        if not weights or self.maps is None:
            C = np.einsum("ij,kj->kij", np.eye(3), S_st + (FLOOR_REL * np.abs(wd)).max() ** 2)
        else:
            C = self._cov(idx, S_st)
        x, Hinv, G, white, sv, chi2, singular = weighted_solve(A, C)
        self.nsolve += 1
        out = {"k": k, "x": x, "Hinv": Hinv, "G": G, "white": white, "sv": sv, "chi2": chi2,
               "singular": singular, "idx": idx, "wd": wd, "S_st": S_st}
        if not diagnostics:
            return out
        m = self.maps
        Ihat = m["Ihat"]
        n = self.win.t.size
        cov = E.sandwich(G, Ihat, m["Gam"][idx], m["Matt"][idx], m["Mr"][idx], idx, offs, cw, k,
                        self.h, self.s_w, self.s_a[idx], self.s_r[idx], n)
        cov2 = E.weighted_gram(G, np.repeat(self.second_order_var(idx)[:, None], 3, axis=1))
        cov += cov2
        out["second_order_share"] = float(np.max(np.diag(cov2)[:5] / np.maximum(
            np.diag(cov)[:5], 1e-300)))
        eiv = E.eiv_bias(C, Hinv, Ihat, self.win.omega[idx], S_st, self.s_w[idx], m["Gt"][idx],
                        m["Gcols"][idx], m["Srb"][idx])
        # truncation of D_k estimated from D_2k on the samples where it exists
        trunc, out["idx2"] = np.zeros(x.size), None
        mm = self.order // 2
        if n - 2 * mm * 2 * k > 2:
            idx2, wd2, _, _ = spaced_derivative(self.win.omega, self.h, self.order, 2 * k)
            d = np.zeros_like(wd)
            pos = idx2 - idx[0]
            d[pos] = (wd2 - wd[pos]) / (2 ** self.order - 1)
            trunc = -np.tensordot(G, d @ Ihat.T, axes=([0, 1], [0, 1]))
            out["idx2"] = idx2
        # absolute errors of the ratios (i.e. relative to Ixx)
        out.update(offs=offs, cw=cw, cov=cov, eiv=eiv, trunc=trunc, score=float(np.sum(
            np.diag(cov)[:5] + trunc[:5] ** 2 + (0.1 * eiv[:5]) ** 2)))
        return out


def validate_options(options, truth):
    """Options of ``invert_inertia(method="linear")``."""
    validate_common(options, truth)
    sp = options.get("spacing", "auto")
    if sp != "auto" and (isinstance(sp, bool) or not isinstance(sp, (int, np.integer)) or sp < 1):
        raise EstimationError(f"`spacing` must be 'auto' or an integer >= 1 (samples), got {sp!r}")
    tt = options.get("trunc_tol", 1e-9)
    if not (isinstance(tt, (int, float)) and tt > 0):
        raise EstimationError(f"`trunc_tol` must be > 0, got {tt!r}")
    ob = options.get("octupole_bound")
    if ob is not None and (isinstance(ob, bool) or not isinstance(ob, (int, float, np.floating))
                           or not math.isfinite(ob) or ob < 0):
        raise EstimationError(f"`octupole_bound` must be a finite number >= 0 (m, the bound on "
                              f"|T3|/Ixx), got {ob!r}")
    for name in ("systematics", "eiv_correction"):
        if not isinstance(options.get(name, True), (bool, np.bool_)):
            raise EstimationError(f"`{name}` must be True or False, got {options[name]!r}")
    rw = options.get("reweight", 2)
    if isinstance(rw, bool) or not isinstance(rw, (int, np.integer)) or rw < 0:
        raise EstimationError(f"`reweight` must be an integer >= 0, got {rw!r}")
