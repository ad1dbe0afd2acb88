"""Lightcurve photometry: disc-integrated magnitudes of the shape model (issue 17, item 3).

Value :class:`Photometry`: per sample the observatory (MPC code, ``station``), the magnitude
``magnitude`` (mag) and its 1-sigma ``sigma_mag``, and a *session* label (one observatory's
night, :func:`.optical.night_labels`) whose samples share a zero-point error of 1-sigma
``sigma_session_mag`` (``C = sigma^2 I + sigma_session^2 1 1^T`` per session; a large value is
relative photometry: each night's zero point free). It carries the ``shape`` its model sees
(a :class:`~flybyinv.body.shapes.MeshShape`, an :class:`~flybyinv.body.shapes.Ellipsoid`, or
anything :func:`.scattering.facets_of` takes), the :class:`.scattering.ScatteringLaw` and the
``shadowing`` rule. The times are light-time corrected, as lightcurves are reported (ALCDEF's
``LTCAPP``): ``t`` is when the light left the body (s past the TDB epoch), seen at
``t + Delta / c`` (``light_time``); the attitude and the body's position are taken at ``t``.

Model (:mod:`.scattering`, Eqs. there): with the reference point at ``r`` (geocentric, N), the
Sun at ``r_S(t)`` (DE421, :mod:`flybyinv.dynamics.ephemeris`) and the observer at
``R_obs(t + Delta/c)`` (astropy, :class:`~flybyinv.observe.stations.StationEphemeris`)::

    s_N = (r_S - r) / |r_S - r|,   o_N = (R_obs - r) / |R_obs - r|,   s = R^T s_N,  o = R^T o_N
    m = m0 - 2.5 log10(f(alpha) L(s, o)) + 5 log10(|r_S - r| |R_obs - r| / au^2)

Partials: attitude (``q -> q ⊗ exp(dphi)``: ``ds = s × dphi``, ``do = o × dphi``)::

    dm/dphi = -2.5 / (ln 10 L) (dL/ds × s + dL/do × o)

and the reference point's position ``r`` (through both directions, the phase angle and the
distances; ``dm/dv = 0``). Checked against central differences in
``tests/observe/test_measurements_photometry.py``.

Left out, with their size: the Sun's light time and the aberration of sunlight by the body's
heliocentric motion (the Sun direction off by <= 1e-4 rad, the magnitude by <= 1e-4 mag); the
observer's aberration of the body's light (v/c <= 3e-5 rad of the observer direction, <= 3e-5
mag); the body's rotation over the exposure; partial shadowing within one facet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from ..._values import frozen_array
from ...core.observe.photometry import scattered_area
from ...core.rotation import quats_to_matrices
from ...errors import ObservationFileError
from ..stations import StationEphemeris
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
from .lighttime import C_LIGHT
from .observatories import resolve_stations
from .scattering import SHADOWING, ScatteringLaw, facets_of, lit_visible_mask

AU = 149597870700.0
"""m (IAU 2012)."""
POGSON = 2.5 / math.log(10.0)
"""``dm = -POGSON dL / L``."""


@dataclass(frozen=True, kw_only=True, repr=False)
class Photometry(Measurements):
    """Disc-integrated magnitudes (module docstring). ``station`` (n,) MPC codes;
    ``magnitude``, ``sigma_mag`` (n,) mag; ``session`` (n,) int (-1: no common zero-point
    error); ``sigma_session_mag`` (mag); ``shape`` (None only until a model is asked for);
    ``scattering``; ``shadowing`` in :data:`.scattering.SHADOWING`."""

    kind: ClassVar[str] = "photometry"
    dim: ClassVar[int] = 1
    component_names: ClassVar[tuple] = ("magnitude",)
    units: ClassVar[tuple] = ("mag",)

    station: np.ndarray
    magnitude: np.ndarray
    sigma_mag: np.ndarray | float = 0.0
    session: np.ndarray | int = -1
    sigma_session_mag: float = 0.0
    shape: object = None
    scattering: ScatteringLaw = field(default_factory=ScatteringLaw)
    shadowing: str = "auto"

    def __post_init__(self):
        n = self._check_common()
        set_ = object.__setattr__
        set_(self, "station", frozen_strings("station", self.station, n))
        set_(self, "magnitude", frozen_array("magnitude", self.magnitude, (n,)))
        set_(self, "sigma_mag", self._positive("sigma_mag", self.sigma_mag, n))
        session = np.broadcast_to(np.asarray(self.session), (n,)).astype(int).copy()
        session.setflags(write=False)
        set_(self, "session", session)
        s = self.sigma_session_mag
        if isinstance(s, bool) or not (isinstance(s, (int, float)) and math.isfinite(s)
                                       and s >= 0):
            raise ValueError(f"`sigma_session_mag` must be >= 0 mag, got {s!r}")
        set_(self, "sigma_session_mag", float(s))
        if not isinstance(self.scattering, ScatteringLaw):
            set_(self, "scattering", ScatteringLaw.from_dict(self.scattering))
        if self.shadowing not in SHADOWING:
            raise ValueError(f"`shadowing` must be one of {SHADOWING}, got {self.shadowing!r}")
        set_(self, "stations", resolve_stations(self.station, self.stations, where=self.kind))

    @property
    def values(self):
        return self.magnitude[:, None]

    @property
    def sigma(self):
        return self.sigma_mag[:, None]

    @property
    def is_noise_free(self) -> bool:
        return not (np.any(self.sigma_mag) or self.sigma_session_mag)

    def groups(self) -> np.ndarray:
        """(n,) integer group of the common zero-point error: one per (station, session)."""
        return session_groups(self.station, self.session)

    def whitener(self, floor=None):
        from ..whitening import BlockWhitener

        s = np.maximum(self.sigma_mag, 1e-12 if floor is None else floor)
        return BlockWhitener.from_covariances((s ** 2)[:, None, None], self.groups(),
                                              np.array([[self.sigma_session_mag ** 2]]))

    def with_values(self, values, sigma=None):
        kw = {} if sigma is None else {"sigma_mag": np.asarray(sigma).reshape(-1)}
        return replace(self, magnitude=np.asarray(values).reshape(-1), **kw)

    def geometry_parts(self) -> tuple:
        shape = None if self.shape is None else facets_of(self.shape).key
        return (shape, tuple(sorted(self.scattering.to_dict().items())), self.shadowing)


@register_model
class PhotometryModel(MeasurementModel):
    """``predict``: magnitudes (n, 1); ``partials``: ``{"r", "v", "phi"}`` (module docstring)."""

    kind = "photometry"
    needs_attitude = True

    def __init__(self, measurements: Photometry):
        super().__init__(measurements)
        m = measurements
        if m.shape is None:
            raise ObservationFileError("photometry: the model needs the shape the body is seen "
                                       "as (`shape=`: a MeshShape, an Ellipsoid or (vertices, "
                                       "faces))")
        self.facets = facets_of(m.shape)
        self.law = m.scattering
        epoch = epoch_time(m.model)
        lo, hi = (float(m.t.min()), float(m.t.max())) if len(m) else (0.0, 1.0)
        self.ephemerides = {c: StationEphemeris(m.stations[c], epoch, lo, hi + 5.0)
                            for c in sorted(set(m.station))}
        self._groups = {c: np.flatnonzero(m.station == c) for c in self.ephemerides}
        from ...dynamics.ephemeris import DE421, SECONDS_PER_DAY

        self.r_sun = DE421.geocentric("sun", epoch.jd1, epoch.jd2 + m.t / SECONDS_PER_DAY)
        self._cache = None

    def _observer(self, t):
        R, V, up = np.empty((t.size, 3)), np.empty((t.size, 3)), np.empty((t.size, 3))
        for code, k in self._groups.items():
            R[k], V[k], _ = self.ephemerides[code].state(t[k])
            up[k] = self.ephemerides[code].up(t[k])
        return R, V, up

    def solve(self, state: ReferenceState) -> dict:
        """Directions, brightness and gradients at ``state`` (cached for the last one)."""
        c = self._cache
        if c is not None and np.array_equal(c["r"], state.r) and np.array_equal(c["q"], state.q):
            return c
        if state.q is None:
            raise ValueError("photometry needs the attitude: ReferenceState.q")
        m = self.measurements
        r = np.asarray(state.r, dtype=float)
        q = np.ascontiguousarray(state.q, dtype=float)
        R_obs, _, _ = self._observer(m.t)
        light = np.linalg.norm(R_obs - r, axis=1) / C_LIGHT
        R_obs, V_obs, up = self._observer(m.t + light)        # seen at t + Delta / c
        to_sun, to_obs = self.r_sun - r, R_obs - r
        d_sun, d_obs = np.linalg.norm(to_sun, axis=1), np.linalg.norm(to_obs, axis=1)
        s_n, o_n = to_sun / d_sun[:, None], to_obs / d_obs[:, None]
        Rm = quats_to_matrices(q)
        s_b = np.ascontiguousarray(np.einsum("kji,kj->ki", Rm, s_n))
        o_b = np.ascontiguousarray(np.einsum("kji,kj->ki", Rm, o_n))
        mask = lit_visible_mask(self.facets, s_b, o_b, m.shadowing)
        L, g_s, g_o = scattered_area(self.facets.normals, self.facets.areas, s_b, o_b,
                                     self.law.lambert_weight, mask)
        cos_a = np.clip(np.einsum("ki,ki->k", s_n, o_n), -1.0, 1.0)
        alpha = np.arccos(cos_a)
        f, df = self.law.phase(alpha)
        with np.errstate(divide="ignore"):
            mag = (self.law.zero_point_mag - POGSON * np.log(f * L)
                   + 5.0 * np.log10(d_sun * d_obs / AU ** 2))
        out = {"r": r.copy(), "q": q.copy(), "R": Rm, "s_n": s_n, "o_n": o_n, "s_b": s_b,
               "o_b": o_b, "d_sun": d_sun, "d_obs": d_obs, "L": L, "g_s": g_s, "g_o": g_o,
               "alpha": alpha, "f": f, "df": df, "mag": mag, "light_time": light,
               "R_obs": R_obs, "V_obs": V_obs, "up": up}
        self._cache = out
        return out

    def predict(self, state):
        return self.solve(state)["mag"][:, None]

    def light_time(self, state) -> np.ndarray:
        """(n,) s from the body to the observer (the receive time is ``t + light_time``)."""
        return self.solve(state)["light_time"]

    def phase_angle(self, state) -> np.ndarray:
        """(n,) Sun-body-observer angle (rad)."""
        return self.solve(state)["alpha"]

    def partials(self, state):
        s = self.solve(state)
        L = s["L"][:, None]
        d_phi = -POGSON / L * (np.cross(s["g_s"], s["s_b"]) + np.cross(s["g_o"], s["o_b"]))
        # position: d(r_S - r)/dr = -I; d(R_obs - r)/dr = -I - V_obs o^T / c (the observer
        # is taken at t + Delta/c); d(unit vector u of a vector of length d) = (I - u u^T) / d
        g_s_n = np.einsum("kij,kj->ki", s["R"], s["g_s"])     # dL/ds_N
        g_o_n = np.einsum("kij,kj->ki", s["R"], s["g_o"])
        s_n, o_n = s["s_n"], s["o_n"]
        V = s["V_obs"] / C_LIGHT

        def dot(a, b):
            return np.einsum("ki,ki->k", a, b)[:, None]

        def to_sun(g):                                           # g^T ds_N/dr, (n, 3)
            return -(g - dot(g, s_n) * s_n) / s["d_sun"][:, None]

        def to_obs(g):                                           # g^T do_N/dr, (n, 3)
            w = (g - dot(g, o_n) * o_n) / s["d_obs"][:, None]
            return -w - dot(w, V) * o_n

        dL = to_sun(g_s_n) + to_obs(g_o_n)
        dcos = to_sun(o_n) + to_obs(s_n)
        sin_a = np.sin(s["alpha"])
        with np.errstate(divide="ignore", invalid="ignore"):
            dalpha = np.where(sin_a[:, None] > 1e-12, -dcos / sin_a[:, None], 0.0)
        d_dist = -s_n / s["d_sun"][:, None] + (-o_n - dot(o_n, V) * o_n) / s["d_obs"][:, None]
        d_r = (-POGSON * (dL / L + (s["df"] / s["f"])[:, None] * dalpha)
               + 5.0 / math.log(10.0) * d_dist)
        n = len(self.measurements)
        return {"r": d_r[:, None, :], "v": np.zeros((n, 1, 3)), "phi": d_phi[:, None, :]}

    def check_visible(self, state):
        """The observer above its horizon and the body scattering light at every sample."""
        m = self.measurements
        s = self.solve(state)
        el = np.degrees(np.arcsin(np.einsum("ij,ij->i", -s["o_n"], s["up"])))
        elevation_check(m, el < 0.0, el, m.station, "observation")
        dark = ~(s["L"] > 0)
        if np.any(dark):
            k = int(np.argmax(dark))
            raise ObservationFileError(
                f"{m.row(k)}: no facet of the shape is both lit and seen by {m.station[k]} (phase"
                f" angle {np.degrees(s['alpha'][k]):.1f} deg) — wrong time, orbit or attitude")
