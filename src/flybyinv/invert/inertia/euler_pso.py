"""The paper's inertia inversion: Euler-equation residual (Sec. 2.4.1, Eq. 12) minimised by PSO.

Fitness. For the trial tensor ``I(theta)`` built from the five ratios with ``Ixx = 1``
(:func:`~flybyinv.body.mass_model.inertia_from_ratios`), the residual at each sample is
``e_k = I omega_dot_k + omega_k × I omega_k - tau_k(I)`` (Eq. 7; the paper's Eq. 12 drops the
``I`` in front of ``omega_dot``, a typo) with the gravity-gradient torque in its general vector
form ``tau = 3 GM / |r|^5 (r_B × I r_B)``, ``r_B = R^T r`` (docs/design.md §7; the paper's Eqs. 9–11 are
its principal-axis components). Eq. 12 is written as a norm; here the fitness is the sum of the
squared norms over the window, ``F(theta) = sum_k |e_k|^2``.

``r`` is the observed reference-point position ``r_o``: the unknown offset of the centre of mass
(~20 m at 4e7 m, i.e. ~5e-7 of the distance) is a small model error, removed when the offset is
known (``com_offset``: ``r_B = R^T r_o + c``).

Precomputation. ``e_k`` is linear in the six inertia components, ``e = A p`` with ``p = [theta, 1]``
(columns reordered so that ``Ixx`` is last). The QR factorisation ``[A_theta, A_xx] = Q R``
(blockwise, so memory stays bounded) gives ``F(theta) = |R [theta; 1]|^2`` exactly: a 6×6 product
per particle whatever the number of samples, and — unlike the Gram form
``p^T (A^T A) p`` — no cancellation near the minimum: ``R[:5] [theta; 1] = R_theta (theta -
theta_ls)`` is resolved down to ``|theta - theta_ls| ~ eps`` instead of ``~sqrt(eps)``.
``R[5, 5]^2`` is the smallest attainable residual.

Search space. Default (``start="prior-box"``): the box implied by physics. The diagonal moments
of a rigid body in any frame obey the triangle inequalities (``Iyy <= Ixx + Izz`` and cyclic, the
same as for the principal moments), and the mass second-moment matrix ``J = tr(I)/2 E - I =
sum m d d^T`` is positive definite, so with ``Ixx = 1`` and the diagonal ratios in
``diag_bounds = (0, DIAG_MAX)``: ``|Iyy - Izz| <= 1``, ``Iyy + Izz >= 1`` (enforced per particle),
``|Ixy|, |Ixz| < sqrt(Jxx Jyy) <= sqrt((2 hi - 1) / 2)`` and ``|Iyz| < min(1, hi)`` (the default
``offdiag_bound=None`` derives these from ``hi``). The only prior is ``DIAG_MAX = 10``: a body
whose principal moments differ by up to a factor 10 (a prolate ellipsoid up to ~4.4 : 1); the
paper's (1/3, 3) box excluded 3 : 1 bodies and the swarm parked on its edge. A solution at a bound
of the box (within ``bound_tol`` of its width) is status -4 with an
:class:`~flybyinv.errors.EstimateWarning` naming the ratio and the bound — the truth may lie
outside. Particles whose tensor is not physical are rejected (fitness +inf).
``start="truth-centred"`` reproduces the paper's start (particles uniform within a 68 % interval
around the truth: the truth ± ``truth_sigma_rel |truth| + truth_sigma_abs``).

Readings (issue 21). Sec. 2.4.1 says only "a fifth-order central difference"; the step and any
smoothing are the reader's. ``diff_step`` (s, a whole multiple of the cadence; default the
cadence: adjacent samples) spaces the stencil's points, ``savgol_window``/``savgol_order``
pre-smooth omega by a Savitzky-Golay filter (the smoothed omega also enters ``omega × I
omega``); both make one linear filter, :func:`~flybyinv.invert.common.stencil.derivative_kernel`.
The noise of omega_dot, which sits in the design matrix, biases the minimiser of ``F`` (errors
in variables) by ~``sigma_omega^2 sum d^2 / h^2`` through the normal equations
(:mod:`~flybyinv.invert.inertia.euler_eiv`): 2.8 % on the diagonal ratios at the paper's 5 s,
falling as the square of the step. ``search="exact"`` replaces the swarm by ``F``'s closed-form
minimiser (status 4), the point the swarm converges to, for studies over many draws.
"""

