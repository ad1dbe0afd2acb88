"""Measurements as instruments make them (issue 17): radar delay and Doppler, optical
astrometry, lightcurve photometry and spacecraft imaging of landmarks.

* :mod:`.base` — the interface: a frozen value per kind (:class:`Measurements`), its model
  (:class:`MeasurementModel`: ``predict(state)``, ``partials(state)`` with respect to the
  reference point's position and velocity), :func:`measurement_model`, UTC <-> TDB seconds;
* :mod:`.lighttime` — the light-time kernels on plain arrays;
* :mod:`.radar` — :class:`RadarDelay`, :class:`RadarDoppler`; :mod:`.optical` —
  :class:`OpticalAstrometry`; :mod:`.observatories` — sites by MPC code;
* :mod:`.photometry` — :class:`Photometry` (lightcurves; the scattering law and the shape's
  facets in :mod:`.scattering`); :mod:`.imaging` — :class:`LandmarkImaging` (a companion
  spacecraft's camera); :mod:`.simulate_attitude` simulates both; :mod:`.ecsv` — their files;
* :mod:`.simulate` — measurements of a trajectory under a plan; :mod:`.ades` — the MPC's ADES
  (PSV) reader and writer; :mod:`.spk` — SPICE SPK kernels of trajectories.
"""

from .base import (
    MODELS,
    MeasurementModel,
    Measurements,
    ReferenceState,
    measurement_model,
    round_to_utc,
    seconds_to_utc,
    utc_to_seconds,
)
from .imaging import Camera, LandmarkImaging
from .observatories import BUILTIN as BUILTIN_STATIONS
from .optical import OpticalAstrometry
from .photometry import Photometry
from .radar import RadarDelay, RadarDoppler
from .scattering import ScatteringLaw

__all__ = [
    "BUILTIN_STATIONS",
    "MODELS",
    "Camera",
    "LandmarkImaging",
    "MeasurementModel",
    "Measurements",
    "OpticalAstrometry",
    "Photometry",
    "RadarDelay",
    "RadarDoppler",
    "ReferenceState",
    "ScatteringLaw",
    "measurement_model",
    "round_to_utc",
    "seconds_to_utc",
    "utc_to_seconds",
]
