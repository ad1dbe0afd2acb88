"""invert/: what we infer from the observations (paper Sec. 2.4–2.5).

Front ends::

    invert_inertia(obs, method="paper-pso", window=None, ...)      -> InertiaEstimate
    invert_com_offset(obs, bounds=..., method="paper-pso", ...)     -> ComOffsetEstimate
    invert(obs, body_or_bounds, ...)                                -> InversionResult

``obs`` is an :class:`~flybyinv.observe.Observations` or any object with its fields ``t`` (n,) s,
``r_o`` (n, 3) m and ``v_o`` (n, 3) m/s in N, ``q`` (n, 4) scalar-first B -> N, ``omega``
(n, 3) rad/s in B, optional ``sigma_*`` (n, 3) and ``meta`` (with ``gm``). All validation happens
here (one rule per raise, naming the parameter); the engines trust their input.

Methods are looked up in :data:`INERTIA_METHODS` / :data:`COM_METHODS`; further estimators
(``"linear"``, ``"integral"``, ``"batch"``) plug in with :func:`register_inertia_method` /
:func:`register_com_method`. An engine is called as
``engine(win, *, gm, truth, gen, seed, options)`` (plus ``bounds``, ``inertia`` for the offset)
with ``win`` a validated :class:`~flybyinv.invert.common.validate.ObservationWindow` and
``options`` an object of the method's options class (one frozen dataclass per estimator,
:mod:`flybyinv.invert.common.options`: :class:`PaperPsoInertiaOptions`, :class:`LinearOptions`,
:class:`IntegralOptions`, :class:`BatchOptions`, :class:`PaperPsoComOptions`,
:class:`JointOptions`, :class:`BatchComOptions`). The front ends take it as ``options=`` or
build it from keywords; the estimate records it (``estimate.options``).

Layout (one room per estimator family, imports one way, enforced by
``tests/test_architecture.py``)::

    common/    result types, validation, stencils, PSO, weighted least squares, model adequacy,
               degree-3 moments                                  (imports no other room)
    orbit.py   centre-of-mass Kepler arc, its transition matrix, the joint orbit/offset fit
    attitude.py  attitude arc along the orbit (forward model + variational equations)
    inertia/   paper-pso (Euler residual), linear, integral, batch
    offset/    paper-pso (Kepler fit), joint, batch (the one offset fit using inertia/)
    crb.py     Cramér–Rao bound (forward model only, no estimator)
    registry.py, frontend.py   ``method=`` names and the validating front ends
"""

from __future__ import annotations

from .common import moments3, options
from .common.estimate import (
    COM_STATUS,
    INERTIA_STATUS,
    ComOffsetEstimate,
    InertiaEstimate,
    InversionResult,
)
from .common.options import EstimatorOptions, option, options_class
from .common.pso import PsoOptions, PSOResult, pso_minimize
from .frontend import invert, invert_com_offset, invert_inertia
from .inertia.batch_setup import BatchOptions
from .inertia.euler_pso import PaperPsoInertiaOptions
from .inertia.integral import IntegralOptions
from .inertia.linear import LinearOptions
from .offset.batch import BatchComOptions
from .offset.joint import JointOptions
from .offset.kepler_fit import PaperPsoComOptions
from .registry import (
    COM_METHODS,
    INERTIA_METHODS,
    MethodSpec,
    register_com_method,
    register_inertia_method,
)

__all__ = ["COM_METHODS", "COM_STATUS", "INERTIA_METHODS", "INERTIA_STATUS", "BatchComOptions",
           "BatchOptions", "ComOffsetEstimate", "EstimatorOptions", "InertiaEstimate",
           "IntegralOptions", "InversionResult", "JointOptions", "LinearOptions", "MethodSpec",
           "PSOResult", "PaperPsoComOptions", "PaperPsoInertiaOptions", "PsoOptions", "invert",
           "invert_com_offset", "invert_inertia", "moments3", "option", "options",
           "options_class", "pso_minimize", "register_com_method", "register_inertia_method"]