from __future__ import annotations

import time
import warnings

import numpy as np
from scipy.linalg import solve_triangular

from ...body.mass_model import RATIO_NAMES, ratio_errors
from ...core.invert.euler import euler_design_matrix, euler_fitness_naive
from ...core.rotation import quats_to_matrices
from ...errors import EstimationError, ObservabilityWarning
from ..common.estimate import INERTIA_STATUS, InertiaEstimate
from ..common.options import boolean, choice, integer, member, option, options_class, real, vector3
from ..common.pso import PsoOptions, PSOResult, pso_minimize
from ..common.segments import filtered_per_segment, stencil_per_segment
from ..common.stencil import ORDERS, derivative_kernel, kernel_noise_gain, noise_gain
from ..common.trust import BOUND_TOL, STATUS_AT_BOUND, check_bounds, flag
from ..common.validate import check_reading_span, stencil_spacing

_COLUMNS = (1, 2, 3, 4, 5, 0)  # design-matrix columns [Iyy, Izz, Ixy, Ixz, Iyz, Ixx]
_QR_BLOCK = 20000  # samples per block of the incremental QR


class EulerResidual:
    """Precomputed Euler-residual fitness ``F(theta) = |R [theta; 1]|^2`` (O(1) per particle).

    Holds only the 6×6 triangular factor ``r_factor`` (and scalars): no per-sample arrays.

    Parameters
    ----------
    omega, omega_dot, r_b : ndarray, shape (n, 3)
        Angular velocity (rad/s), angular acceleration (rad/s^2) in B, Earth -> body vector in B
        (m), at the same samples.
    gm : float
        Earth's GM (m^3/s^2).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> w, wd, r = rng.normal(size=(3, 100, 3)) * [[1e-4], [1e-9], [4e7]]
    >>> fit = EulerResidual(w, wd, r, 3.986e14)
    >>> fit.r_factor.shape, fit(np.ones((7, 5))).shape
    ((6, 6), (7,))
    """

    def __init__(self, omega, omega_dot, r_b, gm):
        n = omega.shape[0]
        R = np.zeros((0, 6))
        for lo in range(0, n, _QR_BLOCK):
            A = euler_design_matrix(omega[lo:lo + _QR_BLOCK], omega_dot[lo:lo + _QR_BLOCK],
                                    r_b[lo:lo + _QR_BLOCK], float(gm))
            M = A.reshape(-1, 6)[:, _COLUMNS]
            R = np.linalg.qr(np.vstack([R, M]), mode="r")
        if R.shape[0] < 6:  # fewer than 6 equations: pad (the problem is then underdetermined)
            R = np.vstack([R, np.zeros((6 - R.shape[0], 6))])
        self.r_factor = R
        self.n_samples = int(n)
        self.n_equations = 3 * int(n)

    def __call__(self, X) -> np.ndarray:
        """Fitness of each row of ``X`` (m, 5), rad^2/s^4."""
        X = np.atleast_2d(np.asarray(X, dtype=np.float64))
        Y = X @ self.r_factor[:, :5].T + self.r_factor[:, 5]
        return np.einsum("ij,ij->i", Y, Y)

    @property
    def residual_floor(self) -> float:
        """Smallest ``F`` over all theta (unconstrained), ``R[5, 5]^2``."""
        return float(self.r_factor[5, 5] ** 2)

    def least_squares(self) -> np.ndarray:
        """Unconstrained minimiser ``theta_ls = -R_theta^{-1} R[:5, 5]`` (5,)."""
        return solve_triangular(self.r_factor[:5, :5], -self.r_factor[:5, 5])

    def column_scaled_condition(self) -> float:
        """2-norm condition number of ``R_theta`` with unit-norm columns."""
        Rt = self.r_factor[:5, :5]
        norms = np.linalg.norm(Rt, axis=0)
        if np.any(norms == 0):
            return np.inf
        s = np.linalg.svd(Rt / norms, compute_uv=False)
        return float(s[0] / s[-1]) if s[-1] > 0 else np.inf

    def predicted_std(self, sigma_e: float) -> np.ndarray:
        """1-sigma of theta for white residual noise ``sigma_e`` (rad/s^2) per component:
        ``sigma_e sqrt(diag((R_theta^T R_theta)^-1))``; inf where singular."""
        Rt = self.r_factor[:5, :5]
        if np.any(np.abs(np.diag(Rt)) <= np.finfo(float).tiny):
            return np.full(5, np.inf)
        Rinv = solve_triangular(Rt, np.eye(5))
        return sigma_e * np.sqrt(np.sum(Rinv * Rinv, axis=1))


