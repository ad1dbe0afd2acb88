"""Set-up of the batch attitude fit (:mod:`flybyinv.invert.inertia.batch`): the orbit it flies,
the samples of its closed-form start, the covariance from the final Jacobian, and the options'
validation."""

from __future__ import annotations

import functools
import math

import numpy as np

from ...errors import EstimationError
from ..attitude import STEP_TOL
from ..common.wls import r_factor, validate_common
from ..orbit import joint_fit
from ..orbit_perturbed import PerturbedJointModel, perturbations_from

START_CADENCE = 20.0
"""``start_stride="auto"``: the closed-form start uses every k-th sample, k the largest with a
thinned interval <= 20 s and >= 2000 samples left (the start only has to converge: measured on
the paper's arcs at k = 4, the same minimum to 1e-7 sigma at one more evaluation)."""


STARTS = ("auto", "staged", "closed-form")
"""Values of the batch fit's ``starts`` option
(:func:`flybyinv.invert.inertia.batch.fit_attitude_arc`)."""


def start_stride_for(t, option) -> int:
    """The sample stride of the closed-form start (``start_stride`` option, int or "auto")."""
    if option != "auto":
        return int(option)
    d = np.diff(np.asarray(t, dtype=float))
    if d.size == 0:
        return 1
    return max(1, min(int(START_CADENCE / np.median(d) + 1e-9), t.size // 2000))


def thin_window(win, stride):
    """``win`` with every ``stride``-th sample (the window itself when ``stride`` is 1)."""
    if stride <= 1:
        return win
    return win.take(slice(None, None, stride), window=win.window)


def orbit_from(option, win, gm, pert=None):
    """(r0, v0, t0, cov6, description) of the centre-of-mass orbit."""
    if option is None:
        fit = joint_fit(win, gm=gm, model_factory=None if pert is None else
                        functools.partial(PerturbedJointModel, perturbations=pert))
        return (fit["x"][:3], fit["x"][3:6], fit["t0"], fit["covariance"][:6, :6],
                "joint centre-of-mass fit on the same window", fit)
    meta = getattr(option, "meta", None)
    if meta is not None and "initial_state" in meta:  # a ComOffsetEstimate from "joint"
        x = np.asarray(meta["initial_state"], dtype=float)
        cov = np.asarray(meta["covariance_full"], dtype=float)[:6, :6]
        return x[:3], x[3:6], float(meta["epoch_s"]), cov, "given joint estimate", None
    d = dict(option)
    cov = d.get("covariance")
    return (np.asarray(d["r0"], float), np.asarray(d["v0"], float), float(d["t0"]),
            None if cov is None else np.asarray(cov, float), "given state", None)


def normal_inverse(J):
    """``(J^T J)^-1`` by SVD of the column-scaled Jacobian; singular values (relative)."""
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    R = r_factor(J / scale)
    _, s, Vt = np.linalg.svd(R)
    singular = bool(s[-1] <= 1e-13 * s[0])
    inv = np.where(s > 1e-13 * s[0], 1.0 / np.where(s > 0, s, 1.0), 0.0)
    cov = (Vt.T * inv ** 2) @ Vt / np.outer(scale, scale)
    return 0.5 * (cov + cov.T), s / s[0], singular


def normal_inverse_gram(G, J):
    """:func:`normal_inverse` from the normal matrix ``G = J^T J`` (one matrix product instead
    of the TSQR of the tall ``J``): the SVD of its column-scaled Cholesky factor. Squaring the
    condition number leaves ``cond^2 x 1e-16`` relative error in the covariance (1e-8 at a
    condition of 1e4); a normal matrix that is not numerically positive definite or whose
    Cholesky pivots fall below 1e-5 of the largest (condition beyond ~1e5) is left to the QR of
    ``J`` (a callable returning the tall matrix), as is the rank decision there."""
    scale = np.sqrt(np.diag(G))
    scale[scale == 0] = 1.0
    try:
        R = np.linalg.cholesky(G / np.outer(scale, scale)).T
    except np.linalg.LinAlgError:
        return normal_inverse(J())
    d = np.abs(np.diag(R))
    if not np.all(d > 1e-5 * d.max()):
        return normal_inverse(J())
    _, s, Vt = np.linalg.svd(R)
    singular = bool(s[-1] <= 1e-13 * s[0])
    inv = np.where(s > 1e-13 * s[0], 1.0 / np.where(s > 0, s, 1.0), 0.0)
    cov = (Vt.T * inv ** 2) @ Vt / np.outer(scale, scale)
    return 0.5 * (cov + cov.T), s / s[0], singular


def validate_options(options, truth):
    """Options of ``invert_inertia(method="batch")``."""
    validate_common(options, truth)
    perturbations_from(options.get("perturbations"))
    ms = options.get("max_step")
    if ms is not None and not (isinstance(ms, (int, float)) and math.isfinite(ms) and ms > 0):
        raise EstimationError(f"`max_step` must be a finite number of seconds > 0, got {ms!r}")
    for name in ("dense", "share_start"):
        if not isinstance(options.get(name, True), (bool, np.bool_)):
            raise EstimationError(f"`{name}` must be True or False, got {options[name]!r}")
    ss = options.get("start_stride", "auto")
    if ss != "auto" and (isinstance(ss, bool) or not isinstance(ss, (int, np.integer))
                         or ss < 1):
        raise EstimationError(f"`start_stride` must be 'auto' or an integer >= 1, got {ss!r}")
    tol = options.get("step_tol", STEP_TOL)
    if isinstance(tol, bool) or not (isinstance(tol, (int, float)) and math.isfinite(tol)
                                     and tol > 0):
        raise EstimationError(f"`step_tol` must be a finite number > 0, got {tol!r}")
    st_mode = options.get("starts", "auto")
    if not isinstance(st_mode, str) or st_mode not in STARTS:
        raise EstimationError(f"`starts` must be one of {', '.join(map(repr, STARTS))}, got "
                              f"{st_mode!r}")
    ns = options.get("n_starts", 1)
    if isinstance(ns, bool) or not isinstance(ns, (int, np.integer)) or ns < 1:
        raise EstimationError(f"`n_starts` must be an integer >= 1, got {ns!r}")
    mn = options.get("max_nfev", 30)
    if isinstance(mn, bool) or not isinstance(mn, (int, np.integer)) or mn < 1:
        raise EstimationError(f"`max_nfev` must be an integer >= 1, got {mn!r}")
    st = options.get("start")
    if st is not None:
        v = np.asarray(getattr(st, "x", st), dtype=float)
        if v.shape != (5,) or not np.all(np.isfinite(v)):
            raise EstimationError("`start` must be an InertiaEstimate or five finite ratios")
    pr = options.get("moments3_prior")
    if pr is not None:
        try:
            m_p, s_p = pr
            m_p = np.asarray(m_p, dtype=float)
            s_p = np.broadcast_to(np.asarray(s_p, dtype=float), (7,))
        except (TypeError, ValueError):
            raise EstimationError("`moments3_prior` must be (ten T3/Ixx in m, sigma in m)") \
                from None
        if m_p.shape != (10,) or not np.all(np.isfinite(m_p)) or not np.all(s_p > 0):
            raise EstimationError("`moments3_prior` must be (ten finite T3/Ixx in m, sigma > 0)")
    orb = options.get("orbit")
    if orb is not None and not hasattr(orb, "meta"):
        try:
            d = dict(orb)
            for key in ("r0", "v0", "t0"):
                d[key]
        except (TypeError, KeyError, ValueError):
            raise EstimationError("`orbit` must be a ComOffsetEstimate from method='joint' or "
                                  "a dict with r0 (3,), v0 (3,), t0 (s) and optionally "
                                  "covariance (6, 6)") from None
