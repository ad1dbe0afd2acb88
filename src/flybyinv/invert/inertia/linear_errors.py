"""The error model of the closed-form inertia fit (:mod:`flybyinv.invert.inertia.linear`).

First-order propagation of every noise source to the solution (the sandwich), the leading
errors-in-variables bias, the noise of the Richardson truncation estimate and its shrinkage, the
centre-of-mass offset as a consider covariance, and the bound on the bias of a left-out octupole
(issue 7). Notation as in ``linear``: ``G_k = W_k B_k H^-1`` (n, 3, n_x), so that
``x = x_true - sum_k G_k^T de_k`` for residual errors ``de_k``.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

from ...body.mass_model import RATIO_NAMES
from ...core.invert.attitude_batch import T2_FROM_INERTIA
from ...core.invert.euler_noise import (
    congruence3,
    eiv_gradient,
    sandwich_maps,
    torque_gradient_of_columns,
)
from ...errors import EstimateWarning
from ..common.adequacy import ModelErrorWarning
from ..common.trust import STATUS_BIASED, STATUS_MODEL_REJECTED, flag

SECOND_ORDER_SHARE_MAX = 0.25
"""Above this share of a ratio's variance from the second-order attitude term, warn."""
DENSITY_CONTRAST_MARGIN = 0.5
"""The a-priori octupole bound allows, beyond the shape's own uniform-density octupole, a
density contrast of this fraction between two halves of the body (50 %: a rubble pile's
porosity contrast, or the bilobed models' 30 %, with room)."""
HALF_CONTRAST_OCTUPOLE = 5.0 / 32.0
"""``|Delta T3| / Ixx`` per unit contrast and per unit radius of one half of a uniform sphere
denser by the contrast (``int_half z^3 dV / (2/5 M R^2) = (pi R^6 / 12) / ((4 pi R^3 / 3)
(2 R^2 / 5))``): the octupole a contrast of that size can add, for a body of radius R."""


BIAS_MAX_FRAC = 0.3
"""Largest worst-case octupole bias accepted at degree 2, as a fraction of sigma."""
DEGREE3_P = 1e-3
"""Significance of the degree-3 shift test (chi-square, 5 dof)."""


def octupole_bound_for(body=None, *, bounds=None, moments3=None) -> float:
    """The a-priori bound (m) on the observable octupole ``|u| = |B3^T T3| / Ixx`` of a known
    body: its own degree-3 moments (``moments3``, ten ``T3 / Ixx`` in m; default those of
    ``body``, a MassModel with exact moments) plus the octupole a density contrast of
    :data:`DENSITY_CONTRAST_MARGIN` could add, ``margin x HALF_CONTRAST_OCTUPOLE x R`` with R the
    body's largest radius from its centre of mass (or, from ``bounds`` (3, 2) m alone, the
    largest half-extent). A uniform ellipsoid gets the margin only, not the 0.3 R of old, so
    the degree-2 fit stops false-alarming on bodies without an octupole."""
    from ..common import moments3 as M3

    if body is not None:
        p = np.asarray(body.points, dtype=float)
        radius = float(np.max(np.linalg.norm(p - np.asarray(body.com_offset), axis=1)))
        m = M3.normalised_moments3(body) if moments3 is None else moments3
    elif bounds is not None:
        radius = float(np.max(np.abs(np.asarray(bounds, dtype=float))))
        m = np.zeros(10) if moments3 is None else moments3
    else:
        raise ValueError("octupole_bound_for needs `body` or `bounds`")
    own = float(np.linalg.norm(M3.observable_basis().T @ np.asarray(m, dtype=float)))
    return own + DENSITY_CONTRAST_MARGIN * HALF_CONTRAST_OCTUPOLE * radius


def moment_regression(sol3) -> np.ndarray:
    """``K = P_23 P_33^-1`` (5, n_m): the bias of the degree-2 ratios per unit of the left-out
    moment coordinates ``u`` (m), from a degree-3 solve's ``H^-1`` (``P``)."""
    P = sol3["Hinv"]
    return P[:5, 5:] @ np.linalg.pinv(P[5:, 5:], hermitian=True)


def offset_consider(S_c, cov_c):
    """The offset's uncertainty as a consider covariance: ``(S_c Sigma_c S_c^T, summary)`` with
    ``S_c = d x / d c`` (n_x, 3) and ``Sigma_c`` (3, 3, m^2); the summary goes in the meta."""
    add = S_c @ cov_c @ S_c.T
    return add, {"sigma_c_m": np.sqrt(np.diag(cov_c)).tolist(),
                 "sigma_ratios_from_c": np.sqrt(np.clip(np.diag(add)[:5], 0, None)).tolist()}


