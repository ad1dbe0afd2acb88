"""A :class:`~flybyinv.observe.tracking.TrackingPlan` from plain data (a scenario's TOML table).

Layout (every key optional unless marked)::

    [tracking]
    epoch = "2029-04-13T13:30:00"        # TDB; default: the trajectory's
    [[tracking.track]]
    name = "radar"                       # required
    observables = ["position", "velocity"]   # required
    cadence = 60.0                       # s, required
    stations = ["goldstone-dss14", "green-bank"]  # built-in names, or inline tables
    perigee_gap = 1800.0                 # half-width (s)
    gaps = [[30000.0, 32000.0]]
    night_only = false
    sun_elevation_max_deg = -12.0
    window = [0.0, 86400.0]
    min_pass_samples = 5
    short_passes = "error"
    noise = {range_m = 10.0, range_rate_mm_s = 1.0}     # TrackNoise keys, or
    # noise = {kind = "relative", position = 1e-7, ...}  # NoiseModel keys

    [[tracking.measurement]]             # measurements as instruments make them (issue 17)
    name = "goldstone-mono"              # required
    kind = "radar"                       # required: "radar" | "astrometry" | "photometry"
                                         # | "imaging"
    stations = ["253"]                   # MPC codes: radar [transmitter, receiver] (one:
                                         # monostatic), astrometry and photometry the
                                         # observatories; none for imaging (a spacecraft)
    cadence = 600.0                      # s, required
    observables = ["delay", "doppler"]   # radar
    frequency_mhz = 8560.0               # radar transmit frequency
    perigee_gap = 1800.0                 # and window, gaps, min_elevation_deg as for tracks
    night_only = true                    # astrometry: Sun below sun_elevation_max_deg
    place = "astrometric"                # astrometry: "astrometric" (ADES) | "apparent"
    noise = {delay_us = 0.2, doppler_hz = 0.1}     # InstrumentNoise: delay_us, doppler_hz,
                                                   # arcsec, night_arcsec, mag, night_mag, px
    scattering = {lambert_weight = 0.1}  # photometry: ScatteringLaw keys; shadowing = "auto"
    spacecraft = {offset_m = [8000.0, 4000.0, 3000.0]}   # imaging: or table = [[t, x, y, z]]
    camera = {focal_length_m = 0.15, pixel_pitch_m = 14e-6, width_px = 1020, height_px = 1020}
    landmarks = 100                      # imaging: surface landmarks; require_lit = true

Unknown keys are errors naming ``tracking.track[i].key`` / ``tracking.measurement[i].key``.
"""

from __future__ import annotations

from dataclasses import fields

from ..errors import TrackingError
from .noise_spec import noise_from_spec
from .stations import GOLDSTONE_DSS14, GREEN_BANK, Station
from .tracking import Track, TrackingPlan

BUILTIN_STATIONS = {"goldstone-dss14": GOLDSTONE_DSS14, "green-bank": GREEN_BANK}
"""Stations a plan may name instead of spelling out their coordinates."""

_TRACK_KEYS = {f.name for f in fields(Track)}
_TUPLES = {"observables", "stations", "gaps", "window"}


def _check_keys(table: dict, allowed: set, where: str) -> None:
    if not isinstance(table, dict):
        raise TrackingError(f"`{where}` must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise TrackingError(f"`{where}.{unknown[0]}` is not a known key; allowed: "
                            f"{sorted(allowed)}")


def _station(value, where: str) -> Station:
    if isinstance(value, str):
        if value not in BUILTIN_STATIONS:
            raise TrackingError(f"`{where}` = {value!r} is not a built-in station; known: "
                                f"{sorted(BUILTIN_STATIONS)} (or give a table with name, "
                                "latitude_deg, longitude_deg, height_m, min_elevation_deg)")
        return BUILTIN_STATIONS[value]
    _check_keys(value, {f.name for f in fields(Station)}, where)
    try:
        return Station(**value)
    except TypeError as exc:
        raise TrackingError(f"`{where}`: {exc}") from None


