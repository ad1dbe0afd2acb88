"""Tumbling spin states from published parameters, and the published parameters of a state.

Conventions (docs/design.md §3, §6; Pravec et al. 2005, 2014; Kaasalainen 2001; Samarasinha & A'Hearn 1991):

* principal moments ``Ia <= Ib <= Ic`` (a = long axis, c = short axis); ``E0 = |L|^2 / (2 Ic)``,
  the lowest energy at this |L|, so ``E/E0 >= 1``; SAM for ``E/E0 < Ic/Ib``, LAM above;
* ``P_psi``: period of the body-frame motion (rotation of the reference axis, c in SAM);
  ``P_phi``: mean precession period of that axis about L (Pravec et al. 2014's definitions;
  closed forms in :mod:`flybyinv.dynamics.torque_free`);
* Euler angles ``(phi, theta, psi)``, scipy sequence ``"ZXZ"``, take the L frame to the principal
  frame: ``R(P->L) = Rz(phi) Rx(theta) Rz(psi)``. L frame: z along L; x along the ascending node
  of the plane normal to L on the N equator, ``x_L = z_N × l / |z_N × l|`` (``x_N`` if L is
  along ``z_N``). In SAM, L is along +c;
* N is EME2000 / ICRF equatorial; ecliptic poles ``(lambda, beta)`` are rotated to it about x by
  the J2000 obliquity ``eps = 84381.448"`` (``scipy.spatial.transform.Rotation``);
* the state is ``q`` (scalar first, B -> N) and ``omega`` (rad/s, in B); B is the frame of the
  inertia given (principal axes from its eigenvectors when a full tensor is given).

Examples
--------
>>> st = PUBLISHED_SPINS["pravec2014"].state(phi0=0.0, psi0=0.0)
>>> round(st.energy_ratio, 4), st.mode
(1.0236, 'SAM')
>>> p = spin_parameters(st.q, st.omega, st.inertia)
>>> round(p.p_phi / 3600, 2), round(p.p_psi / 3600, 1)
(27.38, 263.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from ..errors import SpinStateError
from . import torque_free as tf

OBLIQUITY_J2000 = math.radians(84381.448 / 3600.0)
"""J2000 obliquity of the ecliptic (rad), IAU 1976/2006 value used by JPL Horizons."""

ECLIPTIC_TO_EQUATORIAL = Rotation.from_euler("x", OBLIQUITY_J2000)
"""Rotation taking ecliptic-J2000 components to EME2000 (equatorial) components."""

HOUR = 3600.0


def _principal_frame(inertia, name: str = "inertia"):
    """``(moments, V)``: ascending principal moments and the (3, 3) matrix whose columns are the
    principal axes in B (``v_B = V v_P``, det +1). Accepts 3 moments along B's axes, a (3, 3)
    tensor or an object with ``inertia_tensor`` (a MassModel)."""
    value = getattr(inertia, "inertia_tensor", inertia)
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise SpinStateError(f"`{name}` must be 3 principal moments or a (3, 3) tensor") from None
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3) or not np.all(np.isfinite(arr)):
        raise SpinStateError(f"`{name}` must be 3 finite principal moments or a finite (3, 3) "
                             f"tensor, got shape {arr.shape}")
    if not np.allclose(arr, arr.T, rtol=1e-10, atol=1e-12 * np.max(np.abs(arr))):
        raise SpinStateError(f"`{name}` tensor must be symmetric")
    moments, V = np.linalg.eigh(arr)
    if moments[0] <= 0:
        raise SpinStateError(f"`{name}` must be positive definite; principal moments {moments}")
    if moments[0] + moments[1] < moments[2] * (1 - 1e-12):
        raise SpinStateError(f"`{name}` violates the triangle inequality Ia + Ib >= Ic "
                             f"(moments {moments / moments[2]} of Ic): no rigid body has it")
    # Deterministic signs: the largest component of each axis positive, then right-handed.
    for j in range(3):
        if V[np.argmax(np.abs(V[:, j])), j] < 0:
            V[:, j] *= -1.0
    if np.linalg.det(V) < 0:
        V[:, 0] *= -1.0
    return moments, V


def _unit_from_lon_lat(lon_deg: float, lat_deg: float) -> np.ndarray:
    lon, lat = math.radians(lon_deg), math.radians(lat_deg)
    return np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])


def lon_lat(v: np.ndarray) -> tuple[float, float]:
    """Longitude in [0, 360) and latitude (deg) of the direction ``v``."""
    v = np.asarray(v, dtype=np.float64)
    lon = math.degrees(math.atan2(v[1], v[0])) % 360.0
    return lon, math.degrees(math.asin(max(-1.0, min(1.0, v[2] / np.linalg.norm(v)))))


def _l_frame(l_hat: np.ndarray) -> np.ndarray:
    """(3, 3) matrix whose columns are the L frame's axes in N (see the module docstring)."""
    x = np.cross([0.0, 0.0, 1.0], l_hat)
    nx = np.linalg.norm(x)
    if nx < 1e-12:  # L along the pole: take x_N, made normal to L
        x = np.array([1.0, 0.0, 0.0]) - l_hat[0] * l_hat
        nx = np.linalg.norm(x)
    x = x / nx
    return np.column_stack([x, np.cross(l_hat, x), l_hat])


