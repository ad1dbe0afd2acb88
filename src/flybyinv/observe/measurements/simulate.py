"""Measurements of a propagated trajectory under a plan (radar passes, astrometry nights).

A :class:`MeasurementTrack` says what an instrument records: ``kind = "radar"`` (round-trip
delays and/or Dopplers from a transmitter/receiver pair, MPC codes) or ``"astrometry"`` (RA/Dec
from one or more observatories), the cadence, window, gaps and noise
(:class:`~flybyinv.observe.noise.InstrumentNoise`). :func:`observe_measurements` keeps the
cadence samples where every station of the track sees the body above its elevation mask (and,
for astrometry, the Sun is below ``sun_elevation_max_deg`` there), moves each to the nearest UTC
microsecond (ADES time resolution: a file written and read back holds the same times), takes
the reference point's true state there (``r_o = r_c - R c``, ``v_o = v_c - R (omega × c)``,
stepped by the <= 0.5 µs with its velocity and Earth's point-mass acceleration), and predicts
the values through the same light-time solution the fits use (:mod:`.radar`, :mod:`.optical`).

Noise (seeded ``rng``): delay ``N(0, delay_us)``, Doppler ``N(0, doppler_hz)``; astrometry
``N(0, arcsec)`` per coordinate plus one ``N(0, night_arcsec)`` per coordinate, observatory and
local night (:func:`.optical.night_labels`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...core.observe.observables import reference_point_state
from ...errors import TrackingError
from ..model import ObservationModel
from ..noise import InstrumentNoise
from ..sampling import _normalise_rng, _select
from ..stations import elevation_deg, station_geometry, sun_direction
from .base import ReferenceState, arcsec, epoch_time, measurement_model, round_to_utc
from .lighttime import gravity
from .observatories import resolve_stations
from .optical import OpticalAstrometry, night_labels
from .radar import RadarDelay, RadarDoppler

KINDS = ("radar", "astrometry", "photometry", "imaging")
RADAR_OBSERVABLES = ("delay", "doppler")


@dataclass(frozen=True)
class MeasurementTrack:
    """One instrument's schedule (module docstring).

    ``stations``: radar ``(transmitter, receiver)`` codes (one code: monostatic), astrometry the
    observatories' codes; ``observables`` (radar): ``"delay"`` and/or ``"doppler"``;
    ``frequency_mhz``: transmit frequency; ``place`` (astrometry): ``"astrometric"`` |
    ``"apparent"``; ``min_elevation_deg``: override of the stations' masks. Photometry
    (observatories' codes in ``stations``, night as astrometry): ``scattering`` (a
    :class:`~.scattering.ScatteringLaw` table), ``shadowing``; imaging (no stations: a
    spacecraft, :mod:`.simulate_attitude`): ``spacecraft`` (``{offset_m = [...]}`` or
    ``{table = [...]}``), ``camera`` (a :class:`~.imaging.Camera` table), ``landmarks``
    (number of surface landmarks), ``require_lit``."""

    name: str
    kind: str
    cadence: float
    stations: tuple = ()
    observables: tuple = RADAR_OBSERVABLES
    frequency_mhz: float = 8560.0
    window: tuple | None = None
    gaps: tuple = ()
    perigee_gap: float = 0.0
    night_only: bool = True
    sun_elevation_max_deg: float = -12.0
    min_elevation_deg: float | None = None
    place: str = "astrometric"
    noise: InstrumentNoise = field(default_factory=InstrumentNoise)
    scattering: dict | None = None
    shadowing: str = "auto"
    spacecraft: dict | None = None
    camera: dict | None = None
    landmarks: int = 200
    require_lit: bool = True

    def __post_init__(self):
        where = f"measurement track {self.name!r}"
        if self.kind not in KINDS:
            raise TrackingError(f"{where}: `kind` must be one of {KINDS}, got {self.kind!r}")
        if not (isinstance(self.cadence, (int, float)) and math.isfinite(self.cadence)
                and self.cadence > 0):
            raise TrackingError(f"{where}: `cadence` must be > 0 s, got {self.cadence!r}")
        st = tuple(str(s) for s in self.stations)
        if self.kind == "radar" and len(st) == 1:
            st = st * 2
        if self.kind == "imaging":
            if st:
                raise TrackingError(f"{where}: an imaging track is a spacecraft's: give "
                                    "`spacecraft`, not `stations`")
            if self.spacecraft is None:
                raise TrackingError(f"{where}: `spacecraft` is needed ({{offset_m = [x, y, z]}}"
                                    " m in N from the reference point, or {table = [...]})")
            if isinstance(self.landmarks, bool) or not (isinstance(self.landmarks, int)
                                                        and self.landmarks >= 1):
                raise TrackingError(f"{where}: `landmarks` must be an integer >= 1, got "
                                    f"{self.landmarks!r}")
        elif not st or (self.kind == "radar" and len(st) != 2):
            raise TrackingError(f"{where}: `stations` must be [transmitter, receiver] (radar) "
                                f"or observatory codes (astrometry), got {self.stations!r}")
        object.__setattr__(self, "stations", st)
        bad = [o for o in self.observables if o not in RADAR_OBSERVABLES]
        if self.kind == "radar" and (bad or not self.observables):
            raise TrackingError(f"{where}: `observables` must be a non-empty subset of "
                                f"{RADAR_OBSERVABLES}, got {self.observables!r}")
        if not (math.isfinite(self.frequency_mhz) and self.frequency_mhz > 0):
            raise TrackingError(f"{where}: `frequency_mhz` must be > 0, got "
                                f"{self.frequency_mhz!r}")
        if not isinstance(self.noise, InstrumentNoise):
            raise TrackingError(f"{where}: `noise` must be an InstrumentNoise")


def _visible(trajectory, idx, stations, track, epoch):
    """Mask over ``idx``: every station above its mask (and night for astrometry)."""
    t = trajectory.t[idx]
    keep = np.ones(t.size, dtype=bool)
    sun = sun_direction(epoch, t) if track.kind in ("astrometry", "photometry") \
        and track.night_only else None
    for st in stations:
        pos, up = station_geometry(st, epoch, t)
        mask = st.min_elevation_deg if track.min_elevation_deg is None \
            else track.min_elevation_deg
        keep &= elevation_deg(trajectory.r_c[idx], pos, up) >= mask
        if sun is not None:
            keep &= np.degrees(np.arcsin(np.clip(np.einsum("ij,ij->i", sun, up), -1, 1))) \
                <= track.sun_elevation_max_deg
    return keep


def _grid(trajectory, track):
    idx = _select(trajectory.t, track.cadence, track.window)
    t = trajectory.t[idx]
    keep = np.ones(t.size, dtype=bool)
    gaps = list(track.gaps)
    if track.perigee_gap > 0:
        tp = float(trajectory.t[np.argmin(trajectory.distance)])
        gaps.append((tp - track.perigee_gap, tp + track.perigee_gap))
    for g0, g1 in gaps:
        keep &= ~((t >= g0) & (t <= g1))
    return idx[keep]


def true_state(trajectory, com_offset, idx, t_new, gm):
    """The reference point's state and attitude at ``t_new`` (s), within a microsecond of the
    trajectory samples ``idx``: ``(ReferenceState, q, omega)``."""
    c = np.asarray(getattr(com_offset, "com_offset", com_offset), dtype=float)
    q, w = trajectory.q[idx], trajectory.omega[idx]
    r, v = reference_point_state(trajectory.r_c[idx], trajectory.v_c[idx], q, w, c)
    a, _ = gravity(r, gm)
    d = (t_new - trajectory.t[idx])[:, None]
    return ReferenceState(t_new, r + v * d + 0.5 * a * d * d, v + a * d, q, w), q, w


def observe_measurements(trajectory, com_offset, tracks, *, rng=None, epoch=None,
                         meta=None, draw_noise: bool = True, shape=None) -> dict:
    """Measurements of ``trajectory`` under ``tracks`` (module docstring).

    The values' sigmas are always the tracks' stated precision (what an ADES file reports and
    the fits weight with); ``draw_noise=False`` leaves the values noise-free (their model's
    ``noise`` then records no noise: ``InstrumentNoise()``).

    Returns ``{track name: [values]}``: a radar track gives a :class:`RadarDelay` and/or a
    :class:`RadarDoppler`, an astrometry track one :class:`OpticalAstrometry` (all its
    observatories, time order), a photometry track one :class:`~.photometry.Photometry`, an
    imaging track one :class:`~.imaging.LandmarkImaging` (:mod:`.simulate_attitude`; both need
    the body's ``shape``). Each value's ``meta`` records ``track``, ``seed`` and
    ``attitude_samples`` (the trajectory indices of its samples, for the truth's attitude).

    Raises
    ------
    TrackingError
        A track none of whose samples is visible, a trajectory without an epoch, a photometry
        or imaging track without ``shape``.
    """
    epoch = epoch if epoch is not None else trajectory.meta.get("epoch_tdb") \
        or trajectory.meta.get("epoch")
    if epoch is None:
        raise TrackingError("measurements need a real-date trajectory (meta 'epoch_tdb')")
    gen, seed = _normalise_rng(rng)
    base = ObservationModel.from_trajectory_meta({**trajectory.meta, "epoch_tdb": epoch})
    ep = epoch_time(base)
    out = {}
    for track in tracks:
        stations = resolve_stations(track.stations, where=f"track {track.name!r}") \
            if track.stations else {}
        idx = _grid(trajectory, track)
        drawn = track.noise if draw_noise else InstrumentNoise(name="none")
        model = replace(base, noise=drawn)
        z_scale = 1.0 if draw_noise else 0.0
        extra = {"track": track.name, "seed": seed, **(meta or {})}
        noise = track.noise
        if track.kind in ("photometry", "imaging"):
            out[track.name] = [_attitude_kind(trajectory, com_offset, track, stations, model,
                                              idx, gen=gen, z_scale=z_scale, shape=shape,
                                              extra=extra, gm=base.gm)]
            continue
        if track.kind == "radar":
            keep = _visible(trajectory, idx, [stations[s] for s in track.stations], track, epoch)
            if not np.any(keep):
                raise TrackingError(f"track {track.name!r}: the body is never above the masks "
                                    f"of {', '.join(track.stations)}")
            k = idx[keep]
            t = round_to_utc(trajectory.t[k], ep)
            state, _, _ = true_state(trajectory, com_offset, k, t, base.gm)
            common = {"t": t, "transmitter": track.stations[0], "receiver": track.stations[1],
                      "frequency": track.frequency_mhz * 1e6, "stations": stations,
                      "meta": {**extra, "attitude_samples": k.tolist()}}
            values = []
            if "delay" in track.observables:
                z = z_scale * gen.standard_normal(t.size)
                m = RadarDelay(delay=np.ones(t.size), model=model, **common)
                d = measurement_model(m).predict(state)[:, 0]
                s = noise.delay_us * 1e-6
                values.append(m.with_values(d + s * z, np.full(t.size, s)))
            if "doppler" in track.observables:
                z = z_scale * gen.standard_normal(t.size)
                m = RadarDoppler(doppler=np.zeros(t.size), model=model, **common)
                f = measurement_model(m).predict(state)[:, 0]
                s = noise.doppler_hz
                values.append(m.with_values(f + s * z, np.full(t.size, s)))
            out[track.name] = values
            continue
        from .simulate_attitude import night_samples
        k, codes = night_samples(trajectory, idx, track, stations, epoch, _visible)
        t = round_to_utc(trajectory.t[k], ep)
        state, _, _ = true_state(trajectory, com_offset, k, t, base.gm)
        lon = np.array([stations[c].longitude_deg for c in codes])
        night = night_labels(t, lon, ep)
        s_white, s_night = float(arcsec(noise.arcsec)), float(arcsec(noise.night_arcsec))
        m = OpticalAstrometry(t=t, station=codes, ra=np.zeros(t.size), dec=np.zeros(t.size),
                              sigma_ra=s_white, sigma_dec=s_white, night=night,
                              sigma_night=s_night, place=track.place, stations=stations,
                              model=model, meta={**extra, "attitude_samples": k.tolist()})
        clean = measurement_model(m).predict(state)
        err = z_scale * s_white * gen.standard_normal((t.size, 2))
        groups = m.groups()
        common = z_scale * s_night * gen.standard_normal((groups.max() + 1, 2))
        err += np.where(groups[:, None] >= 0, common[np.maximum(groups, 0)], 0.0)
        ra = clean[:, 0] + err[:, 0] / np.cos(clean[:, 1])
        out[track.name] = [m.with_values(np.stack([ra, clean[:, 1] + err[:, 1]], axis=1))]
    return out


def _attitude_kind(trajectory, com_offset, track, stations, model, idx, *, gen, z_scale, shape,
                   extra, gm):
    """A photometry or imaging track (:mod:`.simulate_attitude`)."""
    from . import simulate_attitude as SA

    if shape is None:
        raise TrackingError(f"track {track.name!r}: {track.kind} needs the body's shape "
                            "(observe_measurements(..., shape=))")

    def state_at(k, t):
        return true_state(trajectory, com_offset, k, t, gm)[0]

    if track.kind == "photometry":
        return SA.observe_photometry(trajectory, track, stations, model, idx, state_at,
                                     _visible, gen=gen, z_scale=z_scale, shape=shape,
                                     extra=extra)
    return SA.observe_imaging(trajectory, track, model, idx, state_at, gen=gen,
                              z_scale=z_scale, shape=shape, extra=extra)
