"""Integral form of the Euler equation ("integral"; issue 4, item 2): no differentiation of noise.

Over consecutive sub-windows ``[t_a, t_b]`` of ``L`` sample intervals (sharing their end
samples), Euler's equation integrated once (normalised tensor, ``Ixx = 1``)::

    e_w = Ihat (omega(t_b) - omega(t_a)) + int_a^b (omega × Ihat omega) dt
          - int_a^b tau_2(Ihat; r_B) dt - GM int_a^b C_3(r_B) dt m  =  A_w p,

still linear and homogeneous in ``p = [Ixx = 1, Iyy, Izz, Ixy, Ixz, Iyz, u]`` (``u``: the seven
observable degree-3 moments with ``moments3``), the integrals by composite Simpson on the samples
(quadrature error ~ (h / tau)^4 / 180 relative, 1e-15 at 5 s). The omega noise enters only through
the two end samples (``sqrt(2) sigma``, against a signal ``|omega_dot| L h``), the attitude noise
through the integrated torque (``~ sqrt(L) h sigma_tau``): long windows help until the attitude
term dominates. ``L="auto"`` picks, among even ``L`` in a geometric ladder, the one with the
smallest summed formal variance of the five ratios.

Weights and covariance as in :mod:`flybyinv.invert.inertia.linear`: per-window 3×3 covariance propagated
from the observation sigmas, weights ``C_w^-1``, and the exact first-order (sandwich) covariance,
which accounts for the end sample shared by neighbouring windows.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import replace

import numpy as np

from ...body.mass_model import RATIO_NAMES
from ...core.invert.attitude_batch import torque_and_gradient
from ...core.invert.euler import euler_design_matrix
from ...errors import EstimationError
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.options import integer, option, options_class, real
from ..common.stencil import check_uniform
from ..common.trust import TRUST_STATUS, check_bias, fit_torque_degree
from ..common.wls import (
    WlsOptions,
    geometry,
    gyro_jacobian,
    inertia_matrix,
    observability_status,
    regularise,
    relative_errors,
    sigma_floors,
    skew,
    that_vector,
    warn_status,
    weighted_solve,
)
from ..orbit import resolve_com
from .linear_errors import com_covariance, offset_consider

STATUS = {
    1: "solved: closed-form weighted least squares of the integrated Euler equation",
    -1: "not observable: the angular velocity changes by less than its noise over the "
        "sub-windows (no measurable dynamical response)",
    -2: "not observable: ill-conditioned in the ratios (formal 1-sigma above `std_max`)",
}
STATUS.update(TRUST_STATUS)


def simpson_weights(L, h):
    """Composite Simpson weights (L + 1,) for ``L`` (even) intervals of ``h`` seconds."""
    q = np.full(L + 1, 2.0)
    q[1::2] = 4.0
    q[0] = q[-1] = 1.0
    return q * h / 3.0


class _Data:
    """Per-sample quantities shared by every sub-window length."""

    def __init__(self, win, c, gm, moments3):
        self.h = check_uniform(win.t)
        self.s_r, _, self.s_a, self.s_w, self.noise_free = sigma_floors(win)
        self.R, self.s, self.r_b = geometry(win, c)
        self.w = np.ascontiguousarray(win.omega)
        self.gm = gm
        self.moments3 = moments3
        self.B3 = M3.observable_basis()
        A6 = euler_design_matrix(self.w, np.zeros_like(self.w), self.r_b, float(gm))
        if moments3:
            A6 = np.concatenate([A6, -(M3.torque3_design(self.r_b, gm) @ self.B3)], axis=2)
        self.A_int = A6  # gyroscopic minus torque columns per sample (n, 3, P)
        self.n = win.t.size

    def noise_maps(self, Ihat, That):
        degree = 3 if self.moments3 else 2
        _, Gt = torque_and_gradient(self.r_b, That, degree, self.gm)
        Gam = gyro_jacobian(Ihat, self.w)
        Matt = -Gt @ skew(self.s)
        Mr = -Gt @ np.swapaxes(self.R, 1, 2)
        return Gam, Matt, Mr


def _basis_columns(dw):
    """``E_j dw`` for the six basis tensors: (m, 3, 6)."""
    m = dw.shape[0]
    out = np.zeros((m, 3, 6))
    out[:, 0, 0] = dw[:, 0]
    out[:, 1, 1] = dw[:, 1]
    out[:, 2, 2] = dw[:, 2]
    out[:, 0, 3], out[:, 1, 3] = dw[:, 1], dw[:, 0]
    out[:, 0, 4], out[:, 2, 4] = dw[:, 2], dw[:, 0]
    out[:, 1, 5], out[:, 2, 5] = dw[:, 2], dw[:, 1]
    return out


def _system(d, L):
    """Design (n_w, 3, P), window starts, Simpson weights."""
    n_w = (d.n - 1) // L
    if n_w < 2:
        raise EstimationError(f"the window holds {d.n} samples: fewer than 2 sub-windows of "
                              f"{L} intervals")
    q = simpson_weights(L, d.h)
    a = L * np.arange(n_w)
    A = np.zeros((n_w, 3, d.A_int.shape[2]))
    for l in range(L + 1):
        A += q[l] * d.A_int[a + l]
    A[:, :, :6] += _basis_columns(d.w[a + L] - d.w[a])
    return A, a, q


def _window_cov(d, L, a, q, Ihat, maps):
    Gam, Matt, Mr = maps
    n_w = a.size
    C = np.zeros((n_w, 3, 3))
    for l in range(L + 1):
        i = a + l
        Mw = q[l] * Gam[i]
        if l == 0:
            Mw = Mw - Ihat
        elif l == L:
            Mw = Mw + Ihat
        C += np.einsum("kij,kj,klj->kil", Mw, d.s_w[i] ** 2, Mw)
        Ma = q[l] * Matt[i]
        C += np.einsum("kij,kj,klj->kil", Ma, d.s_a[i] ** 2, Ma)
        Mp = q[l] * Mr[i]
        C += np.einsum("kij,kj,klj->kil", Mp, d.s_r[i] ** 2, Mp)
    return regularise(C)


def _sandwich(d, L, a, q, Ihat, maps, G):
    Gam, Matt, Mr = maps
    n_x = G.shape[2]
    Gs = np.zeros((d.n, 3, n_x))   # sum_w q_{w,i} G_w
    Ge = np.zeros((d.n, 3, n_x))   # end-sample terms
    for l in range(L + 1):
        Gs[a + l] += q[l] * G
    Ge[a] -= G
    Ge[a + L] += G
    Yw = np.einsum("kij,kix->kjx", Gam, Gs) + np.einsum("ij,kix->kjx", Ihat, Ge)
    Ya = np.einsum("kij,kix->kjx", Matt, Gs)
    Yr = np.einsum("kij,kix->kjx", Mr, Gs)
    cov = (np.einsum("kjx,kj,kjy->xy", Yw, d.s_w ** 2, Yw)
           + np.einsum("kjx,kj,kjy->xy", Ya, d.s_a ** 2, Ya)
           + np.einsum("kjx,kj,kjy->xy", Yr, d.s_r ** 2, Yr))
    return 0.5 * (cov + cov.T)


def _solve(d, L, x_prev, passes=2):
    A, a, q = _system(d, L)
    x = x_prev
    for _ in range(passes):
        Ihat = inertia_matrix(x[:5])
        m10 = d.B3 @ x[5:] if d.moments3 else None
        maps = d.noise_maps(Ihat, that_vector(x[:5], m10))
        C = _window_cov(d, L, a, q, Ihat, maps)
        x, _, G, white, sv, chi2, singular = weighted_solve(A, C)
    cov = _sandwich(d, L, a, q, inertia_matrix(x[:5]), maps, G)
    return {"x": x, "cov": cov, "white": white, "sv": sv, "chi2": chi2, "singular": singular,
            "L": L, "A": A, "a": a, "q": q, "G": G, "maps": maps}


def _offset_sensitivity(d, sol):
    """``d x / d c`` (n_x, 3): the offset shifts ``r_B`` at every sample, so every window's
    torque integral by ``sum_l q_l G_tau`` (``G_tau = -M_r R``, the position-noise map)."""
    _, _, Mr = sol["maps"]
    a, q, G, L = sol["a"], sol["q"], sol["G"], sol["L"]
    Gs = np.zeros((d.n, 3, G.shape[2]))
    for l in range(L + 1):
        Gs[a + l] += q[l] * G
    return -np.einsum("kix,kij,kjl->xl", Gs, Mr, d.R)


def _ladder(n):
    out, L = [], 2
    while (n - 1) // L >= 12:
        out.append(L)
        L *= 2
    return out or [2]


def _score(sol):
    return float(np.sum(np.diag(sol["cov"])[:5]))  # absolute ratio variances (relative to Ixx)


@options_class
class IntegralOptions(WlsOptions):
    """Options of ``invert_inertia(method="integral")``: the integrated Euler equation
    (Simpson sub-windows, module docstring); ``moments3`` False by default as "linear"."""

    method = "integral"
    window_intervals: int | str = option("auto", "even int or 'auto'", "sample intervals per "
                                         "Simpson sub-window ``L``",
                                         check=integer(2, even=True, auto=True))
    bias_max_frac: float = option(0.3, "float", "status -6 when the quadrature bias predicted "
                                  "by Richardson extrapolation (the fit on every other sample, "
                                  "``b = (x_2h - x_h) / 15``) exceeds this fraction of sigma",
                                  check=real(positive=True))


def integral(win, *, gm, truth=None, gen=None, seed=None,
             options: IntegralOptions | None = None) -> InertiaEstimate:
    """Engine of ``invert_inertia(method="integral")`` (module docstring;
    :class:`IntegralOptions`). At sparse cadence near perigee (600 s) the quadrature bias
    reaches 5-11 sigma; ``bias_max_frac`` flags it."""
    o = IntegralOptions() if options is None else options
    kw = {"gm": gm, "truth": truth, "seed": seed}
    est = fit_torque_degree(_integral_fixed, o.moments3, win=win, options=o, **kw)
    if est.meta.get("noise_free") or win.t.size < 41:
        return est
    half = win.take(slice(None, None, 2), window=win.window)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            coarse = _integral_fixed(win=half, degree3=est.torque_degree == 3,
                                     options=o.replace(window_intervals="auto"), **kw)
    except EstimationError:
        return est
    bias = (np.asarray(coarse.x) - np.asarray(est.x)) / 15.0
    meta = dict(est.meta)
    meta["quadrature_bias_estimated"] = bias.tolist()
    status = check_bias(meta, est.status, "integral: quadrature (Simpson) truncation", bias,
                        np.sqrt(np.diag(est.covariance)), RATIO_NAMES, o.bias_max_frac)
    return replace(est, status=status, message=STATUS[status], meta=meta)


def _integral_fixed(*, win, gm, truth, seed, options: IntegralOptions, degree3: bool):
    """The integral fit at the torque degree ``degree3`` (True: 3)."""
    o = options
    window_intervals, com_offset = o.window_intervals, o.com_offset
    t_wall = time.perf_counter()
    c, c_source, com_est = resolve_com(win, com_offset, gm)
    d = _Data(win, c, gm, degree3)
    n_m = 7 if degree3 else 0
    # starting tensor for the weights: unit-weight solve with a mid-length window
    L0 = _ladder(d.n)[min(3, len(_ladder(d.n)) - 1)] if window_intervals == "auto" \
        else int(window_intervals)
    A0, _, _ = _system(d, L0)
    x0, *_ = weighted_solve(A0, np.broadcast_to(np.eye(3), (A0.shape[0], 3, 3)).copy())
    if window_intervals == "auto":
        sols = [_solve(d, L, x0, passes=1) for L in _ladder(d.n)]
        best = min(sols, key=_score)
        ladder = {s["L"]: _score(s) for s in sols}
        sol = _solve(d, best["L"], best["x"], passes=2)
    else:
        ladder = None
        sol = _solve(d, int(window_intervals), x0, passes=3)
    x, cov, L = sol["x"], sol["cov"], sol["L"]
    # the offset's uncertainty as a consider covariance (as linear; docs/method-notes.md)
    cov_c, consider = com_covariance(com_est, com_offset), None
    if cov_c is not None:
        add, consider = offset_consider(_offset_sensitivity(d, sol), cov_c)
        cov = cov + add
    ratios = x[:5]
    sig = np.sqrt(np.clip(np.diag(cov)[:5], 0, None))
    if sol["singular"]:
        sig = np.full(5, np.inf)
    a = sol["a"]
    dw = d.w[a + L] - d.w[a]
    response = float(np.sqrt(np.mean(np.sum(dw ** 2, axis=1))))
    floor = float(math.sqrt(2.0) * np.sqrt(np.mean(np.sum(d.s_w ** 2, axis=1))))
    status = observability_status(sig, response / max(floor, 1e-300), o.snr_min, o.std_max,
                                  sol["singular"])
    warn_status(status, STATUS)
    fs = fit_statistics(sol["white"], 5 + n_m, stride=2, noise_free=d.noise_free)
    meta = {
        "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_window": int(d.n),
        "time_step_s": d.h, "window_intervals": L, "sub_window_s": L * d.h,
        "n_sub_windows": int(a.size), "ladder_scores": ladder, "gm": gm,
        "com_offset_used": None if c is None else c.tolist(), "com_offset_source": c_source,
        "singular_values": sol["sv"].tolist(), "sigma": sig.tolist(), "fit": fs,
        "response_rms_rad_s": response, "response_floor_rad_s": floor,
        "noise_free": d.noise_free, "moments3": None, "torque_degree": 3 if degree3 else 2,
        "com_offset_consider": consider,
    }
    if com_est is not None:
        meta["com_fit"] = {"c": com_est["c"], "sigma_c": com_est["sigma_c"]}
    if degree3:
        meta["moments3"] = M3.summarise(x[5:], cov[5:, 5:], o.moments3_truth)
        meta["moments3"]["covariance_coordinates"] = cov[5:, 5:].tolist()
    status = check_model(meta, status, fs, "integral")
    return InertiaEstimate(
        x=ratios, names=RATIO_NAMES, truth=truth, errors=relative_errors(ratios, truth),
        fitness=sol["chi2"], nit=1, nfev=1, wall_time=time.perf_counter() - t_wall,
        method="integral", seed=seed, status=status, message=STATUS[status],
        history_x=ratios[None], history_f=np.array([sol["chi2"]]), covariance=cov[:5, :5],
        covariance_reason="", meta=meta)