def _as_scalar_first(rot: Rotation) -> np.ndarray:
    x, y, z, w = rot.as_quat()
    q = np.array([w, x, y, z])
    return q if w >= 0 else -q


@dataclass(frozen=True, slots=True)
class SpinState:
    """A torque-free spin state built from published parameters (see the module docstring).

    ``q`` (4,): attitude, scalar first, B -> N. ``omega`` (3,): angular velocity in B (rad/s).
    ``inertia`` (3, 3): the inertia tensor in B it was built for (any unit; only ratios enter
    ``omega``). ``energy_ratio``: E/E0 used; ``energy_ratio_published``: the one given (or None).
    ``p_phi``, ``p_psi`` (s), ``pole_ecliptic`` (lambda, beta) (deg), ``phi0``, ``psi0`` (rad).
    """

    q: np.ndarray
    omega: np.ndarray
    inertia: np.ndarray
    energy_ratio: float
    energy_ratio_published: float | None
    mode: str
    p_phi: float
    p_psi: float
    pole_ecliptic: tuple[float, float]
    phi0: float
    psi0: float


def tumbling_state(p_phi: float, p_psi: float | None, pole_ecliptic, inertia, *,
                   energy_ratio: float | None = None, energy_tolerance: float = 1e-3,
                   phi0: float = 0.0, psi0: float = 0.0,
                   body_phase: float | None = None) -> SpinState:
    """Short-axis-mode (SAM) state ``(q, omega)`` from published tumbling parameters.

    Parameters
    ----------
    p_phi : float
        Mean precession period of the short axis about L (s).
    p_psi : float or None
        Rotation period about the short axis (s). ``None``: derived from ``energy_ratio``.
    pole_ecliptic : (float, float)
        Ecliptic-J2000 longitude ``lambda`` and latitude ``beta`` of L (deg).
    inertia : array_like (3,) or (3, 3), or MassModel
        Principal moments along B's x, y, z (e.g. ``(0.61, 0.965, 1)``) or the tensor in B.
        Only the ratios matter for ``omega``.
    energy_ratio : float, optional
        Published E/E0. Given with ``p_psi`` it is a check: the E/E0 that the two periods and the
        inertia ratios imply must agree within ``energy_tolerance`` (absolute), else an error
        gives both numbers; the periods win. Given without ``p_psi`` it sets the state.
    phi0, psi0 : float
        The free phase angles (rad): precession angle of the line of nodes about L, and the Euler
        angle psi of the body about its short axis (``tan psi = L_a / L_b``).
    body_phase : float, optional
        The body phase as a time instead of ``psi0``: the state is the torque-free SAM motion
        ``body_phase`` x P_psi after its reference instant (``psi = pi/2``), so a
        ``body_phase`` drawn uniformly in [0, 1) is a phase uniform in time
        (:func:`~flybyinv.dynamics.torque_free.sam_psi_at_time`; ``psi0`` is then ignored and
        the psi used is recorded in ``SpinState.psi0``).

    Returns
    -------
    SpinState

    Raises
    ------
    SpinStateError
        A non-positive or non-finite period, ``beta`` outside [-90, 90] deg, inertia that is not
        a rigid body's or has ``Ib = Ic`` (no SAM), a period ratio (or E/E0) outside what SAM
        allows for these inertia ratios (the message gives the allowed range), or a published
        E/E0 inconsistent with the periods.
    """
    for name, value in (("p_phi", p_phi), ("p_psi", p_psi), ("phi0", phi0), ("psi0", psi0),
                        ("body_phase", body_phase)):
        if value is None and name in ("p_psi", "body_phase"):
            continue
        if not (isinstance(value, (int, float, np.floating, np.integer))
                and math.isfinite(value)):
            raise SpinStateError(f"`{name}` must be a finite number, got {value!r}")
    if p_phi <= 0 or (p_psi is not None and p_psi <= 0):
        raise SpinStateError(f"`p_phi` and `p_psi` must be > 0 s, got {p_phi!r}, {p_psi!r}")
    try:
        lam, beta = (float(v) for v in pole_ecliptic)
    except (TypeError, ValueError):
        raise SpinStateError("`pole_ecliptic` must be (lambda, beta) in degrees") from None
    if not (math.isfinite(lam) and math.isfinite(beta) and -90.0 <= beta <= 90.0):
        raise SpinStateError(f"`pole_ecliptic` must have finite lambda and beta in [-90, 90] "
                             f"deg, got ({lam}, {beta})")
    moments, V = _principal_frame(inertia)
    _, i2, i3 = moments
    if i3 - i2 <= 1e-9 * i3:
        raise SpinStateError(f"`inertia` has Ib = Ic ({i2:.6g}, {i3:.6g}): a short-axis mode "
                             "needs Ib < Ic")
    x_max = i3 / i2
    x = _energy_ratio(p_phi, p_psi, energy_ratio, energy_tolerance, moments, x_max)
    # |L| from P_phi: the periods scale as 1/|L| (Landau & Lifshitz §37).
    m_abs = tf.periods(x, moments, 1.0)[0] / p_phi
    p_phi_out, p_psi_out = tf.periods(x, moments, m_abs)
    if body_phase is not None:
        psi0 = float(tf.sam_psi_at_time(x, moments, body_phase))
    w_p = tf.omega_sam(x, moments, m_abs, psi0)
    l_p = moments * w_p
    theta = math.acos(max(-1.0, min(1.0, l_p[2] / np.linalg.norm(l_p))))
    psi = math.atan2(l_p[0], l_p[1]) if theta > 0 else psi0
    r_pl = Rotation.from_euler("ZXZ", [phi0, theta, psi])
    l_hat = ECLIPTIC_TO_EQUATORIAL.apply(_unit_from_lon_lat(lam, beta))
    r_bn = Rotation.from_matrix(_l_frame(l_hat)) * r_pl * Rotation.from_matrix(V.T)
    return SpinState(q=_as_scalar_first(r_bn), omega=V @ w_p, inertia=V @ np.diag(moments) @ V.T,
                     energy_ratio=x, energy_ratio_published=energy_ratio, mode=tf.SAM,
                     p_phi=p_phi_out, p_psi=p_psi_out, pole_ecliptic=(lam, beta),
                     phi0=float(phi0), psi0=float(psi0))


