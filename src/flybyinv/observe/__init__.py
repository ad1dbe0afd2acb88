"""observe/: what an observer sees of a propagated trajectory (design.md "Observables").

``observe(trajectory, com_offset, ...)`` samples the reference-point position and velocity,
attitude and angular velocity, with optional noise (:class:`NoiseModel`), into
:class:`Observations`; ``write_observations`` / ``read_observations`` (and the trajectory pair)
store them as schema-checked ECSV or CSV files.
"""

from .files import read_observations, read_trajectory, write_observations, write_trajectory
from .noise import NoiseModel
from .observations import Observations
from .sampling import observe

__all__ = [
    "NoiseModel",
    "Observations",
    "observe",
    "read_observations",
    "read_trajectory",
    "write_observations",
    "write_trajectory",
]
