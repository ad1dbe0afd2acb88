"""Optical astrometry: topocentric RA/Dec (ICRF) of the reference point (issue 17, item 3).

Value :class:`OpticalAstrometry`: per sample the observatory's MPC code (``station``; built-in
sites in :mod:`.observatories`, or the user's in ``stations``), right ascension ``ra`` and
declination ``dec`` (rad), 1-sigmas ``sigma_ra`` (of ``RA cos(Dec)``, as ADES ``rmsRA``) and
``sigma_dec`` (rad), their correlation ``corr`` (ADES ``rmsCorr``) and the *night* label that
groups the positions sharing a common error of 1-sigma ``sigma_night`` (rad, per coordinate;
:class:`~flybyinv.observe.noise.InstrumentNoise` ``night_arcsec``): the covariance of one
observatory's night is ``blockdiag(C_k) + (1 1^T) ⊗ sigma_night^2 I`` (whitened by
:class:`~flybyinv.observe.whitening.BlockWhitener`). Times are the UTC mid-exposure times.

Model (Eqs. LT1, LT5 of :mod:`.lighttime`): the light-time solution in the barycentric frame,
with Earth's barycentric motion from DE421 and the observer from astropy (GCRS, offline IERS)::

    rho = r_b(t - tau) + [x_E(t - tau) - x_E(t)] - R_obs(t),      c tau = |rho|
    u = rho / |rho|                                                 "astrometric" place
    u' = aberrate(u, (v_E(t) + V_obs(t)) / c)                       "apparent" place

``place="astrometric"`` (default) is what the MPC and ADES report: positions measured against
catalogue stars (ICRF, barycentric directions) carry the light time but not the aberration,
which the stars share. ``place="apparent"`` adds the stellar aberration of the observer's
barycentric velocity (annual ~20", diurnal <= 0.32"): the direction in the observer's rest frame,
astropy's topocentric apparent place. Both are checked against astropy in
``tests/observe/test_measurements_optical.py`` (<= 1 mas).

Left out: gravitational light deflection (the Sun's, for a source 0.0003 AU away, < 1e-6 mas;
astropy's frames apply the deflection of a source at infinity, <= 4 mas at 90 deg from the
Sun, which the test accounts for); the GCRS/BCRS relativistic scale of the geocentric vector
(<= beta^2/2 = 5e-9 rad, <= 1 mas); atmospheric refraction (reduced out against the field
stars; differential colour refraction ~10 mas); the difference between the reference point and
the photocentre (phase-angle offset of an irregular body, ~0.1 × size/distance: ~0.2 mas at
38 000 km for a 340 m body — a per-night systematic the night error can absorb).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ..._values import frozen_array
from ..stations import StationEphemeris
from . import lighttime as LT
from .base import (
    MeasurementModel,
    Measurements,
    ReferenceState,
    elevation_check,
    epoch_time,
    frozen_strings,
    register_model,
    session_groups,
)
from .observatories import resolve_stations

PLACES = ("astrometric", "apparent")


@dataclass(frozen=True, kw_only=True)
class OpticalAstrometry(Measurements):
    """Topocentric RA/Dec (module docstring). ``ra``, ``dec``, ``sigma_ra``, ``sigma_dec``
    (n,) rad; ``corr`` (n,) in (-1, 1); ``night`` (n,) int labels (-1: no common error);
    ``sigma_night`` (rad); ``place`` in :data:`PLACES`."""

    kind: ClassVar[str] = "optical_astrometry"
    dim: ClassVar[int] = 2
    component_names: ClassVar[tuple] = ("ra_cos_dec", "dec")
    units: ClassVar[tuple] = ("rad", "rad")

    station: np.ndarray
    ra: np.ndarray
    dec: np.ndarray
    sigma_ra: np.ndarray | float = 0.0
    sigma_dec: np.ndarray | float = 0.0
    corr: np.ndarray | float = 0.0
    night: np.ndarray | int = -1
    sigma_night: float = 0.0
    place: str = "astrometric"

    def __post_init__(self):
        n = self._check_common()
        set_ = object.__setattr__
        set_(self, "station", frozen_strings("station", self.station, n))
        set_(self, "ra", np.mod(frozen_array("ra", self.ra, (n,)), 2 * np.pi))
        self.ra.setflags(write=False)
        dec = frozen_array("dec", self.dec, (n,))
        if np.any(np.abs(dec) > np.pi / 2):
            k = int(np.argmax(np.abs(dec) > np.pi / 2))
            raise ValueError(f"`dec` of sample {k} is outside [-90, 90] deg")
        set_(self, "dec", dec)
        set_(self, "sigma_ra", self._positive("sigma_ra", self.sigma_ra, n))
        set_(self, "sigma_dec", self._positive("sigma_dec", self.sigma_dec, n))
        corr = frozen_array("corr", np.broadcast_to(np.asarray(self.corr, float), (n,)), (n,))
        if np.any(np.abs(corr) >= 1):
            raise ValueError("`corr` must lie in (-1, 1)")
        set_(self, "corr", corr)
        night = np.broadcast_to(np.asarray(self.night), (n,)).astype(int).copy()
        night.setflags(write=False)
        set_(self, "night", night)
        if not (np.isfinite(self.sigma_night) and self.sigma_night >= 0):
            raise ValueError(f"`sigma_night` must be >= 0 rad, got {self.sigma_night!r}")
        set_(self, "sigma_night", float(self.sigma_night))
        if self.place not in PLACES:
            raise ValueError(f"`place` must be one of {PLACES}, got {self.place!r}")
        set_(self, "stations", resolve_stations(self.station, self.stations, where=self.kind))

    @property
    def values(self):
        return np.stack([self.ra, self.dec], axis=1)

    @property
    def sigma(self):
        return np.stack([self.sigma_ra, self.sigma_dec], axis=1)

    @property
    def is_noise_free(self) -> bool:
        return not (np.any(self.sigma) or self.sigma_night)

    def residuals(self, predicted):
        """``((ra - ra_p) cos(dec), dec - dec_p)`` (n, 2) rad, the RA difference wrapped to
        (-pi, pi]."""
        d_ra = np.angle(np.exp(1j * (self.ra - predicted[:, 0])))
        return np.stack([d_ra * np.cos(self.dec), self.dec - predicted[:, 1]], axis=1)

    def groups(self) -> np.ndarray:
        """(n,) integer group of the night's common error: one per (station, night); -1 none."""
        return session_groups(self.station, self.night)

    def whitener(self, floor=None):
        from ..whitening import BlockWhitener

        floor = 1e-15 if floor is None else floor
        sa = np.maximum(self.sigma_ra, floor)
        sd = np.maximum(self.sigma_dec, floor)
        C = np.zeros((len(self), 2, 2))
        C[:, 0, 0], C[:, 1, 1] = sa ** 2, sd ** 2
        C[:, 0, 1] = C[:, 1, 0] = self.corr * sa * sd
        return BlockWhitener.from_covariances(C, self.groups(),
                                              self.sigma_night ** 2 * np.eye(2))

    def with_values(self, values, sigma=None):
        values = np.asarray(values)
        kw = {} if sigma is None else {"sigma_ra": sigma[:, 0], "sigma_dec": sigma[:, 1]}
        return replace(self, ra=values[:, 0], dec=values[:, 1], **kw)


