"""Flyby orbits from the elements people publish: a hyperbola from (q, e[, i, Omega, omega]).

A flyby is an unbound Kepler orbit about Earth: eccentricity ``e > 1``, perigee radius ``q`` (m),
semi-major axis ``a = q / (1 - e) < 0``, mean motion ``n = sqrt(GM / |a|^3)``. With the hyperbolic
anomaly ``F``: ``r = |a| (e cosh F - 1)``, mean anomaly ``M = e sinh F - F = n (t - t_p)`` and
``tan(nu / 2) = sqrt((e + 1)/(e - 1)) tanh(F / 2)`` (Vallado, *Fundamentals of Astrodynamics*,
Sec. 2.2). The start of the simulation lies *before* perigee (inbound, ``nu < 0``), given either as
a geocentric distance or as a time to perigee.

Frames (all geocentric, non-rotating):

``"perigee"``
    Orbit (perifocal) frame: +x toward perigee, +z along the orbit normal ``h / |h|``.
``"start"``
    The paper's frame (docs/design.md §3, and :func:`flybyinv.dynamics.flyby_initial_orbit`): +x toward
    the body's start position, +z along the orbit normal.
``"eme2000"``
    Earth mean equator and equinox of J2000 (ICRF axes), placed by the classical angles
    inclination ``i``, longitude of the ascending node ``Omega`` and argument of perigee
    ``omega``: ``r_N = R3(Omega) R1(i) R3(omega) r_perigee`` (rotations by
    ``scipy.spatial.transform.Rotation``, intrinsic z-x-z).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from .. import GM_EARTH

FRAMES = ("perigee", "start", "eme2000")


def _check(q, e, gm) -> tuple[float, float, float]:
    q_, e_, gm_ = (float(x) if np.ndim(x) == 0 else math.nan for x in (q, e, gm))
    if not (math.isfinite(q_) and q_ > 0):
        raise ValueError(f"`q` (perigee radius) must be finite and > 0 m, got {q!r}")
    if not math.isfinite(e_) or e_ <= 1.0:
        raise ValueError(f"`e` must be > 1 for a flyby (a hyperbola), got {e!r}; e <= 1 is a "
                         f"bound (elliptic or parabolic) orbit")
    if not (math.isfinite(gm_) and gm_ > 0):
        raise ValueError(f"`gm` must be finite and > 0 (m^3/s^2), got {gm!r}")
    return q_, e_, gm_


def _anomaly_from_distance(q, e, distance) -> float:
    a_abs = q / (e - 1.0)
    cosh_F = (distance / a_abs + 1.0) / e
    return math.acosh(cosh_F)


def time_from_perigee(q: float, e: float, distance: float, gm: float = GM_EARTH) -> float:
    """Time (s, > 0) the hyperbola ``(q, e)`` takes from geocentric ``distance`` (m) to perigee.

    The inverse of :func:`distance_at_time`. Raises ``ValueError`` for ``distance < q``.
    """
    q, e, gm = _check(q, e, gm)
    r = float(distance)
    if not (math.isfinite(r) and r >= q):
        raise ValueError(f"`distance` must be >= the perigee radius `q` ({q:.6g} m), got "
                         f"{distance!r}")
    F = _anomaly_from_distance(q, e, r)
    a_abs = q / (e - 1.0)
    return (e * math.sinh(F) - F) / math.sqrt(gm / a_abs**3)


def distance_at_time(q: float, e: float, time_to_perigee: float, gm: float = GM_EARTH) -> float:
    """Geocentric distance (m) at ``time_to_perigee`` seconds before (or after) perigee.

    Solves Kepler's hyperbolic equation ``e sinh F - F = n |t|`` (``brentq``, to 4 eps); the
    inverse of :func:`time_from_perigee`.
    """
    q, e, gm = _check(q, e, gm)
    t = abs(float(time_to_perigee))
    if not math.isfinite(t):
        raise ValueError(f"`time_to_perigee` must be finite (s), got {time_to_perigee!r}")
    a_abs = q / (e - 1.0)
    M = t * math.sqrt(gm / a_abs**3)
    if M == 0.0:
        return q
    hi = math.asinh(M / e) + 1.0 + math.log1p(M)  # e sinh F - F >= M there
    while e * math.sinh(hi) - hi < M:
        hi *= 2.0
    F = brentq(lambda F: e * math.sinh(F) - F - M, 0.0, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    return a_abs * (e * math.cosh(F) - 1.0)


def hyperbola_state(q: float, e: float, *, distance: float | None = None,
                    time_to_perigee: float | None = None, frame: str = "start",
                    inclination: float = 0.0, raan: float = 0.0, arg_perigee: float = 0.0,
                    gm: float = GM_EARTH) -> tuple[np.ndarray, np.ndarray]:
    """Inbound state ``(r_c, v_c)`` on the flyby hyperbola ``(q, e)``, in a named frame.

    Parameters
    ----------
    q : float
        Perigee radius (m, geocentric), > 0.
    e : float
        Eccentricity, > 1 (a flyby).
    distance : float, optional
        Geocentric distance of the start (m, >= q). Give this or ``time_to_perigee``.
    time_to_perigee : float, optional
        Time from the start to perigee (s, >= 0); the start is that long before perigee.
    frame : {"start", "perigee", "eme2000"}
        Frame of the returned vectors (module docstring). Default ``"start"`` (the paper's).
    inclination, raan, arg_perigee : float
        ``i``, ``Omega``, ``omega`` (rad) placing the orbit in EME2000; only with
        ``frame="eme2000"``.
    gm : float
        Earth's GM (m^3/s^2).

    Returns
    -------
    r_c, v_c : ndarray (3,)
        Centre-of-mass position (m) and velocity (m/s).

    Raises
    ------
    ValueError
        ``e <= 1``, ``q <= 0``, both or neither start given, ``distance < q``, an unknown
        ``frame``, or angles given with a frame other than ``"eme2000"``.
    """
    q, e, gm = _check(q, e, gm)
    if frame not in FRAMES:
        raise ValueError(f"`frame` must be one of {FRAMES}, got {frame!r}")
    angles = (inclination, raan, arg_perigee)
    if frame != "eme2000" and any(float(x) != 0.0 for x in angles):
        raise ValueError("`inclination`, `raan` and `arg_perigee` place the orbit in EME2000; "
                         "give them with frame='eme2000'")
    if (distance is None) == (time_to_perigee is None):
        raise ValueError("give exactly one of `distance` (m) or `time_to_perigee` (s) for the "
                         "start")
    if time_to_perigee is not None:
        t = float(time_to_perigee)
        if not (math.isfinite(t) and t >= 0):
            raise ValueError(f"`time_to_perigee` must be finite and >= 0 s, got "
                             f"{time_to_perigee!r}")
        r = distance_at_time(q, e, t, gm)
    else:
        r = float(distance)
        if not (math.isfinite(r) and r >= q):
            raise ValueError(f"`distance` must be >= the perigee radius `q` ({q:.6g} m), got "
                             f"{distance!r}")
    F = _anomaly_from_distance(q, e, r)
    nu = -2.0 * math.atan(math.sqrt((e + 1.0) / (e - 1.0)) * math.tanh(F / 2.0))  # inbound
    p = q * (1.0 + e)
    r_pf = r * np.array([math.cos(nu), math.sin(nu), 0.0])
    v_pf = math.sqrt(gm / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
    if frame == "perigee":
        return r_pf, v_pf
    if frame == "start":  # radial and transverse components: x exactly along r
        k = math.sqrt(gm / p)
        return (np.array([r, 0.0, 0.0]),
                np.array([k * e * math.sin(nu), k * (1.0 + e * math.cos(nu)), 0.0]))
    R = Rotation.from_euler("ZXZ", [raan, inclination, arg_perigee])
    return R.apply(r_pf), R.apply(v_pf)


def orbit_elements(r_c, v_c, gm: float = GM_EARTH) -> dict:
    """``q`` (m), ``e``, ``time_to_perigee`` (s; < 0 after perigee) of a hyperbolic state."""
    from .initial import time_of_perigee

    r_c, v_c = np.asarray(r_c, float), np.asarray(v_c, float)
    r = float(np.linalg.norm(r_c))
    v2 = float(v_c @ v_c)
    e_vec = ((v2 - gm / r) * r_c - float(r_c @ v_c) * v_c) / gm
    e = float(np.linalg.norm(e_vec))
    a = 1.0 / (2.0 / r - v2 / gm)
    if not e > 1.0:
        raise ValueError(f"state is not on a hyperbola (e = {e:.6g})")
    return {"q": a * (1.0 - e), "e": e, "time_to_perigee": time_of_perigee(r_c, v_c, gm)}


def two_body_states(r0, v0, dt, gm: float = GM_EARTH) -> tuple[np.ndarray, np.ndarray]:
    """Analytic two-body (Kepler) positions (m) and velocities (m/s), each (n, 3), at the time
    offsets ``dt`` (n,) s from the state ``(r0, v0)`` (any conic: universal variables)."""
    from ..core.kepler import kepler_propagate

    r0, v0 = np.asarray(r0, dtype=np.float64), np.asarray(v0, dtype=np.float64)
    dt = np.atleast_1d(np.asarray(dt, dtype=np.float64))
    if r0.shape != (3,) or v0.shape != (3,) or dt.ndim != 1:
        raise ValueError(f"`r0`, `v0` must be 3-vectors and `dt` one-dimensional, got shapes "
                         f"{r0.shape}, {v0.shape}, {dt.shape}")
    if not (np.all(np.isfinite(r0)) and np.all(np.isfinite(v0)) and np.all(np.isfinite(dt))):
        raise ValueError("`r0`, `v0` and `dt` must be finite")
    return kepler_propagate(r0, v0, np.ascontiguousarray(dt), float(gm))
