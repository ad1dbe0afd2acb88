"""observe/: what an observer sees of a propagated trajectory (docs/design.md §8).

``observe(trajectory, com_offset, ...)`` samples the reference-point position and velocity,
attitude and angular velocity, with optional noise (:class:`NoiseModel`), into
:class:`Observations`; ``write_observations`` / ``read_observations`` (and the trajectory pair)
store them as schema-checked ECSV or CSV files. ``observe_plan(trajectory, com_offset, plan)``
samples a :class:`TrackingPlan` (stations, passes, gaps, absolute noise) per track.
"""

from .files import read_observations, read_trajectory, write_observations, write_trajectory
from .noise import NoiseModel
from .observations import Observations
from .sampling import observe
from .stations import GOLDSTONE_DSS14, GREEN_BANK, Station
from .tracking import Track, TrackingPlan, TrackNoise, observe_plan, split_segments

__all__ = [
    "GOLDSTONE_DSS14",
    "GREEN_BANK",
    "NoiseModel",
    "Observations",
    "Station",
    "Track",
    "TrackNoise",
    "TrackingPlan",
    "observe",
    "observe_plan",
    "read_observations",
    "read_trajectory",
    "split_segments",
    "write_observations",
    "write_trajectory",
]
