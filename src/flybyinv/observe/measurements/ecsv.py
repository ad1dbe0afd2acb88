"""Lightcurves and landmark images as documented ECSV files (issue 17, item 7).

Both are astropy ``Table`` s in ECSV (``ascii.ecsv``: units in the column header, float64
written with ``repr`` so the round trip is exact), the typed observation record in the YAML
header (``observation_model``, :meth:`~flybyinv.observe.model.ObservationModel.to_meta`, schema 2)
beside ``flybyinv_schema: 1`` and ``flybyinv_table`` (``photometry`` | ``landmark_imaging``).

Lightcurve (:func:`write_lightcurve`, :func:`read_lightcurve`), one row per magnitude:

================  =====  ===========================================================================
column            unit   meaning
================  =====  ===========================================================================
``time_utc``             light-time corrected epoch (UTC, ISO, µs): when the light left the body
``t_tdb``         s      the same instant as seconds past the record's TDB ``epoch`` (exact)
``station``              observatory (MPC code; the header's ``stations`` gives user sites)
``magnitude``     mag    the measured magnitude, ``m = m0 - 2.5 log10(L) + 5 log10(r Delta)``
``sigma_mag``     mag    its 1-sigma
``session``              night label sharing a zero point of 1-sigma ``sigma_session_mag``
``r_sun``         au     body-Sun distance          } the geometry (written when the body's
``delta``         au     body-observer distance     } positions are given: simulations, or
``phase_angle``   deg    Sun-body-observer angle    } a fit's orbit); informational on
``light_time``    s      body -> observer           } reading: the model recomputes it from
``sun_x, _y, _z``        unit vector body -> Sun, N } the orbit
``obs_x, _y, _z``        unit vector body -> observer, N
================  =====  ===========================================================================

Header keys: ``scattering`` (:class:`~.scattering.ScatteringLaw`: ``law``, ``lambert_weight``,
``phase_a0``, ``phase_d_rad``, ``phase_k_per_rad``, ``zero_point_mag``), ``shadowing``,
``sigma_session_mag``, ``shape`` (name, digest and facet count of the mesh the magnitudes were
computed on: the file does not hold the mesh, :func:`read_lightcurve` takes it as ``shape=``),
``stations`` (user sites, geodetic), ``meta`` (the value's provenance).

Landmark images (:func:`write_imaging`, :func:`read_imaging`), one row per landmark in an image:
``time_utc``, ``t_tdb`` (s), ``landmark`` (catalogue index), ``landmark_x, _y, _z`` (m, B),
``u``, ``v`` (px), ``sigma_px`` (px), ``sc_x, _y, _z`` (m, N: the spacecraft relative to the
reference point), ``cam_qw, _qx, _qy, _qz`` (camera -> N); header ``camera``
(:class:`~.imaging.Camera`), ``spacecraft``, ``n_landmarks``.

Bad files are :class:`~flybyinv.errors.ObservationFileError` s naming the file (and the row).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ...errors import ObservationFileError, TrackingError
from .._tables import plain
from ..model import ObservationModel
from ..stations import Station
from .base import epoch_time, measurement_model, seconds_to_utc
from .imaging import Camera, LandmarkImaging
from .photometry import AU, Photometry
from .scattering import ScatteringLaw, facets_of

SCHEMA = 1
XYZ = ("x", "y", "z")


def _write(path, columns, units, meta):
    from astropy.table import Column, Table

    path = Path(path)
    table = Table([Column(v, name=k, unit=units.get(k) or None) for k, v in columns.items()],
                  meta=plain(meta))
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        table.write(tmp, format="ascii.ecsv", overwrite=True)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def _read(path, table_kind):
    from astropy.table import Table

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(path)
    try:
        table = Table.read(path, format="ascii.ecsv")
    except (ValueError, TypeError, KeyError, IndexError, OSError) as exc:  # a malformed file
        raise ObservationFileError(f"{path}: not a readable ECSV table ({exc})") from None
    meta = dict(table.meta)
    if meta.get("flybyinv_table") != table_kind:
        raise ObservationFileError(f"{path}: `flybyinv_table` is {meta.get('flybyinv_table')!r}"
                                   f", expected {table_kind!r}")
    if meta.get("flybyinv_schema") != SCHEMA:
        raise ObservationFileError(f"{path}: `flybyinv_schema` {meta.get('flybyinv_schema')!r}"
                                   f"; this flybyinv reads {SCHEMA}")
    try:
        model = ObservationModel.from_meta(meta.get("observation_model"))
    except ObservationFileError as exc:
        raise ObservationFileError(f"{path}: {exc}") from None
    return path, table, meta, model


def _column(path, table, name, unit=None, dtype=float):
    if name not in table.colnames:
        raise ObservationFileError(f"{path}: missing column `{name}`")
    col = table[name]
    if unit is not None:
        from astropy.units import UnitConversionError

        try:
            a = col.quantity.to_value(unit) if col.unit is not None else np.asarray(col)
        except (UnitConversionError, TypeError, ValueError):
            raise ObservationFileError(f"{path}: column `{name}` has unit {col.unit}, not "
                                       f"convertible to {unit}") from None
    else:
        a = np.asarray(col)
    try:
        a = np.asarray(a, dtype=dtype)
    except (TypeError, ValueError):
        raise ObservationFileError(f"{path}: column `{name}` is not {dtype.__name__}") from None
    if dtype is float and not np.all(np.isfinite(a)):
        k = int(np.argmax(~np.isfinite(a)))
        raise ObservationFileError(f"{path} row {k + 1}: `{name}` is not a finite number")
    return a


def _stations_record(stations, builtin_codes):
    return {c: {"name": s.name, "latitude_deg": s.latitude_deg,
                "longitude_deg": s.longitude_deg, "height_m": s.height_m,
                "min_elevation_deg": s.min_elevation_deg}
            for c, s in stations.items() if c not in builtin_codes}


def write_lightcurve(path, value: Photometry, positions=None, attitude=None) -> None:
    """Write ``value`` as a lightcurve ECSV (module docstring). ``positions`` (n, 3) m, N: the
    reference point at the samples, to write the geometry columns (with ``attitude`` (n, 4)
    too, only to evaluate the model; the columns do not depend on it)."""
    from .observatories import BUILTIN

    if not isinstance(value, Photometry):
        raise TypeError(f"`value` must be Photometry, got {type(value).__name__}")
    ep = epoch_time(value.model)
    cols = {"time_utc": np.array(seconds_to_utc(value.t, ep)), "t_tdb": value.t,
            "station": value.station, "magnitude": value.magnitude,
            "sigma_mag": value.sigma_mag, "session": value.session}
    units = {"t_tdb": "s", "magnitude": "mag", "sigma_mag": "mag"}
    if positions is not None:
        from .base import ReferenceState

        q = np.tile([1.0, 0.0, 0.0, 0.0], (len(value), 1)) if attitude is None else attitude
        s = measurement_model(value).solve(ReferenceState(value.t, np.asarray(positions,
                                                                             float),
                                                          np.zeros((len(value), 3)), q))
        cols.update({"r_sun": s["d_sun"] / AU, "delta": s["d_obs"] / AU,
                     "phase_angle": np.degrees(s["alpha"]), "light_time": s["light_time"]})
        units.update({"r_sun": "AU", "delta": "AU", "phase_angle": "deg", "light_time": "s"})
        for i, a in enumerate(XYZ):
            cols[f"sun_{a}"] = s["s_n"][:, i]
        for i, a in enumerate(XYZ):
            cols[f"obs_{a}"] = s["o_n"][:, i]
    shape = None
    if value.shape is not None:
        f = facets_of(value.shape)
        shape = {"name": f.name, "digest": f.key, "n_facets": int(f.areas.size),
                 "convex": bool(f.convex)}
    meta = {"flybyinv_schema": SCHEMA, "flybyinv_table": "photometry",
            "observation_model": value.model.to_meta(),
            "scattering": value.scattering.to_dict(), "shadowing": value.shadowing,
            "sigma_session_mag": value.sigma_session_mag, "shape": shape,
            "stations": _stations_record(value.stations, BUILTIN), "meta": value.meta}
    _write(path, cols, units, meta)


def _user_stations(path, meta):
    out = {}
    for code, rec in (meta.get("stations") or {}).items():
        try:
            out[str(code)] = Station(**rec)
        except (TypeError, ValueError, TrackingError) as exc:
            raise ObservationFileError(f"{path}: station {code!r}: {exc}") from None
    return out


def read_lightcurve(path, *, shape=None) -> Photometry:
    """A :class:`Photometry` from a lightcurve ECSV (module docstring); ``shape``: the mesh its
    model is to see (its digest is compared with the header's: a different mesh is allowed, and
    recorded in ``meta['shape_differs']``)."""
    path, table, meta, model = _read(path, "photometry")
    n = len(table)
    t = _column(path, table, "t_tdb", "s")
    station = np.asarray(table["station"], dtype=str) if "station" in table.colnames else None
    if station is None:
        raise ObservationFileError(f"{path}: missing column `station`")
    mag = _column(path, table, "magnitude", "mag")
    sig = _column(path, table, "sigma_mag", "mag")
    if np.any(sig < 0):
        k = int(np.argmax(sig < 0))
        raise ObservationFileError(f"{path} row {k + 1}: `sigma_mag` is negative")
    session = _column(path, table, "session", dtype=int) if "session" in table.colnames \
        else np.full(n, -1)
    extra = dict(meta.get("meta") or {})
    extra.update({"source": str(path), "rows": list(range(1, n + 1))})
    rec = meta.get("shape")
    if shape is not None and rec:
        extra["shape_differs"] = facets_of(shape).key != rec.get("digest")
    try:
        return Photometry(t=t, station=station, magnitude=mag, sigma_mag=sig, session=session,
                          sigma_session_mag=float(meta.get("sigma_session_mag", 0.0)),
                          shape=shape, scattering=ScatteringLaw.from_dict(meta.get("scattering"),
                                                                          where=f"{path}: "
                                                                                "scattering"),
                          shadowing=meta.get("shadowing", "auto"),
                          stations=_user_stations(path, meta), model=model, meta=extra)
    except (ValueError, TypeError) as exc:
        raise ObservationFileError(f"{path}: {exc}") from None


def write_imaging(path, value: LandmarkImaging) -> None:
    """Write ``value`` as a landmark-imaging ECSV (module docstring)."""
    if not isinstance(value, LandmarkImaging):
        raise TypeError(f"`value` must be LandmarkImaging, got {type(value).__name__}")
    ep = epoch_time(value.model)
    lm = value.landmarks[value.landmark]
    cols = {"time_utc": np.array(seconds_to_utc(value.t, ep)), "t_tdb": value.t,
            "landmark": value.landmark}
    cols.update({f"landmark_{a}": lm[:, i] for i, a in enumerate(XYZ)})
    cols.update({"u": value.u, "v": value.v, "sigma_px": value.sigma_px})
    cols.update({f"sc_{a}": value.sc_position[:, i] for i, a in enumerate(XYZ)})
    cols.update({f"cam_q{a}": value.camera_q[:, i] for i, a in enumerate("wxyz")})
    units = {"t_tdb": "s", "u": "pix", "v": "pix", "sigma_px": "pix",
             **{f"landmark_{a}": "m" for a in XYZ}, **{f"sc_{a}": "m" for a in XYZ}}
    meta = {"flybyinv_schema": SCHEMA, "flybyinv_table": "landmark_imaging",
            "observation_model": value.model.to_meta(), "camera": value.camera.to_dict(),
            "spacecraft": value.spacecraft, "n_landmarks": int(value.landmarks.shape[0]),
            "meta": value.meta}
    _write(path, cols, units, meta)


def read_imaging(path) -> LandmarkImaging:
    """A :class:`LandmarkImaging` from its ECSV (module docstring); the landmark catalogue is
    rebuilt from the rows (a landmark never seen keeps its index, with NaN coordinates)."""
    path, table, meta, model = _read(path, "landmark_imaging")
    n = len(table)
    t = _column(path, table, "t_tdb", "s")
    idx = _column(path, table, "landmark", dtype=int)
    if n and idx.min() < 0:
        raise ObservationFileError(f"{path} row {int(np.argmin(idx)) + 1}: negative landmark")
    lm_rows = np.stack([_column(path, table, f"landmark_{a}", "m") for a in XYZ], axis=1)
    k = int(max(meta.get("n_landmarks", 0), idx.max() + 1 if n else 0))
    catalogue = np.full((k, 3), np.nan)
    catalogue[idx] = lm_rows
    if n and not np.allclose(catalogue[idx], lm_rows, rtol=0, atol=0):
        raise ObservationFileError(f"{path}: one landmark index holds different coordinates")
    catalogue = np.where(np.isfinite(catalogue), catalogue, 0.0)
    u, v = _column(path, table, "u", "pix"), _column(path, table, "v", "pix")
    sig = _column(path, table, "sigma_px", "pix")
    sc = np.stack([_column(path, table, f"sc_{a}", "m") for a in XYZ], axis=1)
    cq = np.stack([_column(path, table, f"cam_q{a}") for a in "wxyz"], axis=1)
    extra = dict(meta.get("meta") or {})
    extra.update({"source": str(path), "rows": list(range(1, n + 1))})
    try:
        return LandmarkImaging(t=t, landmark=idx, landmarks=catalogue, u=u, v=v, sigma_px=sig,
                               sc_position=sc, camera_q=cq,
                               camera=Camera.from_dict(meta.get("camera"),
                                                       where=f"{path}: camera"),
                               spacecraft=str(meta.get("spacecraft", "companion")),
                               model=model, meta=extra)
    except (ValueError, TypeError) as exc:
        raise ObservationFileError(f"{path}: {exc}") from None
