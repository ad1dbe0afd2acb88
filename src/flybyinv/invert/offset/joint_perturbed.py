"""The joint centre-of-mass fit on the perturbed orbit (issue 8 item 3).

Same unknowns, observation model, weights and covariance as :mod:`.joint`, but the centre of mass
follows the orbit of the observations' own force model (Earth J2, Moon, Sun:
:mod:`flybyinv.invert.orbit_perturbed`) with its state-transition matrix from the variational
equations, instead of a Kepler arc. Option ``perturbations``: None (Kepler, the plain ``joint``),
a :class:`~flybyinv.dynamics.Perturbations`, or the observations' ``meta["perturbations"]``
record, which :func:`flybyinv.invert.invert_com_offset` passes by default (an inversion then
matches its truth unless told otherwise; ``perturbations=None`` forces Kepler).
"""

from __future__ import annotations

import functools

from ..common.options import force_model
from ..orbit_perturbed import PerturbedJointModel
from . import joint as _joint
from .joint import JointOptions


def joint(win, *, gm, bounds, inertia=None, truth=None, gen=None, seed=None,
          options: JointOptions | None = None):
    """Engine of ``invert_com_offset(method="joint")``: :func:`.joint.joint` on the orbit of
    ``options.perturbations`` (module docstring; :class:`~.joint.JointOptions`); Kepler when it
    has no terms."""
    o = JointOptions() if options is None else options
    pert = force_model(o.perturbations)
    factory = (None if pert is None else
               functools.partial(PerturbedJointModel, perturbations=pert))
    est = _joint.joint(win, gm=gm, bounds=bounds, inertia=inertia, truth=truth, gen=gen,
                       seed=seed, options=o, model_factory=factory)
    if pert is not None:
        est.meta.update(dynamics="perturbed: " + "+".join(pert.names),
                        perturbations=pert.to_meta())
    return est
