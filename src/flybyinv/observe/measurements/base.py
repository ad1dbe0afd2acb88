"""The measurement interface: a typed value per kind and a model per kind (issue 17).

A *measurement value* (:class:`Measurements` and its subclasses in :mod:`.radar` and
:mod:`.optical`) is a frozen dataclass of read-only arrays: sample times ``t`` (s past the TDB
epoch of its :class:`~flybyinv.observe.model.ObservationModel`), the measured ``values`` (n,
dim) in SI units, their 1-sigmas ``sigma`` (n, dim), the instrument metadata (station codes,
transmit frequency) and the ``model`` record whose ``observables`` is the value's ``kind``. Its
covariance (per sample, or in blocks across samples, e.g. a night's common error) is whitened
in one place, :mod:`flybyinv.observe.whitening` (:meth:`Measurements.whitener`).

A *measurement model* (:class:`MeasurementModel`, one per kind, built by
:func:`measurement_model`) predicts the values from the reference point's state at the sample
times, :class:`ReferenceState`, and gives the partials::

    model.predict(state)  -> (n, dim)                       measurement units (s, Hz, rad)
    model.partials(state) -> {"r": (n, dim, 3), "v": (n, dim, 3)}

with respect to the reference point's geocentric position and velocity at each sample, so an
orbit fit chains them with its state-transition matrix (``dy/dx0 = P_r Phi_r + P_v Phi_v``).
Kinds that depend on the attitude (photometry, imaging) read ``state.q``/``state.omega`` and add
a ``"phi"`` block (n, dim, 3): the derivative with respect to a body-frame rotation vector
``dphi`` of the attitude at each sample, ``q -> q ⊗ exp(dphi)`` (the convention of the batch
attitude fit's ``phi0`` and of its variational sensitivities); the fitters use the blocks a model
returns (``needs_attitude`` says which models read the attitude).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, fields, replace
from typing import ClassVar

import numpy as np

from ..._values import frozen_array
from ...errors import ObservationFileError
from ..model import ObservationModel

TIME_MATCH_TOL = 1e-6
"""s: two sample times within this are the same sample (ADES times have 1 µs resolution)."""


def frozen_strings(name: str, value, n: int) -> np.ndarray:
    """A read-only (n,) array of str (station codes)."""
    a = np.asarray(value, dtype=str)
    if a.ndim == 0:
        a = np.full(n, str(a))
    if a.shape != (n,):
        raise ValueError(f"`{name}` must hold one code per sample ({n}), got shape {a.shape}")
    a = a.copy()
    a.setflags(write=False)
    return a


def session_groups(station, session) -> np.ndarray:
    """(n,) integer group of a common error per (station, session) pair -- an observing night,
    a photometric session; -1 where ``session`` is negative (no common error)."""
    out = np.full(len(station), -1)
    keys: dict = {}
    for k, (s, g) in enumerate(zip(station, session, strict=True)):
        if g >= 0:
            out[k] = keys.setdefault((s, int(g)), len(keys))
    return out


def epoch_time(model: ObservationModel):
    """The model's epoch as an astropy Time (TDB); an error when the record has none."""
    from astropy.time import Time

    if model.epoch is None:
        raise ObservationFileError("measurements need the model's `epoch` (TDB) to place their "
                                   "UTC times; the record has none")
    return Time(model.epoch, scale="tdb")


def utc_to_seconds(utc, epoch) -> np.ndarray:
    """Seconds past the TDB ``epoch`` of UTC times (ISO strings or astropy Time)."""
    from astropy.time import Time

    from ..stations import offline_iers

    with offline_iers():
        tt = utc if isinstance(utc, Time) else Time(list(np.atleast_1d(utc)), scale="utc")
        return np.atleast_1d((tt.tdb - epoch).to_value("s")).astype(float)


def seconds_to_utc(t, epoch, precision: int = 6) -> list:
    """ISO UTC strings ``YYYY-MM-DDThh:mm:ss.ffffffZ`` of ``t`` (s past the TDB ``epoch``)."""
    import astropy.units as u

    from ..stations import offline_iers

    with offline_iers():
        tt = (epoch + np.asarray(t, dtype=float) * u.s).utc
        tt.precision = precision
        return [s + "Z" for s in np.atleast_1d(tt.isot)]


def round_to_utc(t, epoch, precision: int = 6) -> np.ndarray:
    """The times ``t`` moved to the nearest UTC instant of ``precision`` decimals of a second
    (ADES times), as seconds past the TDB ``epoch`` (both directions through the same strings,
    so a file written and read back gives these times bit for bit)."""
    return utc_to_seconds(seconds_to_utc(t, epoch, precision), epoch)


