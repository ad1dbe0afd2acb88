"""Centre of mass with the fitted attitude ("batch" offset; issue 4, item 5).

The joint fit (:mod:`flybyinv.invert.offset.joint`) refitted with ``R(t)``, ``omega(t)`` from the
attitude batch (:mod:`flybyinv.invert.inertia.batch`) in place of the noisy observed attitude.
The one offset estimator that uses an inertia estimator.
"""

from __future__ import annotations

import functools
import time
import warnings
from dataclasses import replace

from ..common.estimate import ComOffsetEstimate
from ..common.options import force_model, option, options_class, real
from ..common.wls import check_moments3
from ..inertia.batch import fit_attitude_arc
from ..inertia.batch_setup import BatchOptions
from ..orbit import joint_fit
from ..orbit_perturbed import PerturbedJointModel
from .joint import JointOptions
from .joint_perturbed import joint


@options_class
class BatchComOptions(JointOptions):
    """Options of ``invert_com_offset(method="batch")``: the joint fit refitted with the attitude
    of the batch fit (module docstring)."""

    method = "batch"
    moments3: bool | str = option("auto", "bool or 'auto'", "torque degree of the attitude "
                                  "batch fit (as ``invert_inertia(method='batch')``)",
                                  check=check_moments3)
    max_step: float | None = option(None, "float or None", "cap on the attitude fit's RK4 steps "
                                    "(s); None: its checked graded steps",
                                    check=real(positive=True, none=True))


def batch_com(win, *, gm, bounds, inertia=None, truth=None, gen=None, seed=None,
              options: BatchComOptions | None = None) -> ComOffsetEstimate:
    """Engine of ``invert_com_offset(method="batch")``: the joint fit with the *fitted* attitude.

    Runs the joint fit, then the attitude batch (:mod:`flybyinv.invert.inertia.batch`) on its
    orbit, and refits ``[r_c(t0), v_c(t0), c]`` with ``R(t)``, ``omega(t)`` from the batch
    instead of the noisy observed attitude (removing the errors-in-variables term ``R_obs c``,
    ~2 mm at baseline noise). The attitude batch estimate is kept in ``meta['attitude_batch']``
    (:class:`BatchComOptions`).
    """
    o = BatchComOptions() if options is None else options
    t_wall = time.perf_counter()
    pert = force_model(o.perturbations)
    factory = None if pert is None else functools.partial(PerturbedJointModel,
                                                          perturbations=pert)
    first = joint_fit(win, gm=gm, velocities=o.velocities, max_nfev=o.max_nfev,
                      model_factory=factory)
    orbit = {"r0": first["x"][:3], "v0": first["x"][3:6], "t0": first["t0"],
             "covariance": first["covariance"][:6, :6]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est_att, q_fit, w_fit = fit_attitude_arc(win, gm=gm, options=BatchOptions(
            moments3=o.moments3, orbit=orbit, max_step=o.max_step, com_offset=first["c"],
            perturbations=pert))
    smooth = replace(win, q=q_fit, omega=w_fit)
    est = joint(smooth, gm=gm, bounds=bounds, inertia=inertia, truth=truth, seed=seed,
                options=JointOptions(velocities=o.velocities, std_max_frac=o.std_max_frac,
                                     max_nfev=o.max_nfev, perturbations=pert))
    meta = dict(est.meta)
    meta["attitude_source"] = "batch fit of the attitude arc"
    meta["attitude_batch"] = {"x": est_att.x.tolist(), "status": est_att.status,
                              "sigma": est_att.meta["sigma"]}
    meta["first_pass_c"] = first["c"]
    return replace(est, method="batch", wall_time=time.perf_counter() - t_wall, meta=meta)
