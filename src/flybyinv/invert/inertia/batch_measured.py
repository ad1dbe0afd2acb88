"""The batch attitude fit on measurements: photometry and spacecraft imaging as the attitude
information (issue 17, item 6).

:func:`batch_measured` fits the attitude arc — the rotation at the first sample, the angular
velocity there, the five inertia ratios and optionally the seven observable degree-3 moments —
to lightcurves (:class:`~flybyinv.observe.measurements.Photometry`) and landmark images
(:class:`~flybyinv.observe.measurements.LandmarkImaging`), instead of (or besides) the idealised
attitude and angular-velocity samples of :func:`~flybyinv.invert.inertia.batch.fit_attitude_arc`.
The problem and its chain rule are :mod:`.batch_measured_problem`; the state-vector fit is left
as it was.

What it needs that the measurements do not give:

* the centre-of-mass orbit (``orbit``: a ``ComOffsetEstimate`` of the joint fit, e.g. of radar
  and astrometry, :func:`~flybyinv.invert.offset.joint_measured.joint_measured`; or a dict
  ``r0, v0, t0`` with an optional ``covariance`` (6, 6) and offset ``c``): the tidal torque's
  lever and the photometry's Sun and observer directions; its covariance enters as a consider
  covariance, ``P = P_x + S P_orbit S^T``, ``S = -(J^T J)^-1 J^T J_orbit``;
* a start (``start``): the attitude ``q0`` and angular velocity ``omega0`` at the first sample
  and the ratios — what a lightcurve spin-state solution gives (the tumbling state of Pravec et
  al. 2014 for Apophis); photometry has no closed-form start.

The RK4 grid is graded by the dynamics (:func:`~flybyinv.invert.attitude.graded_steps`) and
checked a posteriori by step halving as the state-vector fit's, the propagation error measured
on the whitened *measurement* residuals (:func:`checked_measured_arc`): no fitted parameter
moves by more than ``step_tol`` (1 %) of its sigma.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ...body.mass_model import RATIO_NAMES
from ...errors import EstimationError
from ...observe.measurements.base import Measurements
from ..attitude import KAPPA_START, STEP_TOL, AttitudeArc, graded_steps
from ..common import moments3 as M3
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import InertiaEstimate
from ..common.options import (
    EstimatorOptions,
    boolean,
    check_force_model,
    integer,
    option,
    options_class,
    real,
)
from ..common.wls import check_moments3_truth, relative_errors, warn_status
from ..orbit import kepler_states, orbit_stm
from ..orbit_perturbed import PerturbedOrbit, perturbations_from
from .batch_fit import STATUS
from .batch_measured_problem import AttitudeSamples, MeasuredAttitudeProblem, MeasuredBlock
from .batch_setup import normal_inverse


def _orbit(orbit):
    """``(r0, v0, t0, covariance or None, c (3,), source)`` from the ``orbit`` option."""
    meta = getattr(orbit, "meta", None)
    if meta is not None and "initial_state" in meta:      # a ComOffsetEstimate ("joint")
        x = np.asarray(meta["initial_state"], dtype=float)
        cov = np.asarray(meta["covariance_full"], dtype=float)[:6, :6]
        return x[:3], x[3:6], float(meta["epoch_s"]), cov, np.asarray(orbit.x, float), \
            "given joint estimate"
    try:
        d = dict(orbit)
        r0, v0, t0 = np.asarray(d["r0"], float), np.asarray(d["v0"], float), float(d["t0"])
    except (TypeError, KeyError, ValueError):
        raise EstimationError("`orbit` must be a ComOffsetEstimate of the joint fit or a dict "
                              "with r0 (3,) m, v0 (3,) m/s, t0 (s) and optionally covariance "
                              "(6, 6) and c (3,) m") from None
    cov = d.get("covariance")
    return (r0, v0, t0, None if cov is None else np.asarray(cov, float),
            np.asarray(d.get("c", np.zeros(3)), float), "given state")


def _start(start, n_m):
    """``(q0, omega0, ratios, u)`` from the ``start`` option."""
    try:
        d = dict(start)
        q0 = np.asarray(d["q0"], float)
        w0 = np.asarray(d["omega0"], float)
        ratios = np.asarray(d["ratios"], float)
    except (TypeError, KeyError, ValueError):
        raise EstimationError("`start` must be a dict with q0 (4,) B -> N and omega0 (3,) rad/s "
                              "at the first sample, ratios (5,) and optionally u (7,) m") \
            from None
    u = np.asarray(d.get("u", np.zeros(n_m)), float)[:n_m]
    if q0.shape != (4,) or w0.shape != (3,) or ratios.shape != (5,) or u.shape != (n_m,) \
            or not np.all(np.isfinite(np.r_[q0, w0, ratios, u])):
        raise EstimationError("`start`: q0 (4,), omega0 (3,), ratios (5,), u (7,) finite")
    return q0 / np.linalg.norm(q0), w0, ratios, u


def checked_measured_arc(t, orbit, gm, x0, problem_for, *, omega_max, tol, perturbations,
                         orbit_columns, max_halvings=8):
    """The coarsest graded grid (halving ``kappa`` from ``KAPPA_START``) whose propagation error,
    as the norm of the whitened measurement residuals' change under step halving (x 16/15,
    RK4), is <= ``tol`` at the start ``x0``; the samples' own grid after ``max_halvings``."""
    kappa = KAPPA_START
    info = {"checks": 0}
    for _ in range(max_halvings):
        bounds = graded_steps(t, orbit, gm, omega_max, kappa)
        fine = np.sort(np.r_[bounds, 0.5 * (bounds[1:] + bounds[:-1])])
        res = []
        for b in (bounds, fine):
            arc = AttitudeArc(t, orbit, gm, max_step=math.inf, perturbations=perturbations,
                              step=b)
            res.append(problem_for(arc).fun(x0))
            info["checks"] += 1
        err = 16.0 / 15.0 * float(np.linalg.norm(res[0] - res[1]))
        if err <= tol:
            arc = AttitudeArc(t, orbit, gm, max_step=math.inf, perturbations=perturbations,
                              step=bounds, orbit_columns=orbit_columns)
            return arc, {**info, "kappa": kappa, "error_norm": err, "steps": bounds.size - 1,
                         "largest_step_s": float(np.max(np.diff(bounds)))}
        kappa *= 0.5
    arc = AttitudeArc(t, orbit, gm, max_step=5.0, perturbations=perturbations,
                      orbit_columns=orbit_columns)
    return arc, {**info, "kappa": None, "error_norm": None, "steps": (arc.node_t.size - 1) // 2,
                 "largest_step_s": arc.step}


