"""How the observations were made: the one typed record every later stage reads.

An :class:`ObservationModel` travels as a field of :class:`~flybyinv.observe.Observations` (and
in the header of every observation file, key ``observation_model``, schema below). It says

* which observables were measured (``observables``; the others are *absent* from the data, not
  recorded with sigma 0 — an estimator that needs one says so, :meth:`ObservationModel.require`);
* the noise law that generated them (``noise``: a :class:`~flybyinv.observe.NoiseModel` or a
  line-of-sight :class:`~flybyinv.observe.TrackNoise`; the per-sample covariance itself is in
  the data's ``sigma_*`` / ``corr_*`` arrays, whitened in one place,
  :mod:`flybyinv.observe.whitening`);
* the force model of the truth (``perturbations``: a :class:`~flybyinv.dynamics.Perturbations`
  or None for the point-mass Earth) and Earth's ``gm`` (m^3/s^2) of that system;
* the time base: ``epoch`` (ISO string of ``t = 0``) in ``time_scale`` (TDB), and the inertial
  ``frame``.

This module is the only place that turns a record (a dict from a file or a campaign truth) back
into a force model or a noise law (``tests/test_architecture.py`` enforces it).

Measurements as instruments make them (issue 17, :mod:`flybyinv.observe.measurements`) are
kinds of their own: ``radar_delay`` (round-trip delay, s), ``radar_doppler`` (Doppler shift, Hz
at the transmit frequency), ``optical_astrometry`` (topocentric RA/Dec, ICRF), ``photometry``
(disc-integrated magnitudes, Lommel–Seeliger + Lambert) and ``landmark_imaging`` (pixel
coordinates of surface landmarks in a spacecraft camera); each value carries a model whose
``observables`` name its kind and whose ``noise`` is an
:class:`~flybyinv.observe.noise.InstrumentNoise` (µs, Hz, arcsec, mag, px).

File schema (``observation_model``, version 2; version 1 files, which knew only the four state
kinds, read unchanged)::

    schema: 2
    observables: [position, velocity, attitude, angular_velocity]   # those measured, or any of
                 # [radar_delay, radar_doppler, optical_astrometry, photometry, landmark_imaging]
    noise: {kind: relative | absolute | line-of-sight | instrument | mixed, ...}
                                    # NoiseModel: + angular_velocity_law (absent: per-component)
    gm: 3.986004418e+14                                             # m^3/s^2
    perturbations: null | Perturbations.to_meta()                   # terms, epoch_tdb, degree, ...
    epoch: '2029-04-13T13:30:00.000' | null                         # t = 0
    time_scale: TDB
    frame: EME2000 ... | 'N: geocentric inertial, X toward ...'
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .. import GM_EARTH
from ..dynamics.perturbations import Perturbations
from ..errors import EstimationError, ObservationFileError
from .noise import InstrumentNoise, MixedNoise, NoiseModel, TrackNoise
from .noise_spec import noise_from_record

OBSERVABLES = ("position", "velocity", "attitude", "angular_velocity")
"""The observable kinds of the state observations, in file order."""
MEASUREMENT_KINDS = ("radar_delay", "radar_doppler", "optical_astrometry", "photometry",
                     "landmark_imaging")
"""The kinds of measurements as instruments make them (:mod:`flybyinv.observe.measurements`)."""
ALL_KINDS = OBSERVABLES + MEASUREMENT_KINDS
FIELDS = {"position": ("r_o", "sigma_r"), "velocity": ("v_o", "sigma_v"),
          "attitude": ("q", "sigma_att"), "angular_velocity": ("omega", "sigma_omega")}
"""Observable kind -> (value field, 1-sigma field) of :class:`~flybyinv.observe.Observations`."""
SCHEMA = 2
READABLE_SCHEMAS = (1, 2)
FRAME_EME2000 = ("EME2000: geocentric, non-rotating, axes of the ICRF equator and equinox "
                 "(J2000)")
FRAME_PAPER = "N: geocentric inertial, X toward initial position, Z along initial orbit normal"
TIME_SCALES = ("TDB",)


def _kinds(observables) -> tuple:
    kinds = tuple(observables)
    bad = [k for k in kinds if k not in ALL_KINDS]
    if bad or not kinds or len(set(kinds)) != len(kinds):
        raise ValueError(f"`observables` must be a non-empty subset of {ALL_KINDS} without "
                         f"repeats, got {list(kinds)}")
    return tuple(k for k in ALL_KINDS if k in kinds)


@dataclass(frozen=True)
class ObservationModel:
    """How a set of observations was made (module docstring).

    Parameters
    ----------
    observables : tuple of str
        The kinds measured (subset of :data:`OBSERVABLES` and :data:`MEASUREMENT_KINDS`, stored
        in that order).
    noise : NoiseModel, TrackNoise, InstrumentNoise or MixedNoise
        The noise law that generated the data (default none: noise-free).
    gm : float
        Earth's GM (m^3/s^2) of the truth and of the inversion by default.
    perturbations : Perturbations or None
        The truth's force model beyond the point-mass Earth (None: Kepler orbit, Earth's
        torque only).
    epoch : str or None
        ISO time of ``t = 0`` in ``time_scale``; None for the paper's epoch-free scenarios.
    time_scale : str
        ``"TDB"``.
    frame : str
        Description of the inertial frame N.
    """

    observables: tuple = OBSERVABLES
    noise: NoiseModel | TrackNoise | InstrumentNoise | MixedNoise = field(
        default_factory=NoiseModel.none)
    gm: float = GM_EARTH
    perturbations: Perturbations | None = None
    epoch: str | None = None
    time_scale: str = "TDB"
    frame: str = FRAME_PAPER

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "observables", _kinds(self.observables))
        if not isinstance(self.noise, (NoiseModel, TrackNoise, InstrumentNoise, MixedNoise)):
            raise TypeError(f"`noise` must be a NoiseModel, TrackNoise, InstrumentNoise or "
                            f"MixedNoise, got {self.noise!r}")
        gm = float(self.gm)
        if not (math.isfinite(gm) and gm > 0):
            raise ValueError(f"`gm` must be finite and > 0 (m^3/s^2), got {self.gm!r}")
        set_(self, "gm", gm)
        p = self.perturbations
        if p is not None and not isinstance(p, Perturbations):
            raise TypeError(f"`perturbations` must be Perturbations(...) or None, got {p!r}")
        if p is not None and not p.names:
            set_(self, "perturbations", None)
        if self.time_scale not in TIME_SCALES:
            raise ValueError(f"`time_scale` must be one of {TIME_SCALES}, got "
                             f"{self.time_scale!r}")
        if self.epoch is not None:  # one spelling: ISO with milliseconds, TDB
            from ..dynamics.ephemeris import iso_tdb, tdb_epoch
            set_(self, "epoch", iso_tdb(tdb_epoch(self.epoch)))
        if not isinstance(self.frame, str) or not self.frame:
            raise ValueError(f"`frame` must be a non-empty description, got {self.frame!r}")

    # -- queries ---------------------------------------------------------------------------
    def observes(self, kind: str) -> bool:
        return kind in self.observables

    @property
    def force_model(self) -> str:
        """Short name of the force model: ``"kepler"`` or the terms joined by ``+``."""
        return "kepler" if self.perturbations is None else "+".join(self.perturbations.names)

    def require(self, kinds, who: str) -> None:
        """Raise :class:`~flybyinv.errors.EstimationError` naming the kinds ``who`` needs and
        these observations do not record."""
        missing = [k for k in kinds if k not in self.observables]
        if missing:
            raise EstimationError(
                f"{who} needs {', '.join(missing)}, which these observations do not record "
                f"(they hold {', '.join(self.observables)}); give the files of the other "
                "tracks too (flybyinv invert takes several), or choose an estimator that "
                "uses only what is observed")

    def same_force_model(self, perturbations) -> bool:
        """True when ``perturbations`` (Perturbations or None) is the data's force model."""
        mine = None if self.perturbations is None else self.perturbations.to_meta()
        other = None if perturbations is None or not perturbations.names \
            else perturbations.to_meta()
        return mine == other

    def with_observables(self, observables) -> ObservationModel:
        return replace(self, observables=_kinds(observables))

    # -- records ---------------------------------------------------------------------------
    def to_meta(self) -> dict:
        """The file record (schema in the module docstring), JSON/YAML-ready."""
        return {"schema": SCHEMA, "observables": list(self.observables),
                "noise": self.noise.to_dict(), "gm": self.gm,
                "perturbations": None if self.perturbations is None
                else self.perturbations.to_meta(),
                "epoch": self.epoch, "time_scale": self.time_scale, "frame": self.frame}

    @classmethod
    def from_meta(cls, record, *, where: str = "observation_model") -> ObservationModel:
        """Inverse of :meth:`to_meta`; an error names the field of ``where``.

        Raises
        ------
        ObservationFileError
            Not a dict, wrong schema, unknown or malformed fields.
        """
        if not isinstance(record, dict):
            raise ObservationFileError(f"`{where}` must be a table, got {record!r}")
        known = {"schema", "observables", "noise", "gm", "perturbations", "epoch",
                 "time_scale", "frame"}
        unknown = sorted(set(record) - known)
        if unknown:
            raise ObservationFileError(f"`{where}` has unknown field(s) {unknown}; known: "
                                       f"{sorted(known)}")
        if record.get("schema", SCHEMA) not in READABLE_SCHEMAS:
            raise ObservationFileError(f"`{where}.schema` is {record.get('schema')!r}; this "
                                       f"flybyinv reads schemas {list(READABLE_SCHEMAS)}")
        if record.get("schema", SCHEMA) == 1 and set(record.get("observables", ())) - set(
                OBSERVABLES):
            raise ObservationFileError(f"`{where}`: schema 1 knows only the kinds {OBSERVABLES}")
        try:
            noise = noise_from_record(record.get("noise") or NoiseModel.none().to_dict())
        except ValueError as exc:
            raise ObservationFileError(f"`{where}.noise`: {exc}") from None
        try:
            pert = Perturbations.from_meta(record.get("perturbations"))
        except (TypeError, ValueError) as exc:
            raise ObservationFileError(f"`{where}.perturbations`: {exc}") from None
        try:
            return cls(observables=tuple(record.get("observables", OBSERVABLES)), noise=noise,
                       gm=record.get("gm", GM_EARTH), perturbations=pert,
                       epoch=record.get("epoch"), time_scale=record.get("time_scale", "TDB"),
                       frame=record.get("frame", FRAME_PAPER))
        except (TypeError, ValueError) as exc:
            raise ObservationFileError(f"`{where}`: {exc}") from None

    @classmethod
    def from_trajectory_meta(cls, meta: dict, *, noise=None, observables=OBSERVABLES,
                             gm=None) -> ObservationModel:
        """The model of observations sampled from a trajectory whose ``meta`` is that of
        :func:`flybyinv.dynamics.propagate` (``gm``, ``perturbations``, ``epoch_tdb``, ``frame``);
        missing keys give the paper's defaults (Earth's GM, Kepler, no epoch, frame N)."""
        pert = Perturbations.from_meta(meta.get("perturbations"))
        epoch = meta.get("epoch_tdb") or meta.get("epoch")
        frame = meta.get("frame")
        if not frame:
            frame = FRAME_EME2000 if epoch is not None else FRAME_PAPER
        return cls(observables=observables, noise=NoiseModel.none() if noise is None else noise,
                   gm=float(meta.get("gm", GM_EARTH) if gm is None else gm), perturbations=pert,
                   epoch=epoch, frame=frame)

    @classmethod
    def from_legacy_meta(cls, meta: dict) -> ObservationModel:
        """The model of a file written before the record existed (its loose ``noise``,
        ``gm``, ``perturbations``, ``epoch_tdb``/``epoch``, ``frame`` and ``observables``)."""
        noise = meta.get("noise")
        try:
            noise = NoiseModel.none() if noise is None else noise_from_record(noise)
        except ValueError as exc:
            raise ObservationFileError(f"`noise` metadata: {exc}") from None
        try:
            return cls.from_trajectory_meta(meta, noise=noise,
                                            observables=tuple(meta.get("observables")
                                                              or OBSERVABLES))
        except (TypeError, ValueError) as exc:
            raise ObservationFileError(f"legacy observation metadata: {exc}") from None

    def __repr__(self) -> str:
        noise = "none" if self.noise.is_none else self.noise.to_dict()["kind"]
        return (f"ObservationModel(observables={list(self.observables)}, noise={noise}, "
                f"gm={self.gm:.10g}, force_model={self.force_model!r}, "
                f"epoch={self.epoch!r} {self.time_scale})")