def octupole_bias(meta, status, sol3, x, cov2, cov, bound):
    """Can an octupole within ``bound`` (m) bias the degree-2 ratios? (issue 7 item 3.)

    The closed form's residuals absorb a missing octupole torque into the ratios (45 sigma with
    reduced chi-square 0.98 was measured), and the data alone cannot bound it: with the
    degree-3 moments free the ratios' sigma is 5-50x larger on the arcs tried, near perigee and
    far from it alike. An a-priori bound on the moments can: the degree-2 ratios are biased by
    ``b = K u`` with ``K = P_23 P_33^-1`` (``P`` the degree-3 fit's ``H^-1``; the regression of
    the ratios on the omitted moments), so ``|b_i| <= |K_i| bound``. Above ``BIAS_MAX_FRAC``
    sigma: status -6 and an EstimateWarning (refit with ``moments3=True``). The Hausman shift
    ``d = x_2 - x_3`` (covariance ``C_3 - C_2`` under the degree-2 model, chi-square 5) is
    tested as well (status -5 below ``DEGREE3_P``). ``sol3``: the degree-3 solve at the same
    stencil step (``x``, ``Hinv``, ``cov``, ``eiv``); ``cov2``/``cov``: the degree-2 noise-only and
    full covariances."""
    b_max = np.linalg.norm(moment_regression(sol3), axis=1) * bound
    sig = np.sqrt(np.clip(np.diag(cov)[:5], 0.0, None))
    d = x[:5] - (sol3["x"][:5] - sol3["eiv"][:5])
    Cd = sol3["cov"][:5, :5] - cov2[:5, :5]
    w, V = np.linalg.eigh(0.5 * (Cd + Cd.T))
    keep = w > 1e-9 * max(float(w.max()), 1e-300)
    z = V.T @ d
    stat = float(np.sum(z[keep] ** 2 / w[keep]))
    dof = int(np.sum(keep))
    p = float(stats.chi2.sf(stat, dof)) if dof else 1.0
    frac = b_max / np.maximum(sig, 1e-300)
    meta["octupole_check"] = {
        "bound_m": bound, "bias_bound": b_max.tolist(), "bias_bound_over_sigma": frac.tolist(),
        "sigma_degree3": np.sqrt(np.clip(np.diag(sol3["cov"])[:5], 0.0, None)).tolist(),
        "shift_statistic": stat, "shift_dof": dof, "shift_pvalue": p}
    if p < DEGREE3_P:
        status = flag(meta, status, STATUS_MODEL_REJECTED,
                      f"linear: the degree-3 torque moves the ratios beyond their noise (shift "
                      f"chi-square {stat:.3g} on {dof} dof, p = {p:.2g} < {DEGREE3_P:g}); refit "
                      f"with moments3=True (or method='batch')", ModelErrorWarning,
                      stacklevel=5)
    i = int(np.argmax(frac))
    if frac[i] > BIAS_MAX_FRAC:
        status = flag(meta, status, STATUS_BIASED,
                      f"linear: an octupole within |T3/Ixx| <= {bound:g} m can bias "
                      f"{RATIO_NAMES[i]} by up to {b_max[i]:.3g} ({frac[i]:.3g} sigma > "
                      f"{BIAS_MAX_FRAC:g}) at degree 2; refit with moments3=True (or "
                      f"method='batch')", stacklevel=5)
    return status


def octupole_checks(meta, status, solve3, x, cov2, cov, bound):
    """The left-out octupole of a degree-2 fit: the data-side shift test always (a rejected
    shift is a verdict, -5, not an advisory), and with an a-priori ``bound`` (m) its worst-case
    bias (-6, :func:`octupole_bias`), without one the octupole that would bias it
    (:func:`octupole_sensitivity`). ``solve3()``: the degree-3 solve at the same stencil step."""
    try:
        sol3 = solve3()
    except np.linalg.LinAlgError:  # degree-3 design not solvable on this arc
        meta["octupole_check"] = None
        return status
    if bound is not None:
        return octupole_bias(meta, status, sol3, x, cov2, cov, float(bound))
    status = octupole_bias(meta, status, sol3, x, cov2, cov, 0.0)
    shift = {k: meta["octupole_check"][k] for k in ("shift_statistic", "shift_dof",
                                                    "shift_pvalue")}
    octupole_sensitivity(meta, sol3, cov)
    meta["octupole_check"].update(shift)
    return status


OCTUPOLE_SMALL_M = 10.0
"""Without ``octupole_bound``: warn when an octupole smaller than this (m, ``|T3|/Ixx``; a
~100 m irregular body has ~8 m) could bias a degree-2 ratio by ``BIAS_MAX_FRAC`` sigma."""