def sam_period_ratio_range(inertia) -> tuple[float, float]:
    """Smallest and largest ``P_psi / P_phi`` a SAM state of these inertia ratios can have."""
    moments, _ = _principal_frame(inertia)
    return tf.period_ratio(1.0 + 1e-12, moments), math.inf


def _energy_ratio(p_phi, p_psi, energy_ratio, tol, moments, x_max) -> float:
    i1, i2, i3 = moments
    if energy_ratio is not None and not (math.isfinite(energy_ratio)
                                         and 1.0 <= energy_ratio < x_max):
        raise SpinStateError(f"`energy_ratio` E/E0 = {energy_ratio!r} is not a SAM state for "
                             f"these inertia ratios: SAM needs 1 <= E/E0 < Ic/Ib = {x_max:.6g}")
    if p_psi is None:
        if energy_ratio is None:
            raise SpinStateError("give `p_psi` or `energy_ratio`: one of them fixes the energy")
        return float(energy_ratio)
    target = p_psi / p_phi
    lo = 1.0 + 1e-12
    hi = 1.0 + (x_max - 1.0) * (1.0 - 1e-10)
    r_lo, r_hi = tf.period_ratio(lo, moments), tf.period_ratio(hi, moments)
    if not r_lo < target < r_hi:
        raise SpinStateError(
            f"`p_psi` / `p_phi` = {target:.6g} is not a SAM state for inertia ratios Ia:Ib:Ic = "
            f"{i1 / i3:.4g}:{i2 / i3:.4g}:1; SAM needs P_psi/P_phi > {r_lo:.6g} (E/E0 -> 1) "
            "and it grows without bound toward the SAM/LAM separatrix")
    x = brentq(lambda e: tf.period_ratio(e, moments) - target, lo, hi, xtol=1e-15, rtol=1e-15)
    if energy_ratio is not None and abs(x - energy_ratio) > tol:
        raise SpinStateError(
            f"published `energy_ratio` E/E0 = {energy_ratio} disagrees with the E/E0 = {x:.6f} "
            f"that `p_phi`, `p_psi` and the inertia ratios {i1 / i3:.4g}:{i2 / i3:.4g}:1 imply "
            f"(difference {x - energy_ratio:+.2e} > energy_tolerance {tol:g})")
    return float(x)


