"""Batch least squares of the attitude arc ("batch"; issue 4, item 4).

Maximum likelihood under the noise model: the rotation is propagated from the unknowns

    x = [phi0 (3, rad), omega0 (3, rad/s), ratios (5), u (7, m; with ``moments3``)]

(``q(t0) = q_ref ⊗ exp(phi0)``, body-frame rotation vector; ``omega(t0)`` in B; ratios
``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx``; ``u`` the observable degree-3 moments of
:mod:`flybyinv.invert.common.moments3`) with Euler's equation and the gravity-gradient torque (degree 2,
or 3 with ``moments3``) along the centre-of-mass orbit, and fitted to the observed attitude and
angular velocity, each residual divided by its 1-sigma::

    attitude:  Log(q_model(t_k)^-1 ⊗ q_obs(t_k)) / sigma_att       (body-frame rotation vector)
    omega:     (omega_obs(t_k) - omega_model(t_k)) / sigma_omega

``scipy.optimize.least_squares`` (Levenberg–Marquardt) with the exact Jacobian from the
variational equations, integrated alongside the attitude by the compiled RK4 kernel
:func:`flybyinv.core.invert.attitude_dense.propagate_attitude_dense`. Started from the
closed-form estimate (:mod:`flybyinv.invert.inertia.linear`), the first observed attitude and
angular velocity.

Speed (issue 9). The RK4 steps follow the dynamics, not the samples (``dense=True``, default):
graded by the rotation and the tidal time scale ``|r|/|v|``
(:func:`flybyinv.invert.attitude.graded_steps`, tens to hundreds of seconds), the samples between
the nodes from the cubic Hermite dense output, and the grid checked a posteriori by step halving
(:func:`flybyinv.invert.attitude.checked_arc`): the propagation error, whitened by the data's
sigmas, has norm <= ``step_tol`` (0.01), so no fitted parameter moves by more than 1 % of its
sigma. Noise-free data (sigmas at the rounding floor) and data too precise for any longer step
use the samples' grid (each interval cut into steps <= ``max_step``, default 5 s, the paper's),
which ``dense=False`` restores. With ``moments3="auto"`` the degree-2 refit reuses the degree-3
fit's orbit, grid and solution as its start (``share_start=True``) instead of recomputing the
closed-form start; the covariance comes from the Jacobian at the solution (cached by ``x``).

The orbit comes from the joint centre-of-mass fit (:mod:`flybyinv.invert.offset.joint`, Kepler from the
fitted ``r_c(t0), v_c(t0)``), and its uncertainty reaches the covariance as a *consider*
covariance: ``P = P_x + S P_orbit S^T`` with ``S = -(J^T J)^-1 J^T J_orbit``, ``J_orbit`` the
sensitivity of the whitened residuals to the six orbit parameters (same variational kernel, the
orbit's state-transition matrix at the nodes as forcing).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
from scipy.optimize import least_squares

from ...body.mass_model import RATIO_NAMES
from ...core.observe.observables import quat_multiply_many, quats_to_rotvecs
from ...core.rotation import quat_multiply, rotvec_to_quat
from ...errors import EstimationError
from ..attitude import STEP_TOL, AttitudeArc, checked_arc, right_jacobian
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.trust import TRUST_STATUS, fit_torque_degree
from ..common.wls import (
    FLOOR_REL,
    observability_status,
    relative_errors,
    sigma_floors,
    warn_status,
)
from ..orbit_perturbed import perturbations_from
from .batch_setup import (  # noqa: F401  (validate_options: the registry's entry point)
    normal_inverse,
    orbit_from,
    start_stride_for,
    thin_window,
    validate_options,
)
from .segmented import linear_start

_normal_inverse = normal_inverse  # the name other modules import

STATUS = {
    1: "converged: batch least squares of the attitude arc (scipy least_squares, LM)",
    3: "maximum number of function evaluations reached",
    -1: "not observable: the angular velocity does not change beyond its noise over the arc "
        "(no measurable dynamical response: principal-axis spin without torque, isotropic body)",
    -2: "not observable: the ratios' formal 1-sigma exceeds `std_max` (ill-conditioned arc)",
}
STATUS.update(TRUST_STATUS)

PAPER_STEP = 5.0
"""RK4 step (s) of the samples' grid when ``max_step`` is not given (the paper's 5 s)."""

class BatchProblem:
    """Whitened residuals and Jacobian of the batch fit for a given arc and data."""

    def __init__(self, arc, q_obs, w_obs, s_att, s_w, q_ref, n_m):
        self.arc = arc
        self.q_obs = np.ascontiguousarray(q_obs)
        self.w_obs = w_obs
        self.s_att, self.s_w = s_att, s_w
        self.q_ref = np.asarray(q_ref, dtype=float)
        self.n_m = int(n_m)
        self.n_x = 11 + self.n_m
        self._cache = (None, None)
        self.nprop = 0

    def unpack(self, x):
        phi, w0, ratios, u = x[0:3], x[3:6], x[6:11], x[11:11 + self.n_m]
        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(phi)))
        return q0, w0, ratios, u

    def _initial_sens(self, phi, n_o):
        Z0 = np.zeros((6, self.n_x + n_o))
        Z0[0:3, 0:3] = right_jacobian(phi)
        Z0[3:6, 3:6] = np.eye(3)
        return Z0

    def evaluate(self, x, orbit=False):
        """``(white residuals (n, 6), Jacobian (n, 6, P))``, cached for the last ``x``."""
        key = x.tobytes() + bytes([orbit])
        if self._cache[0] == key:
            return self._cache[1]
        q0, w0, ratios, u = self.unpack(x)
        n_o = 6 if orbit else 0
        q, w, Z = self.arc.propagate(q0, w0, ratios, u, self._initial_sens(x[0:3], n_o),
                                     sens=True, orbit=orbit)
        self.nprop += 1
        dq = quat_multiply_many(q * np.array([1.0, -1.0, -1.0, -1.0]), self.q_obs)
        e_att = quats_to_rotvecs(dq)
        white = np.concatenate([e_att / self.s_att, (self.w_obs - w) / self.s_w], axis=1)
        J = np.concatenate([-Z[:, 0:3, :] / self.s_att[:, :, None],
                            -Z[:, 3:6, :] / self.s_w[:, :, None]], axis=1)
        self._cache = (key, (white, J, q, w))
        return white, J, q, w

    prior_u = None
    prior_w = None

    def set_prior(self, u, sigma):
        """Gaussian prior on the moment coordinates (pseudo-observations ``(u - u_p)/sigma``)."""
        self.prior_u = np.asarray(u, dtype=float)
        self.prior_w = 1.0 / np.broadcast_to(np.asarray(sigma, dtype=float), self.prior_u.shape)

    def prior_rows(self, x, n_cols):
        """Residuals (7,) and Jacobian rows (7, n_cols) of the prior (empty without one)."""
        if self.prior_u is None:
            return np.zeros(0), np.zeros((0, n_cols))
        r = (x[11:11 + self.n_m] - self.prior_u) * self.prior_w
        J = np.zeros((self.n_m, n_cols))
        J[:, 11:11 + self.n_m] = np.diag(self.prior_w)
        return r, J

    def fun(self, x):
        return np.concatenate([self.evaluate(x)[0].ravel(), self.prior_rows(x, x.size)[0]])

    def jac(self, x):
        J = self.evaluate(x)[1]
        return np.vstack([J.reshape(-1, J.shape[2]), self.prior_rows(x, J.shape[2])[1]])


def batch(win, *, gm, truth=None, gen=None, seed=None, moments3="auto", moments3_truth=None,
          orbit=None, start=None, max_step=None, consider_orbit=True, max_nfev=30,
          snr_min=10.0, std_max=0.01, com_offset="fit",
          moments3_prior=None, perturbations=None, dense=True, share_start=True,
          step_tol=STEP_TOL, start_stride="auto") -> InertiaEstimate:
    """Engine of ``invert_inertia(method="batch")`` (module docstring); see
    :func:`fit_attitude_arc` for the options."""
    est, _, _ = fit_attitude_arc(win, gm=gm, truth=truth, seed=seed, moments3=moments3,
                                 moments3_truth=moments3_truth, orbit=orbit, start=start,
                                 moments3_prior=moments3_prior,
                                 max_step=max_step, consider_orbit=consider_orbit,
                                 max_nfev=max_nfev, snr_min=snr_min, std_max=std_max,
                                 com_offset=com_offset, perturbations=perturbations,
                                 dense=dense, share_start=share_start, step_tol=step_tol,
                                 start_stride=start_stride)
    return est


def fit_attitude_arc(win, *, gm, truth=None, seed=None, moments3="auto", moments3_truth=None,
                     orbit=None, start=None, max_step=None, consider_orbit=True, max_nfev=30,
                     snr_min=10.0, std_max=0.01, com_offset="fit", moments3_prior=None,
                     perturbations=None, dense=True, share_start=True, step_tol=STEP_TOL,
                     start_stride="auto"):
    """The batch fit; returns ``(InertiaEstimate, q_fit (n, 4), omega_fit (n, 3))``.

    Options
    -------
    moments3 : bool or "auto"
        Estimate the seven observable degree-3 moments too (torque degree 3); "auto" (default):
        fit them and keep them when significant
        (:func:`flybyinv.invert.common.trust.fit_torque_degree`).
    moments3_truth : (10,), optional
        True ``T3 / Ixx`` (m) for the moments' errors.
    moments3_prior : ((10,), float or (7,)), optional
        Gaussian prior on the octupole from the shape model: ten ``T3 / Ixx`` (m, e.g. of the
        homogeneous-density body of the same shape) and the 1-sigma (m) of each of the seven
        observable coordinates. Off by default (the estimate then uses the data alone).
    orbit : ComOffsetEstimate ("joint"), dict(r0, v0, t0[, covariance]) or None
        Centre-of-mass orbit; None runs the joint fit on the same window.
    start : InertiaEstimate or (5,) ratios, optional
        Starting ratios; default the closed-form ("linear") estimate on the same window.
    max_step : float, optional
        Largest RK4 step (s). Default: no cap on the graded steps, 5 s on the samples' grid.
    dense : bool
        Steps from the dynamics with dense output at the samples, checked to ``step_tol``
        (default); False: the samples' grid, every interval cut into steps <= ``max_step``.
    share_start : bool
        ``moments3="auto"``: start the degree-2 refit from the degree-3 solution, on the same
        orbit and grid (default); False: recompute both, as a fresh fit.
    step_tol : float
        Bound on the propagation error as the norm of the whitened model error it leaves in the
        residuals (:func:`flybyinv.invert.attitude.checked_arc`; 0.01: no parameter moves by
        more than 1 % of its sigma).
    start_stride : int or "auto"
        The closed-form start uses every k-th sample ("auto": :data:`START_CADENCE`; 1: all).
    consider_orbit : bool
        Add the orbit's covariance (consider covariance; needs the orbit's covariance).
    max_nfev, snr_min, std_max
        Least-squares evaluations; response and conditioning tests (as "linear").
    com_offset
        Passed to the closed-form start (default "fit").
    perturbations : Perturbations or metadata record, optional
        Force model of the orbit and the extra tidal torques (Earth J2, Moon, Sun; issue 8);
        :func:`~flybyinv.invert.invert_inertia` passes the observations' by default.
    """
    res = fit_torque_degree(_fit_fixed, moments3, warm=_shared_from if share_start else None,
                            win=win, gm=gm, truth=truth, seed=seed,
                            moments3_truth=moments3_truth, orbit=orbit, start=start,
                            max_step=max_step, consider_orbit=consider_orbit,
                            max_nfev=max_nfev, snr_min=snr_min, std_max=std_max,
                            com_offset=com_offset, moments3_prior=moments3_prior,
                            perturbations=perturbations, dense=dense, step_tol=step_tol,
                            start_stride=start_stride)
    return res[:3]


def _shared_from(res):
    """Overrides of the degree-2 refit: the degree-3 fit's orbit, grid and solution."""
    return {"shared": res[3]}