def fitness_naive(X, omega, omega_dot, r_b, gm) -> np.ndarray:
    """Per-sample evaluation of the same fitness (O(n) per particle), for checks and timing."""
    X = np.ascontiguousarray(np.atleast_2d(X), dtype=np.float64)
    return euler_fitness_naive(X, omega, omega_dot, r_b, float(gm))


def physical(X) -> np.ndarray:
    """True where the tensor of ratios ``X`` (m, 5) is physical: ``J = tr(I)/2 E - I`` positive
    definite (leading minors > 0), i.e. positive principal moments with ``A + B > C``."""
    yy, zz, xy, xz, yz = X.T
    h = 0.5 * (1.0 + yy + zz)
    j11, j22, j33 = h - 1.0, h - yy, h - zz
    m2 = j11 * j22 - xy * xy
    # det of [[j11, -xy, -xz], [-xy, j22, -yz], [-xz, -yz, j33]]
    det = (j11 * j22 * j33 - j11 * yz * yz - j22 * xz * xz - j33 * xy * xy
           - 2.0 * xy * xz * yz)
    return (j11 > 0) & (m2 > 0) & (det > 0)


DIAG_MAX = 10.0
"""Default upper bound of the diagonal ratios (module docstring)."""


def prior_box(diag_bounds=None, offdiag_bound=None) -> np.ndarray:
    """Search box (5, 2) for ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` (module docstring).

    ``diag_bounds`` (lo, hi), default ``(0, DIAG_MAX)``; ``offdiag_bound`` one bound for the
    three products, default the physical ones implied by ``hi``."""
    lo, hi = (0.0, DIAG_MAX) if diag_bounds is None else (float(v) for v in diag_bounds)
    if offdiag_bound is None:
        b_x = float(np.sqrt(max(2.0 * hi - 1.0, 0.0) / 2.0))
        off = [[-b_x, b_x], [-b_x, b_x], [-min(1.0, hi), min(1.0, hi)]]
    else:
        off = [[-offdiag_bound, offdiag_bound]] * 3
    return np.array([[lo, hi], [lo, hi]] + off, dtype=float)


def prepare(win, *, order=4, com_offset=None, spacing=1, savgol_window=None, savgol_order=3):
    """omega_dot by the central stencil, and the matching omega and r_B (Eq. 12 inputs).

    The reading (module docstring, "Readings"): the stencil of ``order`` with its points
    ``spacing`` samples apart, on omega pre-smoothed by a Savitzky-Golay filter of
    ``savgol_window`` samples and degree ``savgol_order`` (None: no smoothing; the smoothed
    omega is then also the omega of the gyroscopic term). The default is the paper's literal
    five-point stencil on adjacent samples.

    Returns ``(omega, omega_dot, r_b, index, h)`` with arrays of shape (n - 2 M, 3), ``M`` the
    filter's half span (``order / 2`` by default).
    """
    if spacing == 1 and savgol_window is None:
        index, omega_dot = stencil_per_segment(win.t, win.omega, order)  # never across a gap
        omega = np.ascontiguousarray(win.omega[index])
    else:
        index, omega_dot, omega = filtered_per_segment(win.t, win.omega, order, spacing,
                                                       savgol_window, savgol_order)
        omega = np.ascontiguousarray(omega)
    R = quats_to_matrices(np.ascontiguousarray(win.q[index]))
    r_b = np.einsum("kji,kj->ki", R, win.r_o[index])  # r_B = R^T r_o
    if com_offset is not None:
        r_b = r_b + np.asarray(com_offset, dtype=float)  # R^T r_c = R^T r_o + c
    h = float(np.min(np.diff(win.t)))
    return omega, np.ascontiguousarray(omega_dot), np.ascontiguousarray(r_b), index, h


