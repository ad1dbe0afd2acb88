"""Centre of mass with the initial orbit state estimated ("joint"; issue 4, item 5).

Unknowns ``x = [r_c(t0), v_c(t0), c]`` (m, m/s in N; m in B), ``t0`` the first sample of the
window. Observation model (docs/design.md §6, paper Eqs. 13–14 rearranged), with the observed attitude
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

import time

import numpy as np
from scipy.optimize import least_squares

from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import ComOffsetEstimate
from ..common.options import (
    EstimatorOptions,
    boolean,
    check_force_model,
    integer,
    option,
    options_class,
    real,
)
from ..common.trust import TRUST_STATUS
from ..common.wls import warn_status
from ..orbit import joint_fit
from .kepler_fit import KeplerFit

STATUS = {
    1: "converged: weighted least squares of the initial state and offset",
    -2: "not observable: the offset's formal 1-sigma exceeds `std_max_frac` of the bounding box "
        "(e.g. a non-rotating body far from Earth, whose offset cannot be told from the orbit)",
}
STATUS.update(TRUST_STATUS)

PARAMETER_NAMES = ("r_x(t0)", "r_y(t0)", "r_z(t0)", "v_x(t0)", "v_y(t0)", "v_z(t0)",
                   "rho_x", "rho_y", "rho_z")


@options_class
class JointOptions(EstimatorOptions):
    """Options of ``invert_com_offset(method="joint")``: the joint least-squares fit of the
    centre-of-mass orbit and the offset (module docstring)."""

    method = "joint"
    velocities: bool | None = option(None, "bool or None", "fit the reference-point velocities "
                                     "too; None: when the data record them",
                                     check=boolean(none=True))
    std_max_frac: float = option(0.05, "float", "status -2 when an offset component's formal "
                                 "1-sigma exceeds this fraction of the bounding-box width",
                                 check=real(positive=True))
    max_nfev: int = option(30, "int", "least-squares evaluations", check=integer(1))
    perturbations: object = option("data", "'data', None or Perturbations", "force model of "
                                   "the orbit; 'data': the observations' own; None: Kepler",
                                   check=check_force_model)


def joint(win, *, gm, bounds, inertia=None, truth=None, gen=None, seed=None,
          options: JointOptions | None = None, model_factory=None) -> ComOffsetEstimate:
    """The joint fit on a Kepler orbit, or on the orbit of ``model_factory``
    (:mod:`.joint_perturbed`, the registered engine, passes it for ``options.perturbations``)."""
    o = JointOptions() if options is None else options
    velocities, std_max_frac, max_nfev = o.velocities, o.std_max_frac, o.max_nfev
    t_wall = time.perf_counter()
    if velocities is None:  # the velocity model R (omega x c) needs the angular velocity
        velocities = {"velocity", "angular_velocity"} <= set(win.observables)
    fit = joint_fit(win, gm=gm, velocities=velocities, max_nfev=max_nfev,
                    model_factory=model_factory)
    x, cov = fit["x"], fit["covariance"]
    c = x[6:9]
    sig = fit["sigma"][6:9]
    width = bounds[:, 1] - bounds[:, 0]
    status = -2 if np.any(~(sig <= std_max_frac * width)) else 1
    warn_status(status, STATUS, "centre-of-mass offset")
    fs = fit_statistics(fit["white"], 9, noise_free=fit["noise_free"])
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
    status = check_model(meta, status, fs, "joint")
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
