"""Set-up of the batch attitude fit (:mod:`flybyinv.invert.inertia.batch`): the orbit it flies,
the samples of its closed-form start, the covariance from the final Jacobian, and the options'
validation."""

from __future__ import annotations

import functools

import numpy as np

from ...errors import EstimationError
from ..attitude import STEP_TOL
from ..common.options import (
    boolean,
    check_force_model,
    choice,
    integer,
    option,
    options_class,
    real,
)
from ..common.wls import WlsOptions, check_moments3, r_factor
from ..orbit import joint_fit
from ..orbit_perturbed import PerturbedJointModel

START_CADENCE = 20.0
"""``start_stride="auto"``: the closed-form start uses every k-th sample, k the largest with a
thinned interval <= 20 s and >= 2000 samples left (the start only has to converge: measured on
the paper's arcs at k = 4, the same minimum to 1e-7 sigma at one more evaluation)."""


N_STARTS = 6
"""Most degree-2 fits of the staged pass (deterministic starts first, then random draws)."""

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


def _start(name, v):
    if v is None:
        return
    x = np.asarray(getattr(v, "x", v), dtype=float) if not isinstance(v, str) else np.zeros(0)
    if x.shape != (5,) or not np.all(np.isfinite(x)):
        raise EstimationError(f"`{name}` must be an InertiaEstimate or five finite ratios")


def _moments3_prior(name, v):
    if v is None:
        return
    try:
        m_p, s_p = v
        m_p = np.asarray(m_p, dtype=float)
        s_p = np.broadcast_to(np.asarray(s_p, dtype=float), (7,))
    except (TypeError, ValueError):
        raise EstimationError(f"`{name}` must be (ten T3/Ixx in m, sigma in m)") from None
    if m_p.shape != (10,) or not np.all(np.isfinite(m_p)) or not np.all(s_p > 0):
        raise EstimationError(f"`{name}` must be (ten finite T3/Ixx in m, sigma > 0)")


def _orbit(name, v):
    if v is None or hasattr(v, "meta"):
        return
    try:
        d = dict(v)
        for key in ("r0", "v0", "t0"):
            d[key]
    except (TypeError, KeyError, ValueError):
        raise EstimationError(f"`{name}` must be a ComOffsetEstimate from method='joint' or a "
                              "dict with r0 (3,), v0 (3,), t0 (s) and optionally covariance "
                              "(6, 6)") from None


def _times(name, v):
    if v is None:
        return
    t = np.atleast_1d(np.asarray(v, dtype=float)) if not isinstance(v, str) else np.zeros(0)
    if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)):
        raise EstimationError(f"`{name}` must be None or finite times (s), got {v!r}")


@options_class
class BatchOptions(WlsOptions):
    """Options of ``invert_inertia(method="batch")``: batch least squares of the attitude arc
    (:mod:`flybyinv.invert.inertia.batch`; docs/method-notes.md, "Starts of the batch fit")."""

    method = "batch"
    moments3: bool | str = option("auto", "bool or 'auto'", "fit the seven observable degree-3 "
                                  "moments; 'auto': keep them when significant, staged also "
                                  "when an octupole under 10 m would bias the degree-2 ratios "
                                  "by 0.3 sigma", check=check_moments3)
    moments3_prior: tuple | None = option(None, "((10,), float or (7,)) or None", "Gaussian "
                                          "prior on the octupole from the shape model: ten "
                                          "T3 / Ixx (m) and the 1-sigma (m) of each of the seven "
                                          "observable coordinates; None: the data alone",
                                          check=_moments3_prior)
    orbit: object = option(None, "ComOffsetEstimate, dict or None", "centre-of-mass orbit "
                           "(method='joint' estimate, or dict r0, v0, t0[, covariance]); None: "
                           "the joint fit on the same window", check=_orbit)
    start: object = option(None, "InertiaEstimate, (5,) or None", "starting ratios; None: the "
                           "closed-form ('linear') estimate on the same window", check=_start)
    max_step: float | None = option(None, "float or None", "largest RK4 step (s); None: no cap "
                                    "on the graded steps, 5 s on the samples' grid",
                                    check=real(positive=True, none=True))
    consider_orbit: bool = option(True, "bool", "add the orbit's covariance (consider "
                                  "covariance; needs the orbit's covariance)", check=boolean())
    max_nfev: int = option(30, "int", "least-squares evaluations", check=integer(1))
    perturbations: object = option("data", "'data', None or Perturbations", "force model of "
                                   "the orbit and the extra tidal torques; 'data': the "
                                   "observations' own; None: Kepler orbit, Earth's torque",
                                   check=check_force_model)
    dense: bool = option(True, "bool", "steps from the dynamics with dense output at the "
                         "samples, checked to `step_tol`; False: the samples' grid cut into "
                         "steps <= `max_step`", check=boolean())
    share_start: bool = option(True, "bool", "moments3='auto': start the degree-2 refit from "
                               "the degree-3 solution on the same orbit and grid",
                               check=boolean())
    step_tol: float = option(STEP_TOL, "float", "bound on the propagation error as the norm of "
                             "the whitened model error it leaves in the residuals",
                             check=real(positive=True))
    start_stride: int | str = option("auto", "int or 'auto'", "the closed-form start uses "
                                     "every k-th sample ('auto': START_CADENCE; 1: all)",
                                     check=integer(1, auto=True))
    starts: str = option("auto", "str", "'closed-form': one start; 'staged': degree 2 first "
                         "(several starts when the closed form is unreliable); 'auto': staged "
                         "on data with gaps or when the closed-form path is rejected",
                         check=choice(*STARTS))
    n_starts: int = option(N_STARTS, "int", "most degree-2 starts of the staged pass",
                           check=integer(1))
    mass_change_check: tuple | None = option(None, "times (s) or None", "candidate times t_c "
                                             "of a change in the mass distribution, tested on "
                                             "the result (status -8 when significant)",
                                             check=_times)