def _fit_fixed(*, win, gm, truth, seed, moments3, moments3_truth, orbit, start, max_step,
               consider_orbit, max_nfev, snr_min, std_max, com_offset, moments3_prior,
               perturbations=None, dense=True, step_tol=STEP_TOL, start_stride="auto",
               shared=None):
    """The batch fit at a fixed torque degree (options as :func:`fit_attitude_arc`);
    ``shared``: orbit, grid and start from a previous fit of the same data (``share_start``).
    Returns ``(estimate, q_fit, omega_fit, shared record for a refit)``."""
    t_wall = time.perf_counter()
    n = win.t.size
    if n < 4:
        raise EstimationError(f"the batch fit needs at least 4 samples, got {n}")
    _s_r, _s_v, s_att, s_w, noise_free = sigma_floors(win)
    pert = perturbations_from(perturbations)
    if shared is not None:
        r0, v0, t0, cov_orb, orbit_source, fit = shared["orbit"]
    else:
        r0, v0, t0, cov_orb, orbit_source, fit = orbit_from(orbit, win, gm, pert)
    n_m = 7 if moments3 else 0
    # starting values
    lin = None
    stride = start_stride_for(win.t, start_stride)
    x_att = np.r_[np.zeros(3), win.omega[0]]
    if shared is not None:
        x_att = np.array(shared["x"][0:6])
        x_ratio = np.array(shared["x"][6:11])
        u0 = np.array(shared["x"][11:11 + n_m]) if n_m else np.zeros(0)
        if u0.size != n_m:
            u0 = np.zeros(n_m)
    elif start is None:
        c = com_offset
        if isinstance(c, str):  # "fit": reuse the orbit fit's offset when there is one
            if fit is not None:
                c = np.array(fit["c"])
            elif hasattr(orbit, "x"):
                c = np.asarray(orbit.x, dtype=float)
            elif isinstance(orbit, dict) and "c" in orbit:
                c = np.asarray(orbit["c"], dtype=float)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                lin = linear_start(thin_window(win, stride), gm=gm, com_offset=c,
                                   moments3=moments3)
        except EstimationError:
            lin = None
        x_ratio = np.array(lin.x) if lin is not None else None
        u0 = (np.array(lin.meta["moments3"]["coordinates"]) if (lin is not None and moments3)
              else np.zeros(n_m))
    else:
        x_ratio = np.array(getattr(start, "x", start), dtype=float)
        u0 = np.zeros(n_m)
    if x_ratio is None or not np.all(np.isfinite(x_ratio)):
        raise EstimationError("the batch fit needs starting ratios: the closed-form start "
                              "failed (non-uniform sampling?); pass `start=` (5,) ratios")
    orbit_columns = bool(consider_orbit and cov_orb is not None)
    sample_step = PAPER_STEP if max_step is None else float(max_step)
    if shared is not None:
        arc, step_info = shared["arc"], shared["step"]
    elif dense and not noise_free:
        q_start = quat_multiply(win.q[0], rotvec_to_quat(np.ascontiguousarray(x_att[0:3])))
        arc, step_info = checked_arc(
            win.t, (r0, v0, t0), gm, (q_start, x_att[3:6], x_ratio, u0), s_att, s_w,
            omega_max=float(np.max(np.linalg.norm(win.omega, axis=1))),
            max_step=math.inf if max_step is None else float(max_step),
            sample_step=sample_step, tol=step_tol, orbit_columns=orbit_columns,
            perturbations=pert)
    else:
        arc = AttitudeArc(win.t, (r0, v0, t0), gm, max_step=sample_step,
                          orbit_columns=orbit_columns, perturbations=pert)
        step_info = {"kappa": None, "error_norm": None, "steps": (arc.node_t.size - 1) // 2,
                     "largest_step_s": arc.step, "checks": 0}
    prob = BatchProblem(arc, win.q, win.omega, s_att, s_w, win.q[0], n_m)
    if moments3 and moments3_prior is not None:
        m_p, s_p = moments3_prior
        prob.set_prior(M3.observable_basis().T @ np.asarray(m_p, dtype=float), s_p)
    x0 = np.r_[x_att, x_ratio, u0]
    # typical sizes (MINPACK's initial trust region is 100 x_scale): attitude 1e-4 rad, omega
    # 1e-10 rad/s, ratios 1e-5, moments 1 m
    x_scale = np.r_[[1e-4] * 3, [1e-10] * 3, [1e-5] * 5, [1.0] * n_m]
    res = least_squares(prob.fun, x0, jac=prob.jac, method="lm", x_scale=x_scale, xtol=1e-12,
                        ftol=1e-14, gtol=1e-14, max_nfev=max_nfev)
    x = res.x
    white, _, q_fit, w_fit = prob.evaluate(x)
    Jm = prob.jac(x)  # data rows, then the prior's (if any)
    cov, sv, singular = normal_inverse(Jm)
    consider = None
    if consider_orbit and cov_orb is not None:
        _, Jo_full, _, _ = prob.evaluate(x, orbit=True)
        Jo = np.vstack([Jo_full[:, :, prob.n_x:].reshape(-1, 6),
                        np.zeros((Jm.shape[0] - Jo_full.shape[0] * 6, 6))])
        S = -cov @ (Jm.T @ Jo)
        consider = S @ cov_orb @ S.T
        cov_total = cov + consider
    else:
        cov_total = cov
    ratios = x[6:11]
    sig = np.sqrt(np.clip(np.diag(cov_total)[6:11], 0, None))
    if singular:
        sig = np.full(5, np.inf)
    dw = win.omega - win.omega[0]
    response = float(np.sqrt(np.mean(np.sum(dw ** 2, axis=1))))
    floor = float(np.sqrt(np.mean(np.sum(np.maximum(win.sigma_omega, FLOOR_REL * np.abs(
        win.omega).max()) ** 2, axis=1))))
    status = observability_status(sig, response / max(floor, 1e-300), snr_min, std_max,
                                  singular)
    if status > 0 and res.status == 0:
        status = 3
    warn_status(status, STATUS)
    fs = fit_statistics(white, prob.n_x, noise_free=noise_free)
    meta = {
        "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_used": int(n),
        "gm": gm, "parameters": ["phi0_x", "phi0_y", "phi0_z", "omega0_x", "omega0_y",
                                 "omega0_z", *RATIO_NAMES, *[f"u{i}" for i in range(n_m)]],
        "x_full": x.tolist(), "covariance_full": cov_total.tolist(),
        "covariance_noise_only": cov.tolist(),
        "consider_orbit": None if consider is None else consider.tolist(),
        "orbit_source": orbit_source, "orbit_epoch_s": t0, "orbit_state": np.r_[r0, v0].tolist(),
        "sigma": sig.tolist(), "sigma_noise_only": np.sqrt(np.clip(np.diag(cov)[6:11], 0,
                                                                    None)).tolist(),
        "fit": fs, "singular_values": sv.tolist(), "lsq_status": int(res.status),
        "lsq_message": res.message, "propagations": prob.nprop,
        "max_step_s": float(arc.step), "dense_output": bool(arc.dense),
        "step_grid": {**step_info, "tol": float(step_tol) if arc.dense else None},
        "torque_degree": 3 if moments3 else 2, "moments3": None,
        "start": ("degree-3 fit (shared start)" if shared is not None else
                  "given" if start is not None else "linear (closed form)"),
        "start_x": x_ratio.tolist(), "start_stride": stride, "noise_free": noise_free,
        "moments3_prior": None if prob.prior_u is None else {
            "u": prob.prior_u.tolist(), "sigma": (1.0 / prob.prior_w).tolist()},
        "response_rms_rad_s": response, "response_floor_rad_s": floor,
        "attitude_t0": q_fit[0].tolist(), "omega_t0": w_fit[0].tolist(),
        "dynamics": "kepler" if pert is None else "perturbed: " + "+".join(pert.names),
    }
    if fit is not None:
        meta["com_fit"] = {"c": fit["c"], "sigma_c": fit["sigma_c"]}
    if moments3:
        meta["moments3"] = M3.summarise(x[11:], cov_total[11:, 11:], moments3_truth)
        meta["moments3"]["covariance_coordinates"] = cov_total[11:, 11:].tolist()
    status = check_model(meta, status, fs, "batch")
    est = InertiaEstimate(
        x=ratios, names=RATIO_NAMES, truth=truth, errors=relative_errors(ratios, truth),
        fitness=float(np.sum(white ** 2)), nit=int(res.njev or 0), nfev=int(res.nfev),
        wall_time=time.perf_counter() - t_wall, method="batch", seed=seed, status=status,
        message=STATUS[status], history_x=np.vstack([x_ratio, ratios]),
        history_f=np.array([np.nan, float(np.sum(white ** 2))]),
        covariance=cov_total[6:11, 6:11], covariance_reason="", meta=meta)
    return est, q_fit, w_fit, {"orbit": (r0, v0, t0, cov_orb, orbit_source, fit), "x": x,
                               "arc": arc, "step": step_info}