@dataclass(frozen=True, slots=True)
class PublishedSpin:
    """A published tumbling spin state of (99942) Apophis (periods in h, pole in deg).

    The ``*_err`` fields are the uncertainties as the publication quotes them, at
    ``err_level`` sigma (Pravec et al. 2014 quote 3 sigma throughout); ``None`` where the
    publication gives none or it was not available when this table was written. ``inertia_err``
    is ``((minus, plus) of Ia/Ic, (minus, plus) of Ib/Ic)``; ``pole_err_deg`` the semi-axes
    (major, minor) of the pole's uncertainty ellipse on the sky (its orientation is not
    given). :mod:`flybyinv.dynamics.spin_sampling` draws states from them.
    """

    name: str
    reference: str
    p_phi_h: float
    p_psi_h: float
    pole_ecliptic: tuple[float, float] | None
    inertia_ratios: tuple[float, float, float] | None
    energy_ratio: float | None
    p_phi_err_h: float | None = None
    p_psi_err_h: float | None = None
    inertia_err: tuple[tuple[float, float], tuple[float, float]] | None = None
    pole_err_deg: tuple[float, float] | None = None
    energy_ratio_err: float | None = None
    err_level: float = 1.0
    sources: str = ""

    def state(self, phi0: float = 0.0, psi0: float = 0.0, *, inertia=None,
              pole_ecliptic=None, energy_tolerance: float = 1e-3,
              body_phase: float | None = None) -> SpinState:
        """:func:`tumbling_state` of this set; ``inertia`` / ``pole_ecliptic`` override (and
        must be given where the publication has none); ``body_phase`` as there.

        The published E/E0 belongs to the published inertia ratios: it is checked (within
        ``energy_tolerance``) only when they are used. With other inertia (e.g. a shape model's
        own uniform-density ratios) E/E0 is derived from the periods and that inertia, and the
        published value is only recorded in ``energy_ratio_published``.
        """
        own = inertia is None
        inertia = self.inertia_ratios if own else inertia
        pole = self.pole_ecliptic if pole_ecliptic is None else pole_ecliptic
        if inertia is None:
            raise SpinStateError(f"`inertia`: {self.name} publishes no inertia ratios; give them")
        if pole is None:
            raise SpinStateError(f"`pole_ecliptic`: {self.name} publishes no pole; give it")
        state = tumbling_state(self.p_phi_h * HOUR, self.p_psi_h * HOUR, pole, inertia,
                               energy_ratio=self.energy_ratio if own else None,
                               energy_tolerance=energy_tolerance, phi0=phi0, psi0=psi0,
                               body_phase=body_phase)
        return replace(state, energy_ratio_published=self.energy_ratio)


PUBLISHED_SPINS = {
    "pravec2014": PublishedSpin(
        "pravec2014", "Pravec et al. 2014, Icarus 233, 48", 27.38, 263.0, (250.0, -75.0),
        (0.61, 0.965, 1.0), 1.024, p_phi_err_h=0.07, p_psi_err_h=6.0,
        inertia_err=((0.08, 0.11), (0.015, 0.009)), pole_err_deg=(27.0, 14.0),
        energy_ratio_err=0.013, err_level=3.0,
        sources="abstract of the paper: E/E0 = 1.024 +- 0.013 and 'all quoted uncertainties "
                "correspond to 3 sigma'; P_phi 27.38 +- 0.07 h, P_psi 263 +- 6 h; "
                "Ia/Ic = 0.61 +0.11/-0.08, Ib/Ic = 0.965 +0.009/-0.015; L at (250, -75) deg "
                "within an ellipse of semi-axes 27 and 14 deg"),
    "lee2022": PublishedSpin(
        "lee2022", "Lee et al. 2022, A&A 661, L3", 27.38547, 264.178, (275.0, -85.0),
        (0.64, 0.97, 1.0), None,
        sources="nominal values of the Letter (periods, pole, ratios); its uncertainties are "
                "not recorded here (not available when this table was written)"),
    "durech2026": PublishedSpin(
        "durech2026", "Durech et al. 2026, arXiv:2604.24566 (periods only)", 27.374, 262.2,
        None, None, None, p_phi_err_h=0.001, p_psi_err_h=0.1,
        sources="abstract: formally best-fit P_phi 27.374 +- 0.001 h, P_psi 262.2 +- 0.1 h (the "
                "sigma level is not stated there: read as 1 sigma); at least two other period "
                "pairs fit about as well"),
}
"""Published Apophis spin states with their quoted uncertainties (``sources`` says where each
number is from). Lee et al. 2022 and Durech et al. 2026 give no E/E0 here; it is derived from the
periods and the inertia ratios."""