def night_labels(t, station_longitude_deg, epoch) -> np.ndarray:
    """Integer local night of each time: the local mean-solar date starting at local noon
    (``floor(MJD_UTC + longitude/360 - 0.5)``), so one night's positions share a label."""
    import astropy.units as u

    from ..stations import offline_iers

    with offline_iers():
        mjd = (epoch + np.asarray(t, dtype=float) * u.s).utc.mjd
    return np.floor(mjd + np.asarray(station_longitude_deg) / 360.0 - 0.5).astype(int)


@register_model
class OpticalAstrometryModel(MeasurementModel):
    """``predict``: (n, 2) RA, Dec (rad) of the astrometric or apparent place; ``partials``:
    d(RA cos Dec, Dec)/d(r, v) at the sample (module docstring)."""

    kind = "optical_astrometry"

    def __init__(self, measurements: OpticalAstrometry):
        super().__init__(measurements)
        m = measurements
        epoch = epoch_time(m.model)
        lo, hi = (float(m.t.min()), float(m.t.max())) if len(m) else (0.0, 1.0)
        self.ephemerides = {c: StationEphemeris(m.stations[c], epoch, lo, hi)
                            for c in sorted(set(m.station))}
        n = len(m)
        self.R_obs, self.V_obs = np.empty((n, 3)), np.empty((n, 3))
        self.up = np.empty((n, 3))
        for code, eph in self.ephemerides.items():
            k = np.flatnonzero(m.station == code)
            self.R_obs[k], self.V_obs[k], _ = eph.state(m.t[k])
            self.up[k] = eph.up(m.t[k])
        from ...dynamics.ephemeris import DE421, SECONDS_PER_DAY

        jd2 = epoch.jd2 + m.t / SECONDS_PER_DAY
        _, self.v_E = DE421.earth_barycentric(epoch.jd1, jd2)
        h = 100.0                                 # s: the Earth's acceleration by differences
        _, vp = DE421.earth_barycentric(epoch.jd1, jd2 + h / SECONDS_PER_DAY)
        _, vm = DE421.earth_barycentric(epoch.jd1, jd2 - h / SECONDS_PER_DAY)
        self.a_E = (vp - vm) / (2 * h)
        self.beta = (self.v_E + self.V_obs) / LT.C_LIGHT
        self._cache = None

    def solve(self, state: ReferenceState) -> dict:
        c = self._cache
        if c is not None and np.array_equal(c["r"], state.r) and np.array_equal(c["v"], state.v):
            return c
        r, v = np.asarray(state.r, dtype=float), np.asarray(state.v, dtype=float)
        a, G = LT.gravity(r, self.gm)
        tau = np.linalg.norm(r - self.R_obs, axis=1) / LT.C_LIGHT
        for _ in range(LT.ITERATIONS):
            rb, vb = LT.taylor_state(r, v, a, -tau)
            dE = (-self.v_E * tau[:, None] + 0.5 * self.a_E * tau[:, None] ** 2)
            rho = rb + dE - self.R_obs
            tau = np.linalg.norm(rho, axis=1) / LT.C_LIGHT
        rb, vb = LT.taylor_state(r, v, a, -tau)
        rho = rb + (-self.v_E * tau[:, None] + 0.5 * self.a_E * tau[:, None] ** 2) - self.R_obs
        L = np.linalg.norm(rho, axis=1)
        u = rho / L[:, None]
        if self.measurements.place == "apparent":
            u_seen, J_ab = LT.aberrate(u, self.beta)
        else:
            u_seen, J_ab = u, None
        alpha, delta, J_radec = LT.radec(u_seen)
        out = {"r": r.copy(), "v": v.copy(), "a": a, "G": G, "tau": tau, "rb": rb, "vb": vb,
               "rho": rho, "L": L, "u": u, "J_ab": J_ab, "alpha": alpha, "delta": delta,
               "J_radec": J_radec}
        self._cache = out
        return out

    def predict(self, state):
        s = self.solve(state)
        return np.stack([s["alpha"], s["delta"]], axis=1)

    def partials(self, state):
        s = self.solve(state)
        n = s["r"].shape[0]
        dt = -s["tau"]
        eye = np.broadcast_to(np.eye(3), (n, 3, 3))
        dR = np.concatenate([eye + 0.5 * s["G"] * dt[:, None, None] ** 2,
                             eye * dt[:, None, None]], axis=2)           # d r_b / d(r, v)
        w = s["vb"] + self.v_E - self.a_E * s["tau"][:, None]            # barycentric velocity
        nh = s["u"]
        M = eye - w[:, :, None] * nh[:, None, :] / (LT.C_LIGHT + np.einsum("ni,ni->n", nh, w)
                                                    )[:, None, None]
        drho = np.einsum("nij,njp->nip", M, dR)
        P = (eye - nh[:, :, None] * nh[:, None, :]) / s["L"][:, None, None]
        du = np.einsum("nij,njp->nip", P, drho)
        if s["J_ab"] is not None:
            du = np.einsum("nij,njp->nip", s["J_ab"], du)
        d = np.einsum("nij,njp->nip", s["J_radec"], du)                  # (n, 2, 6)
        return {"r": d[:, :, :3], "v": d[:, :, 3:]}

    def check_visible(self, state):
        m = self.measurements
        s = self.solve(state)
        los = s["rb"] - self.R_obs
        el = np.degrees(np.arcsin(np.einsum("ij,ij->i", los, self.up)
                                  / np.linalg.norm(los, axis=1)))
        elevation_check(m, el < 0.0, el, m.station, "observation")
