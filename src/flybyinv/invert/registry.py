"""The estimator registry: ``method=`` name -> engine and options class, per family.

Every estimator of :mod:`flybyinv.invert.inertia` and :mod:`flybyinv.invert.offset` is registered
here; further ones plug in with :func:`register_inertia_method` / :func:`register_com_method`.
An engine is called as ``engine(win, *, gm, truth, gen, seed, options)`` (plus ``bounds``,
``inertia`` for the offset) with ``win`` a validated
:class:`~flybyinv.invert.common.validate.ObservationWindow` and ``options`` an instance of its
options class (a frozen dataclass of :mod:`flybyinv.invert.common.options`: the options, their
defaults, checks and documentation).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .common.options import EstimatorOptions
from .inertia import batch as _batch
from .inertia import euler_pso, integral, linear, segmented
from .inertia.batch_measured import BatchMeasuredOptions, batch_measured
from .inertia.batch_setup import BatchOptions
from .offset import batch as _batch_com
from .offset import joint_perturbed, kepler_fit
from .offset.joint import JointOptions
from .offset.joint_measured import JointMeasuredOptions, joint_measured


@dataclass(frozen=True)
class MethodSpec:
    """A registered estimator.

    ``engine``: the estimator; ``options``: its options class (a subclass of
    :class:`~flybyinv.invert.common.options.EstimatorOptions`); ``uses_stencil``: the front end
    then requires uniform sampling and enough samples for the central difference of
    ``options.order``; ``needs``: the observables it cannot do without (the front end checks the
    data's model records them); ``force_model``: the options have ``perturbations`` and the
    engine flies it (the front end passes the data's); estimators without it model a Kepler
    orbit and Earth's torque only, and their estimates on data made with perturbations are
    flagged (status -7).
    """

    engine: Callable
    options: type[EstimatorOptions]
    uses_stencil: bool = False
    needs: tuple = ("position", "attitude", "angular_velocity")
    force_model: bool = False


INERTIA_METHODS: dict[str, MethodSpec] = {
    "paper-pso": MethodSpec(euler_pso.paper_pso, euler_pso.PaperPsoInertiaOptions,
                            uses_stencil=True),
}
"""Inertia estimators by ``method=`` name."""

_ALL = ("position", "velocity", "attitude", "angular_velocity")
COM_METHODS: dict[str, MethodSpec] = {
    "paper-pso": MethodSpec(kepler_fit.paper_pso, kepler_fit.PaperPsoComOptions, needs=_ALL),
}
"""Centre-of-mass estimators by ``method=`` name."""


def register_inertia_method(name: str, engine: Callable, options: type[EstimatorOptions], *,
                            uses_stencil: bool = False,
                            needs: tuple = ("position", "attitude", "angular_velocity"),
                            force_model: bool = False) -> None:
    """Add an inertia estimator under ``method=name`` (see the module docstring)."""
    INERTIA_METHODS[name] = MethodSpec(engine, options, uses_stencil, needs, force_model)


def register_com_method(name: str, engine: Callable, options: type[EstimatorOptions], *,
                        needs: tuple = ("position", "attitude"),
                        force_model: bool = False) -> None:
    """Add a centre-of-mass estimator under ``method=name``."""
    COM_METHODS[name] = MethodSpec(engine, options, False, needs, force_model)


INERTIA = ("linear", "integral", "batch")
"""Inertia estimators beyond the paper (issue 4), added by :func:`register`."""
COM = ("joint", "batch")
"""Offset estimators beyond the paper (issue 4), added by :func:`register`."""


def register() -> None:
    """Add "linear", "integral", "batch" (inertia) and "joint", "batch" (offset); idempotent."""
    register_inertia_method("linear", segmented.linear, linear.LinearOptions,
                            uses_stencil=True)
    register_inertia_method("integral", segmented.integral, integral.IntegralOptions)
    register_inertia_method("batch", _batch.batch, BatchOptions, force_model=True)
    register_com_method("joint", joint_perturbed.joint, JointOptions, force_model=True)
    register_com_method("batch", _batch_com.batch_com, _batch_com.BatchComOptions,
                        needs=("position", "attitude", "angular_velocity"), force_model=True)


def unregister() -> None:
    """Remove the methods added by :func:`register` (for tests that check the registry)."""
    for name in INERTIA:
        INERTIA_METHODS.pop(name, None)
    for name in COM:
        COM_METHODS.pop(name, None)


register()


@dataclass(frozen=True)
class MeasuredMethodSpec:
    """An estimator of instrument measurements (issue 17): ``family``, the ``engine`` (called as
    ``engine(data, ..., options=...)`` by the campaign draw, which supplies the attitude, orbit
    and start of :mod:`flybyinv.campaign.draw`), its ``options`` class, the ``draw_options`` a
    campaign may set besides (which data the draw hands it) and the measurement ``kinds`` it
    fits."""

    family: str
    engine: Callable
    options: type[EstimatorOptions]
    draw_options: tuple
    kinds: tuple

    def option_names(self) -> tuple:
        """Every option a campaign's ``[[estimator]]`` may set for this method."""
        return self.options.names() + self.draw_options


MEASURED_METHODS: dict[str, MeasuredMethodSpec] = {
    "joint-measured": MeasuredMethodSpec(
        "com_offset", joint_measured, JointMeasuredOptions, ("with_states",),
        ("radar_delay", "radar_doppler", "optical_astrometry")),
    "batch-measured": MeasuredMethodSpec(
        "inertia", batch_measured, BatchMeasuredOptions, ("with_attitude",),
        ("photometry", "landmark_imaging")),
}
"""Estimators on instrument measurements by ``method=`` name (campaign ``[[estimator]]``)."""


def register_measured_method(name: str, family: str, engine: Callable,
                             options: type[EstimatorOptions], kinds: tuple,
                             draw_options: tuple = ()) -> None:
    """Add an estimator of measurements under ``method=name``."""
    MEASURED_METHODS[name] = MeasuredMethodSpec(family, engine, options, tuple(draw_options),
                                                tuple(kinds))
