"""flybyinv: an asteroid's mass distribution from the orbit and spin of a close planetary flyby.

Pipeline (docs/design.md §1)::

    Scenario -> MassModel -> Trajectory -> Observations -> Estimate -> Campaign -> Report

Conventions: SI units; inertial frame N geocentric non-rotating; body frame B = the shape's axes
with origin at the reference point; quaternions scalar-first rotating B into N; angular velocity
of B relative to N expressed in B; centre-of-mass offset ``c`` from the reference point in B.
"""

__version__ = "0.1.0"

GM_EARTH = 3.986004418e14
"""Earth's gravitational parameter (m^3 s^-2), docs/design.md §2."""

_VERBS = {
    "build_body": "flybyinv.body", "load_shape": "flybyinv.body",
    "propagate": "flybyinv.dynamics", "observe": "flybyinv.observe",
    "read_observations": "flybyinv.observe", "invert": "flybyinv.invert",
    "load_scenario": "flybyinv.scenarios", "simulate": "flybyinv.scenarios",
    "reproduce": "flybyinv.studies", "write_reproduction_report": "flybyinv.report",
}
__all__ = [
    "GM_EARTH",
    "__version__",
    "build_body",
    "invert",
    "load_scenario",
    "load_shape",
    "observe",
    "propagate",
    "read_observations",
    "reproduce",
    "simulate",
    "write_reproduction_report",
]


def __getattr__(name):
    """The pipeline's verbs, imported on first use (``import flybyinv`` stays light)."""
    if name in _VERBS:
        import importlib

        return getattr(importlib.import_module(_VERBS[name]), name)
    raise AttributeError(f"module 'flybyinv' has no attribute {name!r}")