def octupole_sensitivity(meta, sol3, cov):
    """Without an a-priori bound: the octupole ``|T3|/Ixx`` (m) that biases the degree-2 ratios
    by ``BIAS_MAX_FRAC`` sigma, from the regression ``K`` of :func:`octupole_bias` (``sol3``: a
    degree-3 solve at the same stencil step, ``Hinv`` only). Below ``OCTUPOLE_SMALL_M`` the
    estimate warns that its sigma rests on the assumption of no octupole torque."""
    per_m = np.linalg.norm(moment_regression(sol3), axis=1)
    sig = np.sqrt(np.clip(np.diag(cov)[:5], 0.0, None))
    x_m = BIAS_MAX_FRAC * sig / np.maximum(per_m, 1e-300)
    i = int(np.argmin(x_m))
    meta["octupole_check"] = {"bound_m": None, "bias_per_m": per_m.tolist(),
                              "octupole_for_threshold_m": x_m.tolist()}
    if x_m[i] < OCTUPOLE_SMALL_M:
        msg = (f"linear: the sigma assumes no octupole torque, which this arc cannot test: an "
               f"octupole as small as |T3/Ixx| = {x_m[i]:.3g} m (a body of a few tens of metres "
               f"has one) biases {RATIO_NAMES[i]} by {BIAS_MAX_FRAC:g} sigma; pass "
               f"octupole_bound (m; 0.3 x the body's largest radius is generous) to check it, "
               f"or use moments3=True or method='batch'")
        meta.setdefault("flags", []).append({"status": 0, "message": msg})
        warnings.warn(msg, EstimateWarning, stacklevel=5)


def com_covariance(com_est, com_offset):
    """Covariance (3, 3) of the offset used, m^2: the joint fit's, or that of a given estimate
    (``.covariance``); None for the reference point or a bare vector (taken as exact)."""
    if com_est is not None:
        return np.asarray(com_est["covariance"], dtype=float)[6:9, 6:9]
    cov = getattr(com_offset, "covariance", None)
    if cov is None or com_offset is None or isinstance(com_offset, str):
        return None
    cov = np.asarray(cov, dtype=float)
    return cov if cov.shape == (3, 3) and np.all(np.isfinite(cov)) else None


def torque_column_gradients(r_b, gm, moments3, B3):
    """``d(torque column)/d r_B`` of each unknown (n, n_x, 3, 3): ratios, then moments."""
    return torque_gradient_of_columns(np.ascontiguousarray(r_b, dtype=float), _T2_RATIO_COLUMNS,
                                      np.ascontiguousarray(B3, dtype=float),
                                      3 if moments3 else 2, float(gm))


_T2_RATIO_COLUMNS = np.ascontiguousarray(T2_FROM_INERTIA[:, 1:6])
"""(6, 5): the degree-2 integrals per unit ratio ``[Iyy, Izz, Ixy, Ixz, Iyz]``."""


def congruence(M, var):
    """``M_k diag(var_k) M_k^T`` (n, 3, 3) for (n, 3, 3) maps and (n, 3) variances (compiled:
    :func:`~flybyinv.core.invert.euler_noise.congruence3`)."""
    return congruence3(np.ascontiguousarray(M, dtype=float), np.ascontiguousarray(var,
                                                                                  dtype=float))


def weighted_gram(Y, var):
    """``sum_k Y_k^T diag(var_k) Y_k`` (n_x, n_x) for (n, 3, n_x) maps and (n, 3) variances."""
    n_x = Y.shape[2]
    Yf = Y.reshape(-1, n_x)
    return (Yf * var.reshape(-1, 1)).T @ Yf


def stencil_map(GI, offs, cw, k, h):
    """Spread per-sample maps ``d x / d omega_dot_i`` (n, 3, n_x; zero where no equation) onto
    the omega samples through the stencil with step ``k h``: sample ``s`` enters the derivative
    at ``s - j k`` with ``+c_j / (k h)`` and at ``s + j k`` with ``-c_j / (k h)``."""
    n = GI.shape[0]
    Y = np.zeros_like(GI)
    for j, cj in zip(offs, cw):
        a = cj / (k * h)
        Y[j * k:] += a * GI[:n - j * k]
        Y[:n - j * k] -= a * GI[j * k:]
    return Y


def sandwich(G, Ihat, Gam, Matt, Mr, idx, offs, cw, k, h, var_w, var_a, var_r):
    """``Cov x = sum_s Y_s Sigma_s Y_s^T`` over omega, attitude and position noise.

    ``Y`` maps each noise variable onto the solution: an omega sample ``s`` enters the stencil
    of the equations ``s -/+ j k`` and the gyroscopic term of its own equation, an attitude or
    position error the torque of its own (:func:`~flybyinv.core.invert.euler_noise.
    sandwich_maps`). ``Gam``, ``Matt``, ``Mr`` (n, 3, 3) and the variances ``var_*`` (n, 3) are
    given for every sample; ``idx`` (m,) are the equations' samples."""
    n = var_w.shape[0]
    Y_w, Y_a, Y_r = sandwich_maps(G, Ihat, Gam, Matt, Mr, idx, offs, cw, int(k), float(h), n)
    cov = weighted_gram(Y_w, var_w)
    cov += weighted_gram(Y_a, var_a[idx])
    cov += weighted_gram(Y_r, var_r[idx])
    return 0.5 * (cov + cov.T)


