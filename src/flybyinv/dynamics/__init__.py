"""How the body moves: gravity models, equations of motion, integrators (paper Sec. 2.3)."""

from .initial import InitialState, flyby_initial_orbit, time_of_perigee
from .models import (
                     DOP853,
                     RK4,
                     DirectSumGravity,
                     MassMomentGravity,
                     gravity_from_name,
                     integrator_from_name,
)
from .propagate import EARTH_RADIUS, propagate
from .trajectory import Trajectory

__all__ = [
                     "DOP853",
                     "EARTH_RADIUS",
                     "RK4",
                     "DirectSumGravity",
                     "InitialState",
                     "MassMomentGravity",
                     "Trajectory",
                     "flyby_initial_orbit",
                     "gravity_from_name",
                     "integrator_from_name",
                     "propagate",
                     "time_of_perigee",
]
