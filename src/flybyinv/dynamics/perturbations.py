"""Perturbations beyond the point-mass Earth as named, switchable terms (docs/design.md §7).

``Perturbations(earth_j2=True, moon=True, sun=True, epoch="2029-04-13T13:30:00")`` is handed to
:func:`~flybyinv.dynamics.propagate`; its :meth:`~Perturbations.to_meta` goes into the trajectory
metadata so every later stage knows which force model made the data.

What is modelled (kernels in :mod:`flybyinv.core.dynamics.perturb`):

* ``earth_j2`` — Earth's J2 = 1.0826e-3 (R_E = 6 378 136.3 m) on the orbit and the J2 x
  degree-2 torque. Earth's pole is the Celestial Intermediate Pole of date at the epoch
  (IAU 2006/2000A precession-nutation through ``erfa.pnm06a``), fixed over the arc: it moves by
  0.14" per day, a 7e-7 rad error in the J2 direction. Without an epoch: the ICRF z axis (0.4 deg
  from the 2029 pole, ~5 m over the pass). Neglected: J3.. and tesserals (J3/J2 (R_E/r) < 4e-4
  at perigee), J2 on the body's degree >= 3 moments.
* ``moon``, ``sun`` — third-body accelerations with the indirect term (geocentric frame) from
  DE421 and their tidal torques and forces on the body's mass moments to ``degree`` (2..4).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..core.dynamics.perturb import (
    N_PP,
    PP_GM,
    PP_INDIRECT,
    PP_J2,
    PP_J2_ON,
    PP_N_THIRD,
    PP_NSEG,
    PP_POLE,
    PP_RE,
    PP_SEG,
    PP_T0,
    no_perturbations,
)
from ..errors import EphemerisError
from .ephemeris import DE421, SECONDS_PER_DAY, chebyshev_table, iso_tdb, tdb_epoch

EARTH_J2 = 1.0826e-3
"""Earth's unnormalised J2 (EGM2008 1.08263e-3 to the digits the issue uses)."""
EARTH_EQUATORIAL_RADIUS = 6378136.3
"""Reference radius of Earth's J2 (m)."""
TERMS = ("earth_j2", "moon", "sun")


@functools.lru_cache(maxsize=64)
def _celestial_pole(jd1: float, jd2: float) -> tuple:
    """CIP unit vector in GCRS at TDB ``jd1 + jd2``: row 3 of the IAU 2006/2000A NPB matrix.
    TDB is read as TT (they differ by < 2 ms; the pole moves 1e-8 rad in that time), which also
    avoids astropy's UT1 look-up (no IERS download at run time)."""
    import erfa
    return tuple(erfa.pnm06a(jd1, jd2)[2])


