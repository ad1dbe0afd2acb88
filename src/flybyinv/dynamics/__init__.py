"""How the body moves: gravity models, equations of motion, integrators (paper Sec. 2.3)."""

from .attitude import (
    EULER_SEQUENCES,
    attitude_from_axis_angle,
    attitude_from_euler,
    attitude_from_matrix,
    attitude_to_euler,
    attitude_to_rotation,
    rotation_matrices,
    spin_vector,
)
from .elements import (
    FRAMES,
    distance_at_time,
    hyperbola_state,
    orbit_elements,
    time_from_perigee,
    two_body_states,
)
from .forces import gravity_force_torque
from .initial import InitialState, flyby_initial_orbit, time_of_perigee
from .models import (
                     DOP853,
                     RK4,
                     DirectSumGravity,
                     MassMomentGravity,
                     gravity_from_name,
                     integrator_from_name,
)
from .perturbations import Perturbations
from .propagate import EARTH_RADIUS, propagate
from .real_date import force_model_departures, format_departures, perigee, shift_start
from .trajectory import Trajectory

__all__ = [
                     "DOP853",
                     "EARTH_RADIUS",
                     "EULER_SEQUENCES",
                     "FRAMES",
                     "RK4",
                     "DirectSumGravity",
                     "InitialState",
                     "MassMomentGravity",
                     "Perturbations",
                     "Trajectory",
                     "attitude_from_axis_angle",
                     "attitude_from_euler",
                     "attitude_from_matrix",
                     "attitude_to_euler",
                     "attitude_to_rotation",
                     "distance_at_time",
                     "flyby_initial_orbit",
                     "force_model_departures",
                     "format_departures",
                     "gravity_force_torque",
                     "gravity_from_name",
                     "hyperbola_state",
                     "integrator_from_name",
                     "orbit_elements",
                     "perigee",
                     "propagate",
                     "rotation_matrices",
                     "shift_start",
                     "spin_vector",
                     "time_from_perigee",
                     "time_of_perigee",
                     "two_body_states",
]