@options_class
class BatchMeasuredOptions(EstimatorOptions):
    """Options of the batch fit on photometry and landmark imaging (``method="batch-measured"``,
    module docstring)."""

    method = "batch-measured"
    perturbations: object = option("data", "'data', None or Perturbations", "the orbit's force "
                                   "model and the tidal torques; 'data': the data's record",
                                   check=check_force_model)
    moments3: bool = option(False, "bool", "fit the seven observable degree-3 moments too "
                            "(torque degree 3)", check=boolean())
    consider_orbit: bool = option(True, "bool", "add the orbit's covariance as a consider "
                                  "covariance (when it has one)", check=boolean())
    max_nfev: int = option(30, "int", "least-squares evaluations", check=integer(1))
    std_max: float = option(0.01, "float", "status -2 when a ratio's sigma exceeds it",
                            check=real(positive=True))
    moments3_truth: tuple | None = option(None, "(10,) or None", "true T3 / Ixx (m), for the "
                                          "moments' errors", check=check_moments3_truth)
    step_tol: float = option(STEP_TOL, "float", "bound on the propagation error (whitened "
                             "residual norm, :func:`checked_measured_arc`)",
                             check=real(positive=True))


def batch_measured(data, *, orbit, start, attitude=None, gm=None, truth=None,
                   options: BatchMeasuredOptions | None = None) -> InertiaEstimate:
    """Batch least squares of the attitude arc on photometry and/or landmark imaging (module
    docstring).

    Parameters
    ----------
    data : sequence of Photometry and LandmarkImaging values
        All of one run (epoch, GM, frame, force model); may be empty when ``attitude`` is given
        (the state-vector attitude samples alone, fitted along the given orbit: e.g. a radar +
        astrometry orbit, where the state-vector batch fit has no positions to fit one).
    orbit : ComOffsetEstimate or dict
        Centre-of-mass orbit (module docstring) at a time ``t0`` at or before the first sample.
    start : dict
        ``q0`` (4,), ``omega0`` (3,) at the first sample of all data, ``ratios`` (5,), ``u`` (7,).
    attitude : Observations, optional
        Attitude and angular-velocity samples fitted besides the measurements (their sigmas).
    gm : float, optional
        Default the data's.
    truth : (5,), optional
        True ratios for the errors.
    options : BatchMeasuredOptions, optional
        The estimator's options (force model, torque degree, consider orbit, tolerances).

    Returns
    -------
    InertiaEstimate
        ``method = "batch-measured"``; ``meta``: ``x_full``, ``covariance_full`` (attitude,
        ratios, moments), ``attitude_t0``, ``omega_t0``, ``kinds``, ``fit`` statistics,
        ``step_grid``.
    """
    t_wall = time.perf_counter()
    o = BatchMeasuredOptions() if options is None else options
    data = [d for d in data]
    if not data and attitude is None:
        raise EstimationError("no measurements to fit")
    for d in data:
        if not isinstance(d, Measurements):
            raise EstimationError("`data` holds measurement values (Photometry, "
                                  "LandmarkImaging); pass state-vector attitude samples as "
                                  "`attitude=`")
    model0 = data[0].model if data else attitude.model   # attitude samples alone: their record
    for d in data[1:]:
        for key in ("epoch", "gm", "frame"):
            if getattr(d.model, key) != getattr(model0, key):
                raise EstimationError(f"the data are not of one run: `{key}` differs")
    gm = model0.gm if gm is None else float(gm)
    pert = (model0.perturbations if isinstance(o.perturbations, str)
            else perturbations_from(o.perturbations))
    n_m = 7 if o.moments3 else 0
    r0, v0, t_orb, cov_orb, c, orbit_source = _orbit(orbit)
    q0, w0, ratios0, u0 = _start(start, n_m)
    times = [np.asarray(d.t, float) for d in data]
    if attitude is not None:
        times.append(np.asarray(attitude.t, float))
    t = np.unique(np.concatenate(times))
    if t.size < 4:
        raise EstimationError(f"the batch fit needs at least 4 sample times, got {t.size}")
    if t_orb > t[0] + 1e-6:
        raise EstimationError(f"the orbit's epoch ({t_orb} s) is after the first sample "
                              f"({t[0]} s)")
    consider = bool(o.consider_orbit and cov_orb is not None)
    if pert is None:
        if consider:
            r_c, v_c, stm = orbit_stm(r0, v0, t - t_orb, gm, central=True)
        else:
            (r_c, v_c), stm = kepler_states(r0, v0, t - t_orb, gm), None
    else:
        out = PerturbedOrbit(t, gm, pert, t0=t_orb).states(r0, v0, stm=consider)
        r_c, v_c, stm = (out[0], out[1], out[2] if consider else None)

    def blocks_for():
        out = []
        for d in data:
            k = np.searchsorted(t, d.t)
            out.append(MeasuredBlock(d, k, r_c[k], v_c[k], c,
                                     None if stm is None else stm[k, 0:3, :]))
        if attitude is not None:
            k = np.searchsorted(t, attitude.t)
            s_att = np.maximum(np.asarray(attitude.sigma_att, float), 1e-12)
            s_w = np.maximum(np.asarray(attitude.sigma_omega, float), 1e-18)
            out.append(AttitudeSamples(k, attitude.q, attitude.omega, s_att, s_w))
        return out

    blocks = blocks_for()

    def problem_for(arc):
        return MeasuredAttitudeProblem(arc, blocks, q0, n_m)

    x0 = np.r_[np.zeros(3), w0, ratios0, u0]
    arc, step_info = checked_measured_arc(
        t, (r0, v0, t_orb), gm, x0, problem_for, omega_max=float(np.linalg.norm(w0)),
        tol=o.step_tol, perturbations=pert, orbit_columns=consider)
    prob = problem_for(arc)
    res = prob.solve(x0, o.max_nfev)
    x = res.x
    white = prob.white(x)
    J = prob.jac(x)
    cov, sv, singular = normal_inverse(J)
    consider_cov = None
    cov_total = cov
    if consider:
        Jo = prob.jac(x, orbit=True)[:, prob.n_x:]
        S = -cov @ (J.T @ Jo)
        consider_cov = S @ cov_orb @ S.T
        cov_total = cov + consider_cov
    sig = np.sqrt(np.clip(np.diag(cov_total)[6:11], 0, None))
    if singular:
        sig = np.full(5, np.inf)
    status = -2 if singular or np.any(~(sig <= o.std_max)) else 1
    if status > 0 and res.status == 0:
        status = 3
    warn_status(status, STATUS)
    noise_free = all(d.model.noise.is_none for d in data) and (
        attitude is None or attitude.model.noise.is_none)
    fs = fit_statistics(white, prob.n_x, noise_free=noise_free)
    q_fit, w_fit, _ = prob.propagate(x, sens=False)
    meta = {
        "window_s": [float(t[0]), float(t[-1])], "n_samples_used": int(t.size),
        "kinds": sorted({d.kind for d in data} | ({"attitude"} if attitude is not None
                                                  else set())),
        "n_residuals": int(white.size), "gm": gm,
        "parameters": ["phi0_x", "phi0_y", "phi0_z", "omega0_x", "omega0_y", "omega0_z",
                       *RATIO_NAMES, *[f"u{i}" for i in range(n_m)]],
        "x_full": x.tolist(), "covariance_full": cov_total.tolist(),
        "covariance_noise_only": cov.tolist(),
        "consider_orbit": None if consider_cov is None else consider_cov.tolist(),
        "orbit_source": orbit_source, "orbit_epoch_s": t_orb, "orbit_state": np.r_[r0,
                                                                                   v0].tolist(),
        "com_offset_used": c.tolist(), "sigma": sig.tolist(),
        "sigma_noise_only": np.sqrt(np.clip(np.diag(cov)[6:11], 0, None)).tolist(),
        "fit": fs, "singular_values": sv.tolist(), "lsq_status": int(res.status),
        "lsq_message": res.message, "propagations": prob.nprop, "step_grid": {
            **step_info, "tol": float(o.step_tol)}, "torque_degree": 3 if n_m else 2,
        "moments3": None, "start": {"q0": q0.tolist(), "omega0": w0.tolist(),
                                    "ratios": ratios0.tolist()},
        "noise_free": noise_free, "attitude_t0": q_fit[0].tolist(),
        "omega_t0": w_fit[0].tolist(),
        "dynamics": "kepler" if pert is None else "perturbed: " + "+".join(pert.names),
    }
    if n_m:
        meta["moments3"] = M3.summarise(x[11:], cov_total[11:, 11:], o.moments3_truth)
    status = check_model(meta, status, fs, "batch (measurements)")
    ratios = x[6:11]
    return InertiaEstimate(
        x=ratios, names=RATIO_NAMES, truth=None if truth is None else np.asarray(truth, float),
        errors=relative_errors(ratios, truth), fitness=float(np.sum(white ** 2)),
        nit=int(res.njev or 0), nfev=int(res.nfev), wall_time=time.perf_counter() - t_wall,
        method="batch-measured", seed=None, status=status, message=STATUS[status],
        history_x=np.vstack([ratios0, ratios]),
        history_f=np.array([np.nan, float(np.sum(white ** 2))]),
        covariance=cov_total[6:11, 6:11], covariance_reason="", meta=meta, options=o)