def truncation_noise(G, Ihat, idx, idx2, offs, cw, k, h, order, s_w, n):
    """Covariance (n_x, n_x) of the omega noise in the Richardson truncation estimate
    ``-sum_i G_i^T Ihat (D_2k - D_k)_i / (2^order - 1)`` (on the samples ``idx2`` where D_2k
    exists): the same sandwich as :func:`sandwich`, through the difference of the stencils."""
    n_x = G.shape[2]
    GI = np.zeros((n, 3, n_x))
    GI[idx2] = (Ihat.T @ G[idx2 - idx[0]]) / (2 ** order - 1)
    Y = stencil_map(GI, offs, cw, 2 * k, h) - stencil_map(GI, offs, cw, k, h)
    cov = weighted_gram(Y, s_w ** 2)
    return 0.5 * (cov + cov.T)


def shrunk_bias(b, cov_b):
    """Positive-part James–Stein estimate of a bias vector ``b`` measured with noise ``cov_b``:
    ``(1 - (p - 2) / z^2)_+ b`` with ``z^2 = b^T cov_b^+ b`` (``p`` = its dimension). A noisy
    estimate of a zero bias is shrunk towards zero (its outer product would otherwise inflate
    the covariance along a random direction); a significant one is kept nearly whole."""
    z2 = float(b @ np.linalg.pinv(cov_b, hermitian=True) @ b)
    if not z2 > 0:
        return np.zeros_like(b)
    return max(0.0, 1.0 - (b.size - 2) / z2) * b


def eiv_bias(L, Hinv, Ihat, omega, S_st, var_w, Gt, Gcols, Srb, idx):
    """Leading errors-in-variables bias ``b = -H^-1 sum_k E[dB_k^T W_k de_k]`` (all unknowns).

    The noise that perturbs the residual ``de`` also perturbs the design columns ``dB``:
    omega_dot (stencil) in the ``E_j omega_dot`` columns, omega in the gyroscopic columns
    ``omega × E_j omega``, and r_B (attitude, position) in the torque columns. With
    ``de = Ihat d omega_dot + Gamma d omega - G_tau d r_B`` and the column derivatives
    ``E_j``, ``Gamma_j = -[E_j omega]× + [omega]× E_j`` and ``-G_tau,j``::

        E[dB_j^T W de] = tr(E_j W Ihat S) + tr(Gamma_j^T W Gamma S_w) + tr(G_tau,j^T W G_tau S_rB)

    ``L`` (m, 3, 3): Cholesky factors of the residual covariances (``W = (L L^T)^-1``);
    ``S_st`` (m, 3) the omega_dot variances of the equations; per sample (n, ...): ``omega``,
    its variance ``var_w``, the torque gradient ``Gt``, ``Gcols`` (n, n_x, 3, 3) holding
    ``G_tau,j`` of each unknown's column and ``Srb`` (n, 3, 3) the covariance of r_B; ``idx``
    (m,) the equations' samples (summed in :func:`~flybyinv.core.invert.euler_noise.
    eiv_gradient`).
    """
    g = eiv_gradient(L, Ihat, omega, S_st, var_w, Gt, Gcols, Srb, idx)
    return -(Hinv @ g)


def degree_by_bound(fit, kw, bound):
    """``moments3="auto"`` with an a-priori octupole bound: ``fit`` (the fixed-degree closed
    form, keywords ``kw``) at degree 2 with the bound check, kept unless an octupole within
    ``bound`` (m) could bias it beyond ``BIAS_MAX_FRAC`` sigma or the shift test rejects it;
    else the degree-3 fit."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        e2 = fit(degree3=False, **kw)  # kw["options"] holds the bound
    check = e2.meta.get("octupole_check")
    frac = max(check["bias_bound_over_sigma"]) if check else 0.0
    if check is None or (frac <= BIAS_MAX_FRAC and check["shift_pvalue"] >= DEGREE3_P):
        for w in caught:  # degree 2 kept: its own warnings stand
            warnings.warn(w.message, w.category, stacklevel=4)
        e2.meta["torque_degree_rule"] = (f"degree 2: an octupole within {bound:g} m biases the "
                                         f"ratios by at most {frac:.3g} sigma")
        return e2
    e3 = fit(degree3=True, **kw)
    e3.meta["octupole_bound"] = bound
    e3.meta["torque_degree_rule"] = (f"degree 3: an octupole within {bound:g} m could bias the "
                                     f"degree-2 ratios by {frac:.3g} sigma")
    return e3