def physical_start(box, n_particles, gen, max_draws=1_000_000):
    """Initial swarm uniform over the physical part of ``box`` (rejection sampling): most of the
    default box violates the triangle inequalities, so a uniform box start would leave few or
    no particles with a finite fitness."""
    out, drawn = [], 0
    need = n_particles
    while need > 0:
        if drawn >= max_draws:
            raise EstimationError(f"the search box {box.tolist()} holds (almost) no physical "
                                  "inertia tensor (triangle inequality, positive moments): "
                                  "check `diag_bounds` / `offdiag_bound`")
        X = box[:, 0] + gen.random((max(64, 8 * need), 5)) * (box[:, 1] - box[:, 0])
        drawn += X.shape[0]
        X = X[physical(X)][:need]
        out.append(X)
        need -= X.shape[0]
    return np.vstack(out)


def truth_centred_start(truth, box, n_particles, gen, sigma_rel=0.1, sigma_abs=1e-3):
    """The paper's start: uniform in the 68 % interval truth ± (sigma_rel |truth| + sigma_abs)."""
    half = sigma_rel * np.abs(truth) + sigma_abs
    X = truth + (2.0 * gen.random((n_particles, truth.size)) - 1.0) * half
    return np.clip(X, box[:, 0], box[:, 1])


EXACT_STATUS = 4
"""Status of ``search="exact"``: the closed-form minimiser of the fitness, no swarm."""


def exact_minimiser(fit: EulerResidual, t_start: float) -> PSOResult:
    """The unconstrained minimiser of ``F`` (:meth:`EulerResidual.least_squares`) as a
    :class:`~flybyinv.invert.common.pso.PSOResult` (one evaluation, no iterations). The swarm
    converges to it when it converges (``docs/method-notes.md``); it is what a study of the
    estimator's *statistics* needs, at about a tenth of the cost (~0.03 s against ~0.35 s on
    the paper's window: the QR of the design is then the work)."""
    x = fit.least_squares()
    fun = float(fit(x)[0])
    return PSOResult(x=x, fun=fun, nit=0, nfev=1, status=EXACT_STATUS,
                     message=INERTIA_STATUS[EXACT_STATUS], history_x=x[None].copy(),
                     history_f=np.array([fun]), wall_time=time.perf_counter() - t_start)


def _diag_bounds(name, v):
    if v is None:
        return
    try:
        lo, hi = (float(x) for x in v)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (0 <= lo < hi and np.isfinite(hi) and hi > 0.5):
        raise EstimationError(f"`{name}` must be (lo, hi) with 0 <= lo < hi and hi > 1/2 "
                              f"(Iyy + Izz >= Ixx), got {v!r}")