@dataclass(frozen=True)
class Perturbations:
    """Which perturbing terms act, and the constants they use.

    Parameters
    ----------
    earth_j2, moon, sun : bool
        Switch each term on.
    epoch : str or astropy.time.Time, optional
        TDB time of ``t = 0`` (ISO string read as TDB). Required for ``moon``/``sun``.
    indirect : bool
        Include the indirect (Earth-acceleration) term of the third bodies; ``False`` is a
        perturber whose force acts on the body only (with :class:`StaticEphemeris`: fixed in N).
    degree : int
        Highest body moment degree in the Moon's torque and force (2..4); the Sun's is at most 2
        (:meth:`third_body_degree`).
    j2, earth_radius : float
        Earth's J2 and its reference radius (m).
    pole : sequence of 3 floats, optional
        Earth's rotation axis in N; default from the epoch (see module notes).
    ephemeris : object, optional
        Source of Moon/Sun positions (``geocentric(name, jd1, jd2)``, ``gm(name)``); DE421.
    """

    earth_j2: bool = False
    moon: bool = False
    sun: bool = False
    epoch: object = None
    indirect: bool = True
    degree: int = 4
    j2: float = EARTH_J2
    earth_radius: float = EARTH_EQUATORIAL_RADIUS
    pole: tuple | None = None
    ephemeris: object = None

    def __post_init__(self):
        for k in TERMS + ("indirect",):
            if not isinstance(getattr(self, k), (bool, np.bool_)):
                raise TypeError(f"`{k}` must be True or False, got {getattr(self, k)!r}")
        if not isinstance(self.degree, (int, np.integer)) or not 2 <= self.degree <= 4:
            raise ValueError(f"`degree` must be an integer in 2..4, got {self.degree!r}")
        if self.epoch is not None:
            object.__setattr__(self, "epoch", tdb_epoch(self.epoch))
        elif self.moon or self.sun:
            raise EphemerisError("the moon and sun perturbations need an `epoch` (TDB) to place "
                                 "the third bodies")
        if not (math.isfinite(self.j2) and math.isfinite(self.earth_radius)
                and self.earth_radius > 0):
            raise ValueError("`j2` and `earth_radius` must be finite, `earth_radius` > 0")
        if self.pole is not None:
            p = np.asarray(self.pole, dtype=float)
            if p.shape != (3,) or not np.all(np.isfinite(p)) or np.linalg.norm(p) == 0:
                raise ValueError(f"`pole` must be a non-zero 3-vector, got {self.pole!r}")
            object.__setattr__(self, "pole", tuple(p / np.linalg.norm(p)))
        if self.ephemeris is None:
            object.__setattr__(self, "ephemeris", DE421)

    @classmethod
    def from_names(cls, names, epoch=None, **kw) -> Perturbations:
        """From a list of term names (``["earth_j2", "moon", "sun"]``) as in a scenario."""
        bad = [n for n in names if n not in TERMS]
        if bad:
            raise ValueError(f"unknown perturbation {bad[0]!r}; allowed: {list(TERMS)}")
        return cls(**{n: True for n in names}, epoch=epoch, **kw)

    @property
    def names(self) -> tuple[str, ...]:
        """The terms switched on, in the order of :data:`TERMS`."""
        return tuple(n for n in TERMS if getattr(self, n))

    def third_body_degree(self, body: str) -> int:
        """Body moment degree in ``body``'s torque: ``degree`` for the Moon, at most 2 for the
        Sun (its degree-3 term is ``|d|/|r|`` ~ 2e-9 of its quadrupole torque, itself 5.5e-6 of
        Earth's at perigee)."""
        return int(self.degree) if body == "moon" else min(int(self.degree), 2)

    @property
    def third_bodies(self) -> tuple[str, ...]:
        return tuple(n for n in ("moon", "sun") if getattr(self, n))

    def earth_pole(self) -> np.ndarray:
        """Earth's rotation axis in N (unit vector) used for J2."""
        if self.pole is not None:
            return np.array(self.pole)
        if self.epoch is None:
            return np.array([0.0, 0.0, 1.0])
        return np.array(_celestial_pole(float(self.epoch.jd1), float(self.epoch.jd2)))

    def to_meta(self) -> dict:
        """JSON-ready record of the force model (trajectory and estimate metadata)."""
        return {"terms": list(self.names), "epoch_tdb": None if self.epoch is None
                else iso_tdb(self.epoch), "indirect": self.indirect, "degree": int(self.degree),
                "j2": self.j2 if self.earth_j2 else None,
                "earth_radius_m": self.earth_radius if self.earth_j2 else None,
                "earth_pole": self.earth_pole().tolist() if self.earth_j2 else None,
                "ephemeris": getattr(self.ephemeris, "name", "custom") if self.third_bodies
                else None,
                "gm_third_bodies": {b: self.ephemeris.gm(b) for b in self.third_bodies},
                "degree_third_bodies": {b: self.third_body_degree(b) for b in self.third_bodies}}

    @classmethod
    def from_meta(cls, record) -> Perturbations | None:
        """Inverse of :meth:`to_meta`: the force model a file or an estimate recorded, or None
        for the point-mass Earth (no term). Only :mod:`flybyinv.observe.model` reads records
        (the observation model is the one place a force model travels between stages).

        Raises
        ------
        ValueError
            A record that is not a ``to_meta()`` dict, names an unknown term, or uses an
            ephemeris other than DE421 (it cannot be rebuilt from a record).
        """
        if record is None:
            return None
        if not isinstance(record, dict) or "terms" not in record:
            raise ValueError(f"a force-model record must be Perturbations.to_meta() (a dict with "
                             f"`terms`), got {record!r}")
        if not record["terms"]:
            return None
        if set(record["terms"]) & {"moon", "sun"} and record.get("ephemeris") not in (None,
                                                                                       DE421.name):
            raise ValueError(f"the force model uses the ephemeris {record.get('ephemeris')!r}, "
                             "which cannot be rebuilt from a record: pass Perturbations(...)")
        extra = {}
        if record.get("j2") is not None:
            extra["j2"] = float(record["j2"])
        if record.get("earth_radius_m"):
            extra["earth_radius"] = float(record["earth_radius_m"])
        return cls.from_names(list(record["terms"]), epoch=record.get("epoch_tdb"),
                              indirect=bool(record.get("indirect", True)),
                              degree=int(record.get("degree", 4)),
                              pole=None if record.get("earth_pole") is None
                              else tuple(record["earth_pole"]), **extra)

    def arrays(self, t_lo: float, t_hi: float, gm: float, *, time_sign: float = 1.0):
        """The kernels' ``(pp, cheb)`` for kernel times ``[t_lo, t_hi]`` (s); the ephemeris is
        read at ``epoch + time_sign * t`` (``-1``: time-reversed integration)."""
        pp, cheb = no_perturbations()
        if not self.names:
            return pp, cheb
        bodies = self.third_bodies
        pp = np.zeros(N_PP + 2 * len(bodies))
        pp[PP_SEG] = 1.0
        if self.earth_j2:
            pp[PP_J2_ON] = 1.0
            pp[PP_GM], pp[PP_J2], pp[PP_RE] = gm, self.j2, self.earth_radius
            pp[PP_POLE:PP_POLE + 3] = self.earth_pole()
        if bodies:
            margin = 60.0
            t0, seg, cheb = chebyshev_table(self.ephemeris, bodies, self.epoch, t_lo - margin,
                                            t_hi + margin, time_sign=time_sign)
            pp[PP_N_THIRD], pp[PP_INDIRECT] = len(bodies), float(self.indirect)
            pp[PP_T0], pp[PP_SEG], pp[PP_NSEG] = t0, seg, cheb.shape[1]
            for k, b in enumerate(bodies):
                pp[N_PP + 2 * k] = self.ephemeris.gm(b)
                pp[N_PP + 2 * k + 1] = self.third_body_degree(b)
        return pp, cheb


def third_body_positions(pert: Perturbations, t: np.ndarray) -> dict:
    """Geocentric positions (n, 3) m of the active third bodies at ``t`` s past the epoch."""
    t = np.asarray(t, dtype=float)
    return {b: pert.ephemeris.geocentric(b, pert.epoch.jd1, pert.epoch.jd2 + t / SECONDS_PER_DAY)
            for b in pert.third_bodies}