@dataclass(frozen=True, slots=True)
class SpinParameters:
    """Osculating torque-free parameters of a state (the inverse of :func:`tumbling_state`).

    ``p_phi``, ``p_psi`` (s); ``energy_ratio`` E/E0 with E0 = |L|^2 / (2 Ic); ``mode`` "SAM" or
    "LAM"; ``pole_radec`` and ``pole_ecliptic`` of L (deg, EME2000 and ecliptic J2000);
    ``angular_momentum`` L in N (inertia unit x rad/s); ``nutation_range`` (theta_min,
    theta_max) (rad), the angle between L and the reference axis (c in SAM, a in LAM) over a
    body period; ``euler`` (phi, theta, psi) (rad) now, of the reference axis (see the module
    docstring); ``apparent_period`` (s) ``1 / |1/P_phi - 1/P_psi|`` (SAM) or
    ``1 / (1/P_phi + 1/P_psi)`` (LAM), the strongest lightcurve period's physical counterpart.
    """

    p_phi: float
    p_psi: float
    energy_ratio: float
    mode: str
    pole_radec: tuple[float, float]
    pole_ecliptic: tuple[float, float]
    angular_momentum: np.ndarray
    nutation_range: tuple[float, float]
    euler: tuple[float, float, float]
    apparent_period: float


def spin_parameters(q, omega, inertia) -> SpinParameters:
    """Torque-free (osculating) P_phi, P_psi, L pole, E/E0, nutation range and mode of a state.

    Parameters
    ----------
    q : array_like, shape (4,)
        Attitude, scalar first, B -> N.
    omega : array_like, shape (3,)
        Angular velocity in B (rad/s), non-zero.
    inertia : array_like (3,) or (3, 3), or MassModel
        Inertia in B (moments along B's axes, or the tensor).

    Raises
    ------
    SpinStateError
        Bad inertia, a zero or non-finite ``omega``, or a state on the SAM/LAM separatrix.
    """
    moments, V = _principal_frame(inertia)
    w = np.asarray(omega, dtype=np.float64)
    qa = np.asarray(q, dtype=np.float64)
    if w.shape != (3,) or not np.all(np.isfinite(w)) or not np.any(w):
        raise SpinStateError(f"`omega` must be a finite non-zero (3,) vector, got {omega!r}")
    if qa.shape != (4,) or not np.all(np.isfinite(qa)) or not np.any(qa):
        raise SpinStateError(f"`q` must be a finite non-zero (4,) quaternion, got {q!r}")
    w_p = V.T @ w
    l_p = moments * w_p
    m_abs = float(np.linalg.norm(l_p))
    x = float(w_p @ l_p * moments[2] / m_abs ** 2)
    if abs(x * moments[1] - moments[2]) <= 1e-12 * moments[2]:
        raise SpinStateError(f"E/E0 = {x:.12g} = Ic/Ib: the state is on the SAM/LAM separatrix "
                             "and has no precession or rotation period")
    mode = tf.mode_of(x, moments)
    p_phi, p_psi = tf.periods(x, moments, m_abs)
    r_bn = Rotation.from_quat(np.r_[qa[1:], qa[0]])
    r_pn = r_bn * Rotation.from_matrix(V)
    l_n = r_pn.apply(l_p)
    l_hat = l_n / m_abs
    r_pl = Rotation.from_matrix(_l_frame(l_hat).T) * r_pn
    if mode == tf.LAM:  # reference axis a: cyclic relabelling (b, c, a) keeps the frame right-handed
        r_pl = r_pl * Rotation.from_matrix(np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0]]))
    with np.errstate(all="ignore"):
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # gimbal lock at theta = 0
            euler = tuple(float(a) for a in r_pl.as_euler("ZXZ"))
    apparent = (1.0 / abs(1.0 / p_phi - 1.0 / p_psi) if mode == tf.SAM
                else 1.0 / (1.0 / p_phi + 1.0 / p_psi))
    return SpinParameters(p_phi=p_phi, p_psi=p_psi, energy_ratio=x, mode=mode,
                          pole_radec=lon_lat(l_hat),
                          pole_ecliptic=lon_lat(ECLIPTIC_TO_EQUATORIAL.inv().apply(l_hat)),
                          angular_momentum=l_n, nutation_range=tf.nutation_range(x, moments),
                          euler=euler, apparent_period=apparent)