@options_class
class PaperPsoInertiaOptions(PsoOptions):
    """Options of ``invert_inertia(method="paper-pso")``: the Euler residual minimised by the
    paper's PSO (Sec. 2.4.1), with the reading of its differentiation (module docstring,
    "Readings")."""

    method = "paper-pso"
    order: int = option(4, "int", "order of the central-difference stencil (4: five points)",
                        check=member(ORDERS))
    diff_step: float | None = option(None, "float or None", "stencil step (s, a whole multiple "
                                     "of the cadence); None: the cadence",
                                     check=real(positive=True, none=True))
    savgol_window: int | None = option(None, "int or None", "odd number of samples of a "
                                       "Savitzky-Golay pre-smoothing of omega; None: none",
                                       check=integer(3, odd=True, none=True))
    savgol_order: int | None = option(None, "int or None", "degree of that smoothing (None: 3; "
                                      "only with `savgol_window`)",
                                      check=integer(0, none=True))
    search: str = option("pso", "str", "'pso': the paper's swarm; 'exact': the closed-form "
                         "minimiser of the same fitness (status 4)", check=choice("pso", "exact"))
    start: str = option("prior-box", "str", "initial swarm: 'prior-box' or 'truth-centred' "
                        "(the paper's; needs the truth)",
                        check=choice("prior-box", "truth-centred"))
    diag_bounds: tuple | None = option(None, "(lo, hi) or None", "box of Iyy/Ixx, Izz/Ixx; "
                                       "None: the physical box (0, 10]", check=_diag_bounds)
    offdiag_bound: float | None = option(None, "float or None", "half-width of the box of the "
                                         "products; None: the bounds implied by positive "
                                         "definiteness (:func:`prior_box`)",
                                         check=real(positive=True, none=True))
    bound_tol: float = option(BOUND_TOL, "float", "a solution within this fraction of the box "
                              "width of a bound is status -4", check=real(nonneg=True))
    truth_sigma_rel: float = option(0.1, "float", "relative spread of the truth-centred start",
                                    check=real(nonneg=True))
    truth_sigma_abs: float = option(1e-3, "float", "absolute spread of the truth-centred start "
                                    "(ratios near zero)", check=real(nonneg=True))
    com_offset: tuple | None = option(None, "(3,) or None", "known centre-of-mass offset in B "
                                      "(m); None: the reference point", check=vector3())
    polish: bool = option(False, "bool", "replace the PSO answer by the exact least-squares "
                          "minimiser when it is better (reported)", check=boolean())
    snr_min: float = option(10.0, "float", "response test: RMS ``|omega_dot|`` over its "
                            "noise floor "
                            "(status -1 below)", check=real(nonneg=True))
    std_max_frac: float = option(0.01, "float", "conditioning test: largest predicted 1-sigma "
                                 "as a fraction of the box width (status -2 above)",
                                 check=real(nonneg=True))

    def validate(self):
        w, o = self.savgol_window, self.savgol_order
        if o is not None and w is None:
            raise EstimationError("`savgol_order` applies only with `savgol_window` (the "
                                  "Savitzky-Golay pre-smoothing); give both or neither")
        if w is not None and (3 if o is None else o) >= w:
            raise EstimationError(f"`savgol_order` ({o}) must be below `savgol_window` "
                                  f"({w}): a polynomial through the window must be a fit")

    def check_truth(self, truth):
        if self.start == "truth-centred" and truth is None:
            raise EstimationError("`start='truth-centred'` (the paper's start) requires "
                                  "`truth=`")

    @property
    def smoothing_order(self) -> int:
        """Degree of the Savitzky-Golay smoothing (3 unless given)."""
        return 3 if self.savgol_order is None else int(self.savgol_order)


