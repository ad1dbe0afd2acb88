"""Exceptions and warnings of flybyinv; each says what to check next.

All errors derive from :class:`FlybyinvError` (itself a ``ValueError`` where the cause is bad
input, so callers that catch ``ValueError`` keep working).
"""

from __future__ import annotations


class FlybyinvError(Exception):
    """Base class of every flybyinv error."""


class ShapeError(FlybyinvError, ValueError):
    """A shape cannot hold a body: mesh not closed or not consistently oriented, zero volume,
    unreadable file. Check the file named in the message (repair it with trimesh or MeshLab)."""


class DensityError(FlybyinvError, ValueError):
    """A density model gave a negative or non-finite density, or a grid too coarse to hold a
    point. Check the density parameters or raise the resolution."""


class InertiaError(FlybyinvError, ValueError):
    """Given mass properties describe no rigid body: an inertia tensor that is not symmetric or
    not positive definite, or principal moments violating the triangle inequality
    (``A + B > C``). Check the numbers and their order (kg m^2, body axes B)."""


class IntegrationError(FlybyinvError, RuntimeError):
    """The propagation failed. Check the initial state and the step size / tolerances."""


class StepSizeUnderflow(IntegrationError):
    """The adaptive integrator's step fell below its minimum: the tolerance is too tight for
    float64 or the trajectory passes too close to Earth."""


class SurfaceImpact(IntegrationError):
    """The centre of mass came within Earth's radius. Check the initial velocity direction."""


class ScenarioError(FlybyinvError, ValueError):
    """A scenario file has a missing field, a field of the wrong type or out of range; the
    message names the field as ``section.key``."""


class ObservationFileError(FlybyinvError, ValueError):
    """An observation file is malformed: missing columns, unknown units, NaN values, a time
    column that does not increase, or a schema version this release cannot read. The message
    names the file and the column."""


class EstimationError(FlybyinvError, ValueError):
    """An inversion could not start: data too short for the stencil, inconsistent body and
    observations, or bad estimator options."""


class CampaignError(FlybyinvError, ValueError):
    """A campaign cannot run or be reported: a malformed campaign file (the message names the
    field as ``section.key``), an unknown estimator or option, an empty grid, a result store from
    another campaign or code version (rerun with ``--force`` to start it afresh), a corrupt store
    row, or an unreachable Dask scheduler. Check the file, store or address named."""


class ObservabilityWarning(UserWarning):
    """Parameters are not (or barely) observable from these data: the estimate's covariance is
    unbounded or the torque signal is below the noise. Do not trust the numbers."""


class EphemerisError(FlybyinvError, ValueError):
    """An epoch or time span outside the installed JPL ephemeris, an unreadable epoch string, or
    a Moon/Sun perturbation requested without an epoch. The message gives the covered range."""


class SpinStateError(FlybyinvError, ValueError):
    """A spin state cannot be built: periods, pole, inertia ratios or energy that are not a valid
    tumbling (SAM) state, or mutually inconsistent. The message names the field and the range
    these inertia ratios allow."""


class TrackingError(FlybyinvError, ValueError):
    """A tracking plan cannot be applied: a station that never sees the body over the arc, a
    pass shorter than the estimators' stencil, an epoch missing or outside the arc. The message
    names the station, track or parameter."""


class InteriorError(FlybyinvError, ValueError):
    """An interior hypothesis or density map cannot be evaluated: an estimate without covariance,
    a lump or core that does not fit inside the shape, or more free parameters than measured
    constraints. The message names the hypothesis, parameter or file."""


class EstimateWarning(UserWarning):
    """An estimate came back but should not be trusted as it stands: the optimiser stopped at a
    bound of its search box (the truth may lie outside; widen the box named in the message), the
    fit statistics reject the model, or a predicted bias exceeds the stated fraction of sigma.
    The estimate's ``status`` is negative and ``flags`` says which check fired."""


class PlausibilityWarning(UserWarning):
    """A setup does not look like a small body: bulk density outside 0.5-8 g/cm^3 or size
    outside 1 m - 100 km. Usually a wrong length unit of the shape file (``--units`` /
    ``body.units``) or a wrong total mass; check both."""


class NoiseSpecError(FlybyinvError, ValueError):
    """A noise specification (``--noise`` or ``observation.noise``) cannot be read: unknown
    source or unit, a negative level, or relative and absolute levels mixed. The message shows
    the accepted syntax."""


class NoExactMoments(FlybyinvError, ValueError):
    """A region of a piecewise-constant density has no exact moment decomposition in this shape
    (a ball crossing the surface of an analytic ellipsoid, two voids that overlap, a void
    crossing both the surface and a core). :func:`flybyinv.body.build_body` then falls back to
    the cell quadrature and says so in ``moments_source``; give the shape as a mesh to keep the
    moments exact."""
