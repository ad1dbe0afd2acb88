"""One batch problem's set-up and the record of its solution
(:mod:`flybyinv.invert.inertia.batch`).

:class:`ArcFit` holds what every fit of one data set shares — the centre-of-mass orbit (joint
fit or given), the data's sigmas, the closed-form start, the RK4 grid — and turns a
least-squares solution into an :class:`~flybyinv.invert.common.estimate.InertiaEstimate`: the
covariance from the Jacobian at the solution with the orbit as consider parameters
(``P = P_x + S P_orbit S^T``, ``S = -(J^T J)^-1 J^T J_orbit``), the observability and
model-adequacy tests, and ``meta``.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ...body.mass_model import RATIO_NAMES
from ...core.rotation import quat_multiply, rotvec_to_quat
from ...errors import EstimationError
from ..attitude import AttitudeArc, checked_arc
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.options import force_model
from ..common.trust import TRUST_STATUS
from ..common.wls import (
    FLOOR_REL,
    observability_status,
    relative_errors,
    sigma_floors,
    warn_status,
)
from .batch_problem import BatchProblem
from .batch_setup import (
    BatchOptions,
    normal_inverse_gram,
    orbit_from,
    start_stride_for,
    thin_window,
)
from .linear import LinearOptions
from .segmented import linear_start

STATUS = {
    1: "converged: batch least squares of the attitude arc (Gauss-Newton, or scipy "
       "least_squares LM)",
    3: "maximum number of function evaluations reached",
    -1: "not observable: the angular velocity does not change beyond its noise over the arc "
        "(no measurable dynamical response: principal-axis spin without torque, isotropic body)",
    -2: "not observable: the ratios' formal 1-sigma exceeds `std_max` (ill-conditioned arc)",
}
STATUS.update(TRUST_STATUS)

PAPER_STEP = 5.0
"""RK4 step (s) of the samples' grid when ``max_step`` is not given (the paper's 5 s)."""


class ArcFit:
    """One batch problem's set-up, shared by the fits of a strategy: the orbit (joint fit or
    given), the data's sigmas, the closed-form start, the RK4 grid; :meth:`problem` and
    :meth:`finish` turn a start into an estimate (:class:`BatchOptions`)."""

    def __init__(self, *, win, gm, truth, seed, options: BatchOptions, orbit_record=None):
        self.t_wall = time.perf_counter()
        n = win.t.size
        if n < 4:
            raise EstimationError(f"the batch fit needs at least 4 samples, got {n}")
        o = self.options = options
        self.win, self.gm, self.truth, self.seed = win, gm, truth, seed
        _s_r, _s_v, self.s_att, self.s_w, self.noise_free = sigma_floors(win)
        self.pert = force_model(o.perturbations)
        self.orbit = (orbit_from(o.orbit, win, gm, self.pert) if orbit_record is None
                      else orbit_record)
        self.stride = start_stride_for(win.t, o.start_stride)
        self.arc = self.step_info = None
        self.messages = STATUS

    def offset_for_start(self):
        """The centre-of-mass offset of the closed-form start ("fit": the orbit fit's)."""
        c, fit, orbit = self.options.com_offset, self.orbit[5], self.options.orbit
        if isinstance(c, str):  # "fit": reuse the orbit fit's offset when there is one
            if fit is not None:
                c = np.array(fit["c"])
            elif hasattr(orbit, "x"):
                c = np.asarray(orbit.x, dtype=float)
            elif isinstance(orbit, dict) and "c" in orbit:
                c = np.asarray(orbit["c"], dtype=float)
        return c

    def closed_form(self, moments3):
        """The closed-form ("linear") estimate on every ``stride``-th sample, or None."""
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return linear_start(thin_window(self.win, self.stride), gm=self.gm,
                                    options=LinearOptions(com_offset=self.offset_for_start(),
                                                          moments3=moments3))
        except EstimationError:
            return None

    def make_arc(self, x_att, x_ratio, u0, refine="halve"):
        """The RK4 grid (checked at the start ``x_att, x_ratio, u0``; built once; ``refine``:
        how :func:`~flybyinv.invert.attitude.checked_arc` refines it)."""
        if self.arc is not None:
            return self.arc, self.step_info
        win, o = self.win, self.options
        r0, v0, t0, cov_orb = self.orbit[:4]
        orbit_columns = bool(o.consider_orbit and cov_orb is not None)
        sample_step = PAPER_STEP if o.max_step is None else float(o.max_step)
        if o.dense and not self.noise_free:
            q_start = quat_start(win.q[0], x_att[0:3])
            self.arc, self.step_info = checked_arc(
                win.t, (r0, v0, t0), self.gm, (q_start, x_att[3:6], x_ratio, u0), self.s_att,
                self.s_w, omega_max=float(np.max(np.linalg.norm(win.omega, axis=1))),
                max_step=math.inf if o.max_step is None else float(o.max_step),
                sample_step=sample_step, tol=o.step_tol, orbit_columns=orbit_columns,
                perturbations=self.pert, refine=refine)
        else:
            self.arc = AttitudeArc(win.t, (r0, v0, t0), self.gm, max_step=sample_step,
                                   orbit_columns=orbit_columns, perturbations=self.pert)
            self.step_info = {"kappa": None, "error_norm": None,
                              "steps": (self.arc.node_t.size - 1) // 2,
                              "largest_step_s": self.arc.step, "checks": 0}
        return self.arc, self.step_info

    solver = "gn"
    """Least-squares method of :func:`~flybyinv.invert.inertia.batch._fit_fixed` (see
    :meth:`BatchProblem.solve`)."""

    def orbit_columns(self) -> bool:
        """Whether the covariance takes the orbit as consider parameters (orbit columns)."""
        return bool(self.options.consider_orbit and self.orbit[3] is not None)

    def problem(self, n_m):
        """The :class:`BatchProblem` at ``n_m`` moment coordinates on the built grid."""
        prob = BatchProblem(self.arc, self.win.q, self.win.omega, self.s_att, self.s_w,
                            self.win.q[0], n_m)
        if n_m and self.options.moments3_prior is not None:
            m_p, s_p = self.options.moments3_prior
            prob.set_prior(M3.observable_basis().T @ np.asarray(m_p, dtype=float), s_p)
        return prob

    def finish(self, prob, res, start_label, x_start):
        """Covariance, tests and record of the solution ``res`` of ``prob``: ``(estimate,
        q_fit, omega_fit, shared record for a refit)``."""
        win, n_m = self.win, prob.n_m
        r0, v0, t0, cov_orb, orbit_source, fit = self.orbit
        arc, step_info = self.arc, self.step_info
        x = res.x
        white, _, q_fit, w_fit = prob.evaluate(x)
        consider = None
        with_orbit = self.options.consider_orbit and cov_orb is not None
        # one product of the tall Jacobian (orbit columns included: they are the consider
        # block J^T J_orbit) instead of its QR and copies (issue 23)
        J_full = prob.evaluate(x, orbit=bool(with_orbit))[1]
        Jf = J_full.reshape(-1, J_full.shape[2])
        G_full = Jf.T @ Jf
        P = prob.n_x
        G = G_full[:P, :P]
        _, J_p = prob.prior_rows(x, P)
        if J_p.size:
            G = G + J_p.T @ J_p
        cov, sv, singular = normal_inverse_gram(G, lambda: prob.jac(x))
        if with_orbit:
            S = -cov @ G_full[:P, P:P + 6]  # the prior rows have no orbit columns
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
        status = observability_status(sig, response / max(floor, 1e-300), self.options.snr_min,
                                      self.options.std_max, singular)
        if status > 0 and res.status == 0:
            status = 3
        warn_status(status, STATUS)
        fs = fit_statistics(white, prob.n_x, noise_free=self.noise_free)
        meta = {
            "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_used": int(win.t.size),
            "gm": self.gm, "parameters": ["phi0_x", "phi0_y", "phi0_z", "omega0_x", "omega0_y",
                                          "omega0_z", *RATIO_NAMES,
                                          *[f"u{i}" for i in range(n_m)]],
            "x_full": x.tolist(), "covariance_full": cov_total.tolist(),
            "covariance_noise_only": cov.tolist(),
            "consider_orbit": None if consider is None else consider.tolist(),
            "orbit_source": orbit_source, "orbit_epoch_s": t0,
            "orbit_state": np.r_[r0, v0].tolist(),
            "sigma": sig.tolist(), "sigma_noise_only": np.sqrt(np.clip(np.diag(cov)[6:11], 0,
                                                                        None)).tolist(),
            "fit": fs, "singular_values": sv.tolist(), "lsq_status": int(res.status),
            "lsq_message": res.message, "propagations": prob.nprop,
            "max_step_s": float(arc.step), "dense_output": bool(arc.dense),
            "step_grid": {**step_info, "tol": float(self.options.step_tol) if arc.dense else None},
            "torque_degree": 3 if n_m else 2, "moments3": None,
            "start": start_label, "start_x": np.asarray(x_start).tolist(),
            "start_stride": self.stride, "noise_free": self.noise_free,
            "moments3_prior": None if prob.prior_u is None else {
                "u": prob.prior_u.tolist(), "sigma": (1.0 / prob.prior_w).tolist()},
            "response_rms_rad_s": response, "response_floor_rad_s": floor,
            "attitude_t0": q_fit[0].tolist(), "omega_t0": w_fit[0].tolist(),
            "dynamics": "kepler" if self.pert is None else "perturbed: " + "+".join(
                self.pert.names),
        }
        if fit is not None:
            meta["com_fit"] = {"c": fit["c"], "sigma_c": fit["sigma_c"]}
        if n_m:
            meta["moments3"] = M3.summarise(x[11:], cov_total[11:, 11:],
                                            self.options.moments3_truth)
            meta["moments3"]["covariance_coordinates"] = cov_total[11:, 11:].tolist()
        status = check_model(meta, status, fs, "batch")
        est = InertiaEstimate(
            x=ratios, names=RATIO_NAMES, truth=self.truth,
            errors=relative_errors(ratios, self.truth),
            fitness=float(np.sum(white ** 2)), nit=int(res.njev or 0), nfev=int(res.nfev),
            wall_time=time.perf_counter() - self.t_wall, method="batch", seed=self.seed,
            status=status, message=STATUS[status], history_x=np.vstack([x_start, ratios]),
            history_f=np.array([np.nan, float(np.sum(white ** 2))]),
            covariance=cov_total[6:11, 6:11], covariance_reason="", meta=meta)
        return est, q_fit, w_fit, {"orbit": self.orbit, "x": x, "arc": arc, "step": step_info,
                                   "white": white}


def quat_start(q_ref, phi0):
    """``q(t0) = q_ref ⊗ exp(phi0)`` (``phi0`` body-frame rotation vector, rad)."""
    return quat_multiply(q_ref, rotvec_to_quat(np.ascontiguousarray(phi0, dtype=float)))