def paper_pso(win, *, gm, truth=None, gen, seed,
              options: PaperPsoInertiaOptions | None = None) -> InertiaEstimate:
    """Engine of ``invert_inertia(method="paper-pso")``; the front end has validated everything.

    Observability checks (both before trusting the PSO answer):

    * response (status -1): the RMS of the observed ``|omega_dot|`` must exceed ``snr_min`` times
      its noise floor ``g * max(rms sigma_omega, eps * max|omega|)``, ``g = sqrt(sum c_j^2) / h``
      the stencil's noise gain. Without a measurable response (an isotropic body, whose torque
      vanishes, or a principal-axis spin far from Earth) the isotropic tensor fits any data.
    * conditioning (status -2): the linearised 1-sigma of each ratio for white residual noise
      ``g * max(rms sigma_omega, eps max|omega|)`` must be below ``std_max_frac`` of its box width.

    The PSO still runs and its answer is returned, with the negative status and an
    :class:`~flybyinv.errors.ObservabilityWarning`.

    The reading of Sec. 2.4.1 (module docstring, "Readings"): ``diff_step`` (s, a whole
    multiple of the cadence; None: the cadence), ``savgol_window`` / ``savgol_order``
    (pre-smoothing of omega; None: none); ``search="exact"`` replaces the swarm by the
    closed-form minimiser of the same fitness (status 4), for studies over many draws.
    """
    t_wall = time.perf_counter()
    o = PaperPsoInertiaOptions() if options is None else options
    spacing = stencil_spacing(win, o.diff_step)
    check_reading_span(win, o.order, spacing, o.savgol_window)
    omega, omega_dot, r_b, index, h = prepare(win, order=o.order, com_offset=o.com_offset,
                                              spacing=spacing, savgol_window=o.savgol_window,
                                              savgol_order=o.smoothing_order)
    fit = EulerResidual(omega, omega_dot, r_b, gm)
    box = prior_box(o.diag_bounds, o.offdiag_bound)

    def fitness(X):
        f = fit(X)
        f[~physical(X)] = np.inf  # reject non-physical tensors
        return f

    if o.search == "exact":  # the swarm's target, in closed form (method notes: same error)
        res = exact_minimiser(fit, time.perf_counter())
    else:
        if o.start == "truth-centred":
            x0 = truth_centred_start(truth, box, o.n_particles, gen, o.truth_sigma_rel,
                                     o.truth_sigma_abs)
        else:
            x0 = physical_start(box, o.n_particles, gen)
        res = pso_minimize(fitness, box, **o.pso_settings(), x0=x0, rng=gen)
    x, fun, method = res.x, res.fun, ("paper-pso" if o.search == "pso" else "paper-exact")
    meta = {}
    if o.polish:  # explicit, reported: the PSO answer replaced by the exact LS minimiser
        x_ls = fit.least_squares()
        ok = bool(physical(x_ls[None])[0] and np.all((x_ls >= box[:, 0]) & (x_ls <= box[:, 1])))
        f_ls = float(fit(x_ls)[0])
        applied = ok and f_ls <= fun
        meta["polish"] = {"applied": applied, "pso_x": x.tolist(), "pso_fitness": fun,
                          "step": (x_ls - x).tolist()}
        if applied:
            x, fun = x_ls, f_ls
        method = "paper-pso+polish"

    # observability
    sig_w = float(np.sqrt(np.mean(np.asarray(win.sigma_omega)[index] ** 2)))
    floor_w = max(sig_w, np.finfo(float).eps * float(np.max(np.abs(omega))))
    gain = (noise_gain(o.order, h) if spacing == 1 and o.savgol_window is None else
            kernel_noise_gain(derivative_kernel(o.order, spacing, o.savgol_window,
                                                o.smoothing_order)[1], h))
    response = float(np.sqrt(np.mean(np.sum(omega_dot ** 2, axis=1))))
    std = fit.predicted_std(gain * floor_w)
    status = res.status
    if not response > o.snr_min * gain * floor_w:
        status = -1
    elif np.any(~(std <= o.std_max_frac * (box[:, 1] - box[:, 0]))):
        status = -2
    if status < 0:
        warnings.warn(f"inertia ratios: {INERTIA_STATUS[status]}", ObservabilityWarning,
                      stacklevel=3)
    status = check_bounds(meta, status, "paper-pso inertia ratios", x, box, RATIO_NAMES,
                          o.bound_tol)
    if o.search == "exact" and not (physical(x[None])[0] and np.all((x >= box[:, 0])
                                                                 & (x <= box[:, 1]))):
        status = flag(meta, status, STATUS_AT_BOUND, "paper-pso inertia ratios (search="
                      "'exact'): the minimiser lies outside the physical search box, where the "
                      "swarm cannot go", stacklevel=3)
    errors = None
    if truth is not None:  # relative; absolute where |truth| < ZERO_RATIO (project convention)
        errors, absolute = ratio_errors(x, truth)
        meta["errors_absolute"] = absolute.tolist()
    meta.update({
        "window_s": [float(win.t[0]), float(win.t[-1])],
        "n_samples_window": int(win.t.size), "n_samples_used": int(omega.shape[0]),
        "time_step_s": h, "stencil_order": o.order, "stencil_points": o.order + 1,
        "reading": {"diff_step_s": spacing * h, "spacing": spacing,
                    "savgol_window": o.savgol_window,
                    "savgol_order": None if o.savgol_window is None else o.smoothing_order,
                    "noise_gain_per_s": gain, "search": o.search},
        "gm": gm, "start": o.start, "search_box": box.tolist(), "bound_tol": o.bound_tol,
        "pso_status": res.status, "torque_degree": 2,
        "pso_wall_time_s": res.wall_time, "residual_floor": fit.residual_floor,
        "least_squares_x": fit.least_squares().tolist(),
        "condition_number": fit.column_scaled_condition(),
        "response_rms_rad_s2": response, "response_floor_rad_s2": gain * floor_w,
        "predicted_std": std.tolist(),
        "com_offset_used": None if o.com_offset is None else list(map(float, o.com_offset)),
        "pso_settings": o.pso_settings(),
    })
    return InertiaEstimate(
        x=x, names=RATIO_NAMES, truth=truth, errors=errors, fitness=fun, nit=res.nit,
        nfev=res.nfev, wall_time=time.perf_counter() - t_wall, method=method, seed=seed,
        status=status, message=INERTIA_STATUS[status], history_x=res.history_x,
        history_f=res.history_f, covariance=None,
        covariance_reason="paper-pso gives no formal covariance (the differentiated-omega "
                          "residuals are correlated and PSO has no curvature); "
                          "meta['predicted_std'] is a white-noise linearised guide only",
        meta=meta)