@dataclass(frozen=True)
class ReferenceState:
    """The reference point's state at the sample times of a measurement value (SI, N).

    ``t`` (n,) s past the epoch (TDB); ``r`` (n, 3) m, ``v`` (n, 3) m/s geocentric in N;
    ``q`` (n, 4) B -> N and ``omega`` (n, 3) rad/s in B when a model needs the attitude."""

    t: np.ndarray
    r: np.ndarray
    v: np.ndarray
    q: np.ndarray | None = None
    omega: np.ndarray | None = None


@dataclass(frozen=True, kw_only=True)
class Measurements:
    """Base of the measurement values (module docstring). Subclasses set ``kind``, ``dim``,
    ``component_names``, ``units`` and the fields of their instrument."""

    kind: ClassVar[str] = ""
    dim: ClassVar[int] = 1
    component_names: ClassVar[tuple] = ()
    units: ClassVar[tuple] = ()

    t: np.ndarray
    model: ObservationModel
    stations: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def _check_common(self):
        set_ = object.__setattr__
        t = frozen_array("t", self.t, (-1,))
        if t.size > 1 and not np.all(np.diff(t) >= 0):
            k = int(np.argmax(np.diff(t) < 0)) + 1
            raise ValueError(f"{self.kind}: `t` must not decrease (sample {k} is earlier than "
                             "the one before)")
        set_(self, "t", t)
        if not isinstance(self.model, ObservationModel):
            raise TypeError(f"`model` must be an ObservationModel, got {self.model!r}")
        if self.model.observables != (self.kind,):
            set_(self, "model", self.model.with_observables((self.kind,)))
        if self.model.epoch is None:
            raise ValueError(f"{self.kind}: the model needs an `epoch` (TDB): measurement "
                             "times are UTC instants")
        if not isinstance(self.meta, dict):
            raise TypeError(f"`meta` must be a dict, got {type(self.meta).__name__}")
        set_(self, "meta", copy.deepcopy(self.meta))
        set_(self, "stations", dict(self.stations))
        return t.shape[0]

    @staticmethod
    def _positive(name, value, n, *, allow_zero=True):
        a = frozen_array(name, np.broadcast_to(np.asarray(value, dtype=float), (n,)), (n,))
        bad = ~(a >= 0) if allow_zero else ~(a > 0)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise ValueError(f"`{name}` must be {'>= 0' if allow_zero else '> 0'}; sample {k} "
                             f"is {float(a[k])!r}")
        return a

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def values(self) -> np.ndarray:
        """(n, dim) measured values in SI units."""
        raise NotImplementedError

    @property
    def sigma(self) -> np.ndarray:
        """(n, dim) 1-sigmas in SI units (0: noise-free)."""
        raise NotImplementedError

    @property
    def is_noise_free(self) -> bool:
        return not np.any(self.sigma)

    def row(self, k: int) -> str:
        """How messages name sample ``k``: its file row when read from a file, else its index."""
        rows = self.meta.get("rows")
        where = self.meta.get("source")
        if rows is not None:
            return f"{where or 'file'} row {rows[k]}"
        return f"{self.kind} sample {k}"

    def residuals(self, predicted) -> np.ndarray:
        """``observed - predicted`` (n, dim) in the coordinates the sigmas refer to."""
        return self.values - predicted

    def whitener(self, floor=None):
        """The :class:`~flybyinv.observe.whitening.BlockWhitener` of these values' covariance;
        ``floor`` (dim,) keeps noise-free data finite (default 1e-15 of each value's scale)."""
        from ..whitening import BlockWhitener

        s = np.asarray(self.sigma, dtype=float)
        if floor is None:
            floor = 1e-15 * np.maximum(np.abs(self.values).max(axis=0), 1e-300)
        return BlockWhitener.diagonal(np.maximum(s, floor))

    def take(self, index):
        """The samples ``index`` (mask, indices or slice) with the instrument fields cut alike."""
        out = {}
        n = len(self)
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.shape[:1] == (n,):
                out[f.name] = value[index]
        meta = copy.deepcopy(self.meta)
        if meta.get("rows") is not None:
            meta["rows"] = list(np.asarray(meta["rows"])[index])
        return replace(self, **out, meta=meta)

    def window(self, t_start: float, t_end: float):
        """The samples with ``t_start <= t <= t_end`` (s)."""
        return self.take((self.t >= t_start) & (self.t <= t_end))

    def with_values(self, values, sigma=None):
        """A copy holding other values (n, dim) (and 1-sigmas): noisy draws, simulations."""
        raise NotImplementedError

    def geometry_parts(self) -> tuple:
        """What else a model precomputes from (beyond times, stations and instruments): e.g. the
        shape of the photometry model. Part of the key of the models' cache."""
        return ()

    def __repr__(self) -> str:
        span = f"{self.t[0]:.6g}..{self.t[-1]:.6g} s" if len(self) else "empty"
        return f"<{type(self).__name__}: {len(self)} samples, t {span}>"


