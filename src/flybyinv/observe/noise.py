"""Observation noise models (docs/design.md §9; paper Sections 2.2 and 3.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.observe.observables import perturb_attitude, relative_sigma
from ..errors import TrackingError

KINDS = ("relative", "absolute")
LEVELS = ("position", "velocity", "attitude", "angular_velocity")
OMEGA_LAWS = ("per-component", "vector-norm", "magnitude", "from-attitude")
"""How the angular-velocity noise was made (:class:`NoiseModel`, ``angular_velocity_law``)."""


@dataclass(frozen=True, slots=True)
class NoiseModel:
    """Gaussian noise levels of the four observables.

    Parameters
    ----------
    position, velocity, angular_velocity : float
        Noise level of the reference-point position ``r_o``, its velocity ``v_o`` and the
        angular velocity ``omega``. With ``kind="relative"`` each Cartesian component of the
        vector ``x`` at a sample gets Gaussian noise of sigma ``level × |x|`` (``|x|`` of the true
        value at that sample; dimensionless level). With ``kind="absolute"`` the sigma is the
        level itself in SI units: m, m/s and rad/s.
    attitude : float
        Attitude noise (rad), for both kinds: the observed quaternion is
        ``q_obs = q ⊗ dq(e)``, where the error rotation vector ``e`` **in the body frame B** has
        independent Gaussian components of sigma ``attitude``; ``R(q_obs) = R(q) R(dq)``. The
        result is renormalised to unit norm.
    kind : {"relative", "absolute"}
        How ``position``, ``velocity`` and ``angular_velocity`` are read (see above).
    name : str
        Label recorded in the observations' metadata.
    angular_velocity_law : {"per-component", "vector-norm", "magnitude", "from-attitude"}
        How the omega noise was made; the paper (Sec. 3.3, "relative noise ... 1e-7") does not
        say, and its Fig. 10 depends on it (``docs/method-notes.md``, "Fig. 10 readings").
        With ``s`` the level read as above (``level × |omega|`` for relative noise):
        ``"per-component"`` (docs/design.md §9, the default): each component gets sigma ``s``;
        ``"vector-norm"``: the error *vector* has RMS length ``s`` (sigma ``s / sqrt(3)`` per
        component); ``"magnitude"``: only the norm is noisy, ``omega (1 + s z / |omega|)``
        with one standard normal ``z`` per sample (the direction exact); ``"from-attitude"``:
        omega was not measured but differenced from the noisy attitude, so its error is the
        central difference of the attitude error ``e`` (one-sided at the ends): ``d omega_k =
        (e_{k+1} - e_{k-1}) / (2 h)``, sigma ``attitude / (sqrt(2) h)`` per component (first
        order in ``e``; the truncation error of differencing the true attitude, about
        ``(|omega| h)^2 / 6`` relative, is left out); ``angular_velocity`` must then be 0. This is a
        property of how the data were made, not of an estimator: it lives here and in the
        observations' record (:meth:`to_dict`).

    Raises
    ------
    TypeError
        A level that is not a number, or a ``name`` that is not a string.
    ValueError
        A level that is not finite and >= 0 (the message names the field), or an unknown
        ``kind``.

    Examples
    --------
    >>> noise = NoiseModel.paper_baseline()
    >>> noise.position, noise.attitude, noise.kind
    (1e-07, 0.0001, 'relative')
    >>> NoiseModel(position=1e-10, velocity=1e-9, name="fig12b").is_none
    False
    """

    position: float = 0.0
    velocity: float = 0.0
    attitude: float = 0.0
    angular_velocity: float = 0.0
    kind: str = "relative"
    name: str = "custom"
    angular_velocity_law: str = "per-component"

    def __post_init__(self):
        for field_name in LEVELS:
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                                 np.integer)):
                raise TypeError(f"`{field_name}` must be a number, got {value!r}")
            value = float(value)
            if not math.isfinite(value) or value < 0.0:
                raise ValueError(f"`{field_name}` must be finite and >= 0, got {value!r}")
            object.__setattr__(self, field_name, value)
        if self.kind not in KINDS:
            raise ValueError(f"`kind` must be one of {KINDS}, got {self.kind!r}")
        if not isinstance(self.name, str):
            raise TypeError(f"`name` must be a string, got {self.name!r}")
        if self.angular_velocity_law not in OMEGA_LAWS:
            raise ValueError(f"`angular_velocity_law` must be one of {OMEGA_LAWS}, got "
                             f"{self.angular_velocity_law!r}")
        if self.angular_velocity_law == "from-attitude" and self.angular_velocity > 0:
            raise ValueError("`angular_velocity` must be 0 with angular_velocity_law="
                             "'from-attitude' (omega's noise is then the differenced attitude "
                             f"noise), got {self.angular_velocity!r}")

    @classmethod
    def paper_baseline(cls) -> NoiseModel:
        """The paper's baseline (Section 3.3): relative 1e-7 on position, velocity and angular
        velocity, 1e-4 rad on attitude."""
        return cls(position=1e-7, velocity=1e-7, attitude=1e-4, angular_velocity=1e-7,
                   kind="relative", name="paper_baseline")

    @classmethod
    def none(cls) -> NoiseModel:
        """No noise: observations equal the true states (all sigmas zero)."""
        return cls(kind="relative", name="none")

    @property
    def is_none(self) -> bool:
        """True when every level is zero."""
        return all(getattr(self, f) == 0.0 for f in LEVELS)

    def to_dict(self) -> dict:
        """Plain dict ``{name, kind, position, velocity, attitude, angular_velocity,
        angular_velocity_law}`` (a record without the law, written before it existed, reads as
        ``"per-component"``)."""
        out = {"name": self.name, "kind": self.kind}
        out.update({f: getattr(self, f) for f in LEVELS})
        out["angular_velocity_law"] = self.angular_velocity_law
        return out

    def scaled(self, factor: float) -> NoiseModel:
        """Every level times ``factor`` (e.g. the paper's ``paper-baseline*10``)."""
        return NoiseModel(**{f: getattr(self, f) * float(factor) for f in LEVELS}, kind=self.kind,
                          name=f"{self.name}*{float(factor):g}",
                          angular_velocity_law=self.angular_velocity_law)

    @classmethod
    def from_dict(cls, d: dict) -> NoiseModel:
        """Inverse of :meth:`to_dict` (unknown keys raise ``ValueError`` naming them)."""
        unknown = set(d) - set(LEVELS) - {"name", "kind", "angular_velocity_law"}
        if unknown:
            raise ValueError(f"`noise` has unknown key(s) {sorted(unknown)}; "
                             f"allowed: name, kind, {', '.join(LEVELS)}, angular_velocity_law")
        return cls(**d)


@dataclass(frozen=True, slots=True)
class TrackNoise:
    """Gaussian noise in absolute units, resolved along the station's line of sight (LOS).

    ``range_m``: along the LOS (m); ``sky_angle_arcsec``: each of the two plane-of-sky angles
    (arcsec), i.e. ``distance x angle`` across the LOS; ``range_rate_mm_s``: LOS velocity (mm/s);
    ``sky_rate_arcsec_s``: plane-of-sky angular rate (arcsec/s) across the LOS, default
    ``sqrt(2) x sky_angle / cadence`` (two astrometric positions differenced);
    ``attitude_rad``: body-frame rotation-vector error per axis (rad, as NoiseModel);
    ``omega_rad_s``: per component of omega (rad/s). The observations hold the full per-sample
    covariance of ``r_o`` and ``v_o`` in N (``sigma_r``/``sigma_v`` its marginals, ``corr_r``/
    ``corr_v`` the correlations), which every estimator whitens with
    (:func:`flybyinv.observe.whitening.whiteners`).
    """

    range_m: float = 0.0
    sky_angle_arcsec: float = 0.0
    range_rate_mm_s: float = 0.0
    sky_rate_arcsec_s: float | None = None
    attitude_rad: float = 0.0
    omega_rad_s: float = 0.0

    def __post_init__(self):
        for name in ("range_m", "sky_angle_arcsec", "range_rate_mm_s", "sky_rate_arcsec_s",
                     "attitude_rad", "omega_rad_s"):
            value = getattr(self, name)
            if value is None and name == "sky_rate_arcsec_s":
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise TrackingError(f"`{name}` must be a finite number >= 0, got {value!r}")

    @property
    def is_none(self) -> bool:
        """True when every level is zero."""
        return all(not getattr(self, k) for k in self.__slots__)

    def scaled(self, factor: float) -> TrackNoise:
        """Every level times ``factor`` (> 0)."""
        return TrackNoise(**{k: (None if getattr(self, k) is None else getattr(self, k) * factor)
                             for k in self.__slots__})

    def to_dict(self) -> dict:
        return {"kind": "line-of-sight", **{k: getattr(self, k) for k in self.__slots__}}


@dataclass(frozen=True, slots=True)
class InstrumentNoise:
    """Gaussian noise of measurements in the instruments' own units (issue 17).

    ``delay_us``: 1-sigma of a radar round-trip delay (microseconds); ``doppler_hz``: of a
    Doppler shift (Hz at the transmit frequency); ``arcsec``: of each optical coordinate,
    ``RA cos(Dec)`` and ``Dec`` (arcsec, independent); ``night_arcsec``: 1-sigma of an error
    common to all positions of one observatory in one night (per coordinate; catalogue zones,
    timing and refraction systematics), which correlates the positions of that night:
    ``C = arcsec^2 I + night_arcsec^2 1 1^T`` per coordinate (0: independent positions).
    ``mag``: of a photometric magnitude (mag); ``night_mag``: of a zero point common to one
    observatory's night (mag; relative photometry: a large value frees each night's zero point);
    ``px``: of each pixel coordinate of an imaged landmark (px). A level of 0 means that kind is
    noise-free. The photometry and imaging levels enter the record (:meth:`to_dict`) only when
    set, so the records of radar and astrometry read as before.
    """

    delay_us: float = 0.0
    doppler_hz: float = 0.0
    arcsec: float = 0.0
    night_arcsec: float = 0.0
    name: str = "instrument"
    mag: float = 0.0
    night_mag: float = 0.0
    px: float = 0.0

    def __post_init__(self):
        for key in ("delay_us", "doppler_hz", "arcsec", "night_arcsec", "mag", "night_mag",
                    "px"):
            value = getattr(self, key)
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value) and value >= 0):
                raise TrackingError(f"`{key}` must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, key, float(value))

    @property
    def is_none(self) -> bool:
        """True when every level is zero."""
        return not (self.delay_us or self.doppler_hz or self.arcsec or self.night_arcsec
                    or self.mag or self.night_mag or self.px)

    @property
    def kind(self) -> str:
        return "instrument"

    def scaled(self, factor: float) -> InstrumentNoise:
        """Every level times ``factor``."""
        f = float(factor)
        return InstrumentNoise(self.delay_us * f, self.doppler_hz * f, self.arcsec * f,
                               self.night_arcsec * f, self.name, self.mag * f,
                               self.night_mag * f, self.px * f)

    def to_dict(self) -> dict:
        out = {"kind": "instrument", "name": self.name, "delay_us": self.delay_us,
               "doppler_hz": self.doppler_hz, "arcsec": self.arcsec,
               "night_arcsec": self.night_arcsec}
        out.update({k: getattr(self, k) for k in ("mag", "night_mag", "px") if getattr(self, k)})
        return out


@dataclass(frozen=True)
class MixedNoise:
    """Different noise laws for different observables (tracks merged into one set of data):
    ``parts`` is a tuple of ``(observables (tuple of str), law)`` with ``law`` a
    :class:`NoiseModel` or :class:`TrackNoise`, each observable in at most one part."""

    parts: tuple

    def __post_init__(self):
        seen = []
        parts = []
        for kinds, law in self.parts:
            if not isinstance(law, (NoiseModel, TrackNoise, InstrumentNoise)):
                raise TypeError(f"a MixedNoise part must be a NoiseModel, TrackNoise or "
                                f"InstrumentNoise, got "
                                f"{law!r}")
            kinds = tuple(kinds)
            if set(kinds) & set(seen):
                raise ValueError(f"observables {sorted(set(kinds) & set(seen))} have two noise "
                                 "laws")
            seen.extend(kinds)
            parts.append((kinds, law))
        object.__setattr__(self, "parts", tuple(parts))

    @property
    def is_none(self) -> bool:
        return all(law.is_none for _, law in self.parts)

    @property
    def kind(self) -> str:
        return "mixed"

    def law_of(self, observable: str):
        """The law of one observable (None when no part has it)."""
        return next((law for kinds, law in self.parts if observable in kinds), None)

    def scaled(self, factor: float) -> MixedNoise:
        return MixedNoise(tuple((k, law.scaled(factor)) for k, law in self.parts))

    def to_dict(self) -> dict:
        return {"kind": "mixed", "parts": [{"observables": list(k), "noise": law.to_dict()}
                                           for k, law in self.parts]}


def omega_noise(noise: NoiseModel, omega, s_w, s_a, z_att, z_w, t=None):
    """The angular-velocity error and its per-component 1-sigma under
    ``noise.angular_velocity_law`` (:class:`NoiseModel`).

    ``s_w`` (n, 3): the level read per component (``level × |omega|`` or absolute, rad/s);
    ``s_a`` (n, 3): attitude sigma (rad); ``z_att``, ``z_w`` (n, 3): the standard normals of the
    attitude and of omega; ``t`` (s): the sample times, needed by ``"from-attitude"``.
    Returns ``(d_omega (n, 3), sigma_omega (n, 3))``.
    """
    law = noise.angular_velocity_law
    if law == "per-component":
        return s_w * z_w, s_w
    if law == "vector-norm":
        s = s_w / math.sqrt(3.0)
        return s * z_w, s
    if law == "magnitude":
        norm = np.linalg.norm(omega, axis=1, keepdims=True)
        unit = np.divide(omega, norm, out=np.zeros_like(omega), where=norm > 0)
        return unit * (s_w[:, :1] * z_w[:, :1]), np.abs(unit) * s_w[:, :1]
    if t is None or len(t) < 2:
        raise ValueError("angular_velocity_law='from-attitude' needs the sample times (at "
                         "least 2) to difference the attitude error")
    t = np.asarray(t, dtype=float)
    e = s_a * z_att
    d_omega = np.gradient(e, t, axis=0)  # central inside, one-sided at the two ends
    h = np.diff(t)
    sig = np.empty_like(s_a)
    sig[1:-1] = np.sqrt(s_a[2:] ** 2 + s_a[:-2] ** 2) / (h[1:] + h[:-1])[:, None]
    sig[0] = np.sqrt(s_a[0] ** 2 + s_a[1] ** 2) / h[0]
    sig[-1] = np.sqrt(s_a[-1] ** 2 + s_a[-2] ** 2) / h[-1]
    return d_omega, sig


def omega_noise_kernel(noise: NoiseModel, omega, t):
    """The omega noise of ``noise`` as a moving average of independent Gaussian vectors:
    ``d omega_k = sum_l g_l z_{k+l}``, ``z_k ~ N(0, Sigma_k)`` (what a linear estimator's
    errors-in-variables bias needs; :mod:`flybyinv.invert.inertia.euler_eiv`).

    Returns ``(g (2 L + 1,), Sigma (n, 3, 3))``: ``g = [1]`` and ``Sigma_k`` the per-sample
    covariance for the laws that are white in time (per-component ``s^2 E``, vector-norm
    ``s^2 / 3 E``, magnitude ``s^2 u u^T``, ``u = omega / |omega|``); for "from-attitude"
    ``g = [-1, 0, 1] / (2 h)`` (1/s) on the attitude errors, ``Sigma_k = attitude^2 E``
    (the interior samples' form; the one-sided ends are left out).
    """
    omega = np.asarray(omega, dtype=float)
    n = omega.shape[0]
    law = noise.angular_velocity_law
    if law == "from-attitude":
        h = float(np.min(np.diff(np.asarray(t, dtype=float))))
        return (np.array([-1.0, 0.0, 1.0]) / (2.0 * h),
                np.broadcast_to(noise.attitude ** 2 * np.eye(3), (n, 3, 3)).copy())
    level = (relative_sigma(omega, noise.angular_velocity)[:, 0] if noise.kind == "relative"
             else np.full(n, noise.angular_velocity))
    if law == "magnitude":
        norm = np.linalg.norm(omega, axis=1, keepdims=True)
        u = np.divide(omega, norm, out=np.zeros_like(omega), where=norm > 0)
        return np.ones(1), (level ** 2)[:, None, None] * u[:, :, None] * u[:, None, :]
    var = level ** 2 / (3.0 if law == "vector-norm" else 1.0)
    return np.ones(1), var[:, None, None] * np.eye(3)


def apply_noise(noise: NoiseModel, r_o, v_o, q, omega, rng: np.random.Generator, *, t=None):
    """Draw the noisy observables and their 1-sigma arrays.

    The standard normals are always drawn in one block of shape (4, n, 3) in the fixed order
    position, velocity, attitude, angular velocity, so a seed gives the same noise realisation
    on one observable whether or not the others are switched on (common random numbers for
    sensitivity sweeps such as the paper's Figs. 11–12).

    Parameters
    ----------
    noise : NoiseModel
    r_o, v_o : ndarray, shape (n, 3)
        True reference-point position (m) and velocity (m/s) in N.
    q : ndarray, shape (n, 4)
        True attitude quaternions, B -> N.
    omega : ndarray, shape (n, 3)
        True angular velocity in B (rad/s).
    rng : numpy.random.Generator
    t : ndarray, shape (n,), optional
        Sample times (s); needed by ``angular_velocity_law="from-attitude"`` only.

    Returns
    -------
    values : tuple of ndarray
        Noisy ``(r_o, v_o, q, omega)``.
    sigmas : tuple of ndarray, each shape (n, 3)
        ``(sigma_r, sigma_v, sigma_att, sigma_omega)`` in m, m/s, rad and rad/s.
    """
    n = r_o.shape[0]
    if noise.kind == "relative":
        s_r = relative_sigma(r_o, noise.position)
        s_v = relative_sigma(v_o, noise.velocity)
        s_w = relative_sigma(omega, noise.angular_velocity)
    else:
        s_r = np.full((n, 3), noise.position)
        s_v = np.full((n, 3), noise.velocity)
        s_w = np.full((n, 3), noise.angular_velocity)
    s_a = np.full((n, 3), noise.attitude)
    s_level = s_w  # omega's level per component; its law turns it into the data's sigma
    default_law = noise.angular_velocity_law == "per-component"
    if not default_law:
        s_w = omega_noise(noise, omega, s_level, s_a, np.zeros((n, 3)), np.zeros((n, 3)), t)[1]
    if noise.is_none:
        return (r_o.copy(), v_o.copy(), q.copy(), omega.copy()), (s_r, s_v, s_a, s_w)
    z = rng.standard_normal((4, n, 3))
    r_obs = r_o + s_r * z[0]
    v_obs = v_o + s_v * z[1]
    q_obs = perturb_attitude(q, s_a * z[2]) if noise.attitude > 0.0 else q.copy()
    if default_law:
        w_obs = omega + s_w * z[3]  # as before the law existed: the same numbers
    else:
        w_obs = omega + omega_noise(noise, omega, s_level, s_a, z[2], z[3], t)[0]
    return (r_obs, v_obs, q_obs, w_obs), (s_r, s_v, s_a, s_w)
