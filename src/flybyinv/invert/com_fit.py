"""Centre of mass with the initial orbit state estimated ("joint"; issue 4, item 5).

Unknowns ``x = [r_c(t0), v_c(t0), c]`` (m, m/s in N; m in B), ``t0`` the first sample of the
window. Observation model (design.md, paper Eqs. 13–14 rearranged), with the observed attitude
``R_k`` and angular velocity ``omega_k``::

    r_o(t_k) = r_c(t_k) - R_k c,        v_o(t_k) = v_c(t_k) - R_k (omega_k × c),
    (r_c, v_c)(t_k) = Kepler(r_c(t0), v_c(t0), t_k - t0)          (paper Eq. 15, analytic)

fitted to the reference-point positions *and* velocities, each component weighted by its
1-sigma (``scipy.optimize.least_squares``, Gauss-Newton / Levenberg-Marquardt; the orbit
state-transition matrix by differences of the analytic Kepler solution, the offset columns exact:
``dr_o/dc = -R_k``, ``dv_o/dc = -R_k [omega_k]×``). Formal covariance ``(J^T W J)^-1`` (9 × 9, in
``meta``; the 3 × 3 offset block is the estimate's ``covariance``).

Why the offset becomes observable. The paper pins the initial state to the first noisy sample, so
its position error (~50 m at 5e8 m) propagates into every residual; here the state is estimated
from the whole arc. The offset shows up as the body-fixed vector ``R_k c`` turning with the body
(~20 m against ~4–50 m per-sample noise) and ``R_k (omega × c)`` (~1e-3 m/s against ~7e-4 m/s);
mainly its rotation separates it from the orbit (for a non-rotating body only the gravity
gradient does — a constant shift of a Kepler orbit is not a Kepler orbit — which far from Earth
is far below the noise: status -2). With n samples the error falls as ~sigma / sqrt(n).

Neglected: attitude and angular-velocity noise in ``R_k c`` (1e-4 rad × 20 m = 2 mm, against
metre-level position noise); the body's quadrupole force on the orbit (~4e-12 m/s^2 at perigee,
below 1e-3 m over the passage: the Keplerian floor).
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.optimize import least_squares

from ..core.invert.kepler_stm import kepler_arc, kepler_perturbed
from ..core.rotation import quats_to_matrices
from ..errors import EstimationError
from .estimate import ComOffsetEstimate
from .wls import FLOOR_REL, fit_statistics, skew, warn_model_error, warn_status

STATUS = {
    1: "converged: weighted least squares of the initial state and offset",
    -2: "not observable: the offset's formal 1-sigma exceeds `std_max_frac` of the bounding box "
        "(e.g. a non-rotating body far from Earth, whose offset cannot be told from the orbit)",
}

PARAMETER_NAMES = ("r_x(t0)", "r_y(t0)", "r_z(t0)", "v_x(t0)", "v_y(t0)", "v_z(t0)",
                   "rho_x", "rho_y", "rho_z")


def orbit_stm(r0, v0, dt, gm, *, steps=(1.0, 1e-3), central=False):
    """Kepler states at the offsets ``dt`` and the 6×6 state-transition matrices.

    Returns ``r (n, 3), v (n, 3), Phi (n, 6, 6)`` with ``Phi[k] = d[r, v](t_k) / d[r0, v0]``
    by differences of the analytic Kepler solution (steps 1 m and 1e-3 m/s; forward differences
    have a relative truncation error ~1e-3 across perigee, enough for Gauss-Newton steps;
    ``central=True`` ~1e-7, used for covariances)."""
    r0 = np.ascontiguousarray(r0, dtype=float)
    v0 = np.ascontiguousarray(v0, dtype=float)
    dt = np.ascontiguousarray(dt, dtype=float)
    r, v, chi = kepler_arc(r0, v0, dt, gm)
    h = np.r_[[steps[0]] * 3, [steps[1]] * 3]
    delta = np.diag(h)
    if central:
        delta = np.vstack([delta, -delta])
    rp, vp = kepler_perturbed(r0, v0, dt, gm, delta, chi)
    Phi = np.empty((dt.size, 6, 6))
    for i in range(6):
        if central:
            Phi[:, 0:3, i] = (rp[i] - rp[i + 6]) / (2.0 * h[i])
            Phi[:, 3:6, i] = (vp[i] - vp[i + 6]) / (2.0 * h[i])
        else:
            Phi[:, 0:3, i] = (rp[i] - r) / h[i]
            Phi[:, 3:6, i] = (vp[i] - v) / h[i]
    return r, v, Phi


def kepler_states(r0, v0, dt, gm):
    """Kepler states (n, 3), (n, 3) at the increasing offsets ``dt`` (warm-started solves)."""
    r, v, _ = kepler_arc(np.ascontiguousarray(r0, dtype=float),
                         np.ascontiguousarray(v0, dtype=float),
                         np.ascontiguousarray(dt, dtype=float), float(gm))
    return r, v


class JointModel:
    """Residuals and Jacobian of the joint fit (module docstring), whitened by the sigmas."""

    def __init__(self, t, r_o, v_o, q, omega, s_r, s_v, gm, velocities=True):
        self.dt = np.ascontiguousarray(t - t[0])
        self.r_o, self.v_o = r_o, v_o
        self.R = quats_to_matrices(np.ascontiguousarray(q))
        self.Rw = self.R @ skew(omega)          # R_k [omega_k]×
        self.s_r, self.s_v = s_r, s_v
        self.gm = float(gm)
        self.velocities = bool(velocities)
        self._stm = None

    def predict(self, x):
        r, v = kepler_states(x[:3], x[3:6], self.dt, self.gm)
        c = x[6:9]
        return r - self.R @ c, v - self.Rw @ c

    def residuals(self, x):
        ro, vo = self.predict(x)
        res = [((self.r_o - ro) / self.s_r).ravel()]
        if self.velocities:
            res.append(((self.v_o - vo) / self.s_v).ravel())
        return np.concatenate(res)

    def jacobian(self, x, refresh=False):
        if self._stm is None or refresh:
            _, _, self._stm = orbit_stm(x[:3], x[3:6], self.dt, self.gm, central=refresh)
        Phi = self._stm
        n = self.dt.size
        Jr = np.concatenate([Phi[:, 0:3, :], -self.R], axis=2) / self.s_r[:, :, None]
        blocks = [-Jr.reshape(3 * n, 9)]
        if self.velocities:
            Jv = np.concatenate([Phi[:, 3:6, :], -self.Rw], axis=2) / self.s_v[:, :, None]
            blocks.append(-Jv.reshape(3 * n, 9))
        return np.vstack(blocks)


def joint_fit(win, *, gm, velocities=True, x0=None, max_nfev=30) -> dict:
    """Weighted least-squares fit of ``[r_c(t0), v_c(t0), c]`` (plain dict, used by the engines).

    Returns ``x`` (9,), ``covariance`` (9, 9), ``c``, ``sigma_c``, ``t0``, ``white`` residuals
    (n, 3 or 6), ``nfev``, ``cost`` and ``noise_free``."""
    n = win.t.size
    if n < 4:
        raise EstimationError(f"the joint centre-of-mass fit needs at least 4 samples, got {n}")
    nr = np.linalg.norm(win.r_o, axis=1)[:, None]
    nv = np.linalg.norm(win.v_o, axis=1)[:, None]
    s_r = np.maximum(win.sigma_r, FLOOR_REL * nr)
    s_v = np.maximum(win.sigma_v, FLOOR_REL * nv)
    noise_free = not (np.any(win.sigma_r) or np.any(win.sigma_v))
    model = JointModel(win.t, win.r_o, win.v_o, win.q, win.omega, s_r, s_v, gm, velocities)
    if x0 is None:
        x0 = np.r_[win.r_o[0], win.v_o[0], 0.0, 0.0, 0.0]
    x0 = np.asarray(x0, dtype=float)
    # unknowns relative to x0; the state-transition matrix is taken at x0 (it changes by ~1e-7
    # relative over the iterations, so Gauss-Newton still converges in a few steps) and
    # recomputed by central differences at the solution for the covariance. x_scale sets the
    # initial trust region (MINPACK: 100 x_scale) to ~1 km, 0.1 m/s, 1 km.
    res = least_squares(lambda d: model.residuals(x0 + d), np.zeros(9),
                        jac=lambda d: model.jacobian(x0 + d), method="lm",
                        x_scale=np.r_[10.0, 10.0, 10.0, 1e-3, 1e-3, 1e-3, 10.0, 10.0, 10.0],
                        xtol=1e-10, ftol=1e-12, gtol=1e-12, max_nfev=max_nfev)
    x = x0 + res.x
    J = model.jacobian(x, refresh=True)
    # covariance via SVD of the whitened Jacobian (column-scaled)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    with np.errstate(divide="ignore"):
        inv = np.where(s > s[0] * 1e-15, 1.0 / s, np.inf)
    cov = (Vt.T * inv ** 2) @ Vt / np.outer(scale, scale)
    if np.any(~np.isfinite(inv)):
        cov = np.where(np.isfinite(cov), cov, np.inf)
    white = model.residuals(x).reshape(2 if velocities else 1, n, 3)
    white = np.concatenate(list(white), axis=1)
    with np.errstate(invalid="ignore"):
        sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    return {"x": x, "covariance": cov, "c": x[6:9].tolist(), "sigma_c": sig[6:9].tolist(),
            "sigma": sig, "t0": float(win.t[0]), "white": white, "nfev": int(res.nfev),
            "cost": float(2 * res.cost), "noise_free": noise_free,
            "singular_values": (s / s[0]).tolist(), "lsq_status": int(res.status)}


def joint(win, *, gm, bounds, inertia=None, truth=None, gen=None, seed=None, velocities=True,
          std_max_frac=0.05, max_nfev=30) -> ComOffsetEstimate:
    """Engine of ``invert_com_offset(method="joint")`` (module docstring).

    Options
    -------
    velocities : bool
        Fit the reference-point velocities too (default; positions only otherwise).
    std_max_frac : float
        Status -2 when an offset component's formal 1-sigma exceeds this fraction of the
        bounding-box width.
    max_nfev : int
        Least-squares evaluations.
    """
    t_wall = time.perf_counter()
    fit = joint_fit(win, gm=gm, velocities=velocities, max_nfev=max_nfev)
    x, cov = fit["x"], fit["covariance"]
    c = x[6:9]
    sig = fit["sigma"][6:9]
    width = bounds[:, 1] - bounds[:, 0]
    status = -2 if np.any(~(sig <= std_max_frac * width)) else 1
    warn_status(status, STATUS, "centre-of-mass offset")
    fs = fit_statistics(fit["white"], 9, noise_free=fit["noise_free"])
    warn_model_error(fs, "joint")
    meta = {
        "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_used": int(win.t.size),
        "gm": gm, "epoch_s": fit["t0"], "initial_state": x[:6].tolist(),
        "parameter_names": list(PARAMETER_NAMES), "covariance_full": cov.tolist(),
        "sigma_full": fit["sigma"].tolist(), "sigma": sig.tolist(), "velocities": velocities,
        "dynamics": "kepler", "fit": fs, "singular_values": fit["singular_values"],
        "bounds_m": bounds.tolist(), "lsq_status": fit["lsq_status"],
        "inertia_ratios_fixed": None if inertia is None else np.asarray(inertia).tolist(),
        "noise_free": fit["noise_free"],
    }
    return ComOffsetEstimate(
        x=c, truth=truth, errors=None if truth is None else c - truth, fitness=fit["cost"],
        nit=fit["nfev"], nfev=fit["nfev"], wall_time=time.perf_counter() - t_wall,
        method="joint", seed=seed, status=status, message=STATUS[status], history_x=c[None],
        history_f=np.array([fit["cost"]]), covariance=cov[6:9, 6:9], covariance_reason="",
        meta=meta)


def paper_objective_lsq(win, *, gm, bounds=None, rho0=None):
    """Minimiser of the paper's own objective (Eq. 16, initial state pinned to the first
    observation) by least squares instead of PSO: the same minimum, found in a second (used by
    the study to put the paper's procedure beside the joint fit on many draws). ``bounds``
    (3, 2), m: the paper's search box (its PSO cannot leave the body's bounding box; the bounded
    solve then lands on the same constrained minimum).

    Returns ``(rho (3,), J)``."""
    from .kepler_fit import KeplerFit
    fit = KeplerFit(win.t, win.r_o, win.v_o, win.q, win.omega, gm)
    rho0 = np.zeros(3) if rho0 is None else np.asarray(rho0, dtype=float)
    kw = {"method": "lm"}
    if bounds is not None:
        b = np.asarray(bounds, dtype=float)
        rho0 = np.clip(rho0, b[:, 0] + 1e-9, b[:, 1] - 1e-9)
        kw = {"method": "trf", "bounds": (b[:, 0], b[:, 1])}
    res = least_squares(lambda rho: fit.residuals(rho).ravel(), rho0,
                        jac=lambda rho: fit.jacobian(rho), xtol=1e-14, ftol=1e-14, gtol=1e-14,
                        max_nfev=50, **kw)
    return res.x, float(np.sum(fit.residuals(res.x) ** 2))


def batch_com(win, *, gm, bounds, inertia=None, truth=None, gen=None, seed=None,
              moments3=False, velocities=True, std_max_frac=0.05, max_step=5.0,
              max_nfev=30) -> ComOffsetEstimate:
    """Engine of ``invert_com_offset(method="batch")``: the joint fit with the *fitted* attitude.

    Runs the joint fit, then the attitude batch (:mod:`flybyinv.invert.batch`) on its orbit, and
    refits ``[r_c(t0), v_c(t0), c]`` with ``R(t)``, ``omega(t)`` from the batch instead of the
    noisy observed attitude (removing the errors-in-variables term ``R_obs c``, ~2 mm at
    baseline noise). The attitude batch estimate is kept in ``meta['attitude_batch']``.
    """
    import warnings as _w
    from dataclasses import replace as _replace

    from .batch import fit_attitude_arc
    t_wall = time.perf_counter()
    first = joint_fit(win, gm=gm, velocities=velocities, max_nfev=max_nfev)
    orbit = {"r0": first["x"][:3], "v0": first["x"][3:6], "t0": first["t0"],
             "covariance": first["covariance"][:6, :6]}
    with _w.catch_warnings():
        _w.simplefilter("ignore")
        est_att, q_fit, w_fit = fit_attitude_arc(win, gm=gm, moments3=moments3, orbit=orbit,
                                                 max_step=max_step, com_offset=first["c"])
    smooth = _replace(win, q=q_fit, omega=w_fit)
    est = joint(smooth, gm=gm, bounds=bounds, inertia=inertia, truth=truth, seed=seed,
                velocities=velocities, std_max_frac=std_max_frac, max_nfev=max_nfev)
    meta = dict(est.meta)
    meta["attitude_source"] = "batch fit of the attitude arc"
    meta["attitude_batch"] = {"x": est_att.x.tolist(), "status": est_att.status,
                              "sigma": est_att.meta["sigma"]}
    meta["first_pass_c"] = first["c"]
    return _replace(est, method="batch", wall_time=time.perf_counter() - t_wall, meta=meta)


def validate_batch_options(options, truth):
    """Options of ``invert_com_offset(method="batch")``."""
    validate_options({k: v for k, v in options.items() if k in ("std_max_frac", "velocities",
                                                                  "max_nfev")}, truth)
    if not isinstance(options.get("moments3", False), (bool, np.bool_)):
        raise EstimationError("`moments3` must be True or False")
    ms = options.get("max_step", 5.0)
    if not (isinstance(ms, (int, float)) and math.isfinite(ms) and ms > 0):
        raise EstimationError(f"`max_step` must be a finite number of seconds > 0, got {ms!r}")


def validate_options(options, truth):
    """Options of ``invert_com_offset(method="joint")``."""
    v = options.get("std_max_frac", 0.05)
    if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
        raise EstimationError(f"`std_max_frac` must be a finite number > 0, got {v!r}")
    if not isinstance(options.get("velocities", True), (bool, np.bool_)):
        raise EstimationError("`velocities` must be True or False")
    m = options.get("max_nfev", 30)
    if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
        raise EstimationError(f"`max_nfev` must be an integer >= 1, got {m!r}")