class MeasurementModel:
    """Base of the per-kind models (module docstring): built once for a value's sample times
    and stations (it precomputes the station ephemerides), then evaluated at trial states."""

    kind: ClassVar[str] = ""
    needs_attitude: ClassVar[bool] = False

    def __init__(self, measurements: Measurements):
        self.measurements = measurements
        self.gm = measurements.model.gm

    def predict(self, state: ReferenceState) -> np.ndarray:
        raise NotImplementedError

    def partials(self, state: ReferenceState) -> dict:
        raise NotImplementedError

    def check_visible(self, state: ReferenceState) -> None:
        """Raise :class:`~flybyinv.errors.ObservationFileError` naming the first sample whose
        station is below the horizon (elevation < 0) at its time."""


MODELS: dict = {}
"""kind -> MeasurementModel subclass (filled by the kind modules)."""


def register_model(cls):
    """Class decorator: add a model to :data:`MODELS` under its ``kind``."""
    MODELS[cls.kind] = cls
    return cls


_MODEL_CACHE: dict = {}
_CACHE_SIZE = 16


def _geometry_key(m: Measurements):
    """What a model precomputes from: kind, run, times and instruments (not the values)."""
    parts = [m.kind, m.model.epoch, m.model.gm, m.t.tobytes()]
    for name in ("transmitter", "receiver", "station", "frequency", "place"):
        value = getattr(m, name, None)
        parts.append(value.tobytes() if isinstance(value, np.ndarray) else value)
    parts.append(tuple(sorted((k, repr(v)) for k, v in m.stations.items())))
    parts.extend(m.geometry_parts())
    return tuple(parts)


def measurement_model(measurements: Measurements) -> MeasurementModel:
    """The model of ``measurements``' kind (:data:`MODELS`). Models of values with the same
    times and instruments share their precomputed station ephemerides (a cache of the last
    16): repeated fits of noisy draws do not rebuild them."""
    if measurements.kind not in MODELS:
        raise TypeError(f"no measurement model for kind {measurements.kind!r}; known: "
                        f"{sorted(MODELS)}")
    key = _geometry_key(measurements)
    cached = _MODEL_CACHE.get(key)
    if cached is None:
        cached = MODELS[measurements.kind](measurements)
        if len(_MODEL_CACHE) >= _CACHE_SIZE:
            _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
        _MODEL_CACHE[key] = cached
    model = copy.copy(cached)
    model.measurements = measurements
    model._cache = None
    return model


def elevation_check(meas: Measurements, k_bad: np.ndarray, elev: np.ndarray, code, when: str):
    """Raise the one-line below-horizon error for the first flagged sample."""
    if not np.any(k_bad):
        return
    k = int(np.argmax(k_bad))
    st = meas.stations[str(code[k])]
    raise ObservationFileError(
        f"{meas.row(k)}: station {code[k]} ({st.name}) is below the horizon at the {when} time "
        f"(elevation {elev[k]:.2f} deg) — wrong station, time or orbit")


def arcsec(x):
    """arcsec -> rad."""
    return np.asarray(x, dtype=float) * (math.pi / 648000.0)


def join(values):
    """One value from several of the same kind and run (e.g. the monostatic and bistatic
    delays): arrays concatenated in time order, station tables united.

    Raises
    ------
    ObservationFileError
        Values of different kinds or of different runs (epoch, GM, frame).
    """
    values = list(values)
    first = values[0]
    for v in values[1:]:
        if type(v) is not type(first):
            raise ObservationFileError(f"cannot join {v.kind} with {first.kind}")
        for key in ("epoch", "gm", "frame", "time_scale"):
            if getattr(v.model, key) != getattr(first.model, key):
                raise ObservationFileError(f"cannot join {first.kind} values of different runs:"
                                           f" `{key}` {getattr(v.model, key)!r} vs "
                                           f"{getattr(first.model, key)!r}")
    if len(values) == 1:
        return first
    t = np.concatenate([v.t for v in values])
    order = np.argsort(t, kind="stable")
    out = {}
    for f in fields(first):
        a = getattr(first, f.name)
        if isinstance(a, np.ndarray) and a.shape[:1] == (len(first),):
            out[f.name] = np.concatenate([getattr(v, f.name) for v in values])[order]
    stations = {}
    for v in values:
        stations.update(v.stations)
    meta = copy.deepcopy(first.meta)
    rows = [v.meta.get("rows") for v in values]
    meta["rows"] = None if any(r is None for r in rows) else list(
        np.concatenate(rows)[order])
    if meta["rows"] is None:
        meta.pop("rows")
    att = [v.meta.get("attitude_samples") for v in values]
    if all(a is not None for a in att):
        meta["attitude_samples"] = list(np.concatenate(att)[order])
    meta["track"] = "+".join(str(v.meta.get("track", "")) for v in values)
    return replace(first, **out, stations=stations, meta=meta)