def _noise(value, where: str):
    from ..errors import NoiseSpecError

    try:
        return noise_from_spec(value, where=where)
    except NoiseSpecError as exc:
        raise TrackingError(str(exc)) from None


def tracking_plan_from_dict(table: dict, where: str = "tracking") -> TrackingPlan:
    """Build a :class:`TrackingPlan` from the layout in the module docstring.

    Raises
    ------
    TrackingError
        An unknown key, a missing required key, or a value a Track/Station/noise rejects; the
        message names the field as ``tracking.track[i].key``.
    """
    _check_keys(table, {"epoch", "track", "measurement"}, where)
    measurement_tracks_from_dict(table, where)        # checked here, built by the simulator
    tracks = table.get("track")
    if not isinstance(tracks, list) or not tracks:
        raise TrackingError(f"`{where}.track` must be a non-empty array of tables")
    out = []
    for i, raw in enumerate(tracks):
        here = f"{where}.track[{i}]"
        _check_keys(raw, _TRACK_KEYS, here)
        for key in ("name", "observables", "cadence"):
            if key not in raw:
                raise TrackingError(f"`{here}.{key}` is required")
        kw = dict(raw)
        kw["stations"] = tuple(_station(s, f"{here}.stations[{k}]")
                               for k, s in enumerate(raw.get("stations", ())))
        if "noise" in raw:
            kw["noise"] = _noise(raw["noise"], f"{here}.noise")
        for key in _TUPLES - {"stations"}:
            if key in kw and kw[key] is not None:
                kw[key] = (tuple(tuple(g) for g in kw[key]) if key == "gaps"
                           else tuple(kw[key]))
        try:
            out.append(Track(**kw))
        except TrackingError as exc:
            raise TrackingError(f"`{here}`: {exc}") from None
    return TrackingPlan(tuple(out), epoch=table.get("epoch"))


def measurement_tracks_from_dict(table: dict, where: str = "tracking") -> tuple:
    """The ``[[tracking.measurement]]`` tables as
    :class:`~flybyinv.observe.measurements.simulate.MeasurementTrack` s (module docstring).

    Raises
    ------
    TrackingError
        An unknown or missing key, a value a MeasurementTrack or InstrumentNoise rejects; the
        message names ``tracking.measurement[i].key``.
    """
    from .measurements.simulate import MeasurementTrack
    from .noise import InstrumentNoise

    raw_list = table.get("measurement", [])
    if not isinstance(raw_list, list):
        raise TrackingError(f"`{where}.measurement` must be an array of tables")
    allowed = {f.name for f in fields(MeasurementTrack)}
    out = []
    for i, raw in enumerate(raw_list):
        here = f"{where}.measurement[{i}]"
        _check_keys(raw, allowed, here)
        for key in ("name", "kind", "stations", "cadence"):
            if key not in raw and not (key == "stations" and raw.get("kind") == "imaging"):
                raise TrackingError(f"`{here}.{key}` is required")
        kw = dict(raw)
        noise = kw.pop("noise", {})
        _check_keys(noise, {"delay_us", "doppler_hz", "arcsec", "night_arcsec", "mag",
                            "night_mag", "px", "name"}, f"{here}.noise")
        for key in ("stations", "observables", "window"):
            if key in kw and kw[key] is not None:
                kw[key] = tuple(str(v) if key == "stations" else v for v in kw[key])
        if "gaps" in kw:
            kw["gaps"] = tuple(tuple(g) for g in kw["gaps"])
        try:
            out.append(MeasurementTrack(**kw, noise=InstrumentNoise(**noise)))
        except (TrackingError, TypeError, ValueError) as exc:
            raise TrackingError(f"`{here}`: {exc}") from None
    names = [t.name for t in out]
    if len(set(names)) != len(names):
        raise TrackingError(f"`{where}.measurement` names must be unique, got {names}")
    return tuple(out)
