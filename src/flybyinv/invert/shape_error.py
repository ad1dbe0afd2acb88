"""Shape-model registration error as consider parameters (issue 8 item 5).

The observed reference point and body axes come from registering a shape model to the data
(radar delay-Doppler images, lightcurves). The model frame M is tied to the true body frame B by
an uncertain similarity transform ``x_B = (1 + s) Rot(theta) x_M + d``:

* ``s`` — the model's scale factor error (dimensionless);
* ``theta`` (3) — small rotation angles (rad, rotation vector of M's axes in B);
* ``d`` (3) — registration offset of the model's origin (the tracked reference point) in B (m).

What the observer then reports (docs/design.md §8, ``R`` = B -> N):

* the reference point is M's origin, at ``d`` in B: ``r_o' = r_o + R d``,
  ``v_o' = v_o + R (omega × d)``;
* the attitude of M's axes: ``R_M = R Rot(theta)``, ``omega_M = Rot(theta)^T omega``;
* the scale does not move the origin or turn the axes: it enters only what is stated in model
  units — a length estimated in M is ``x / (1 + s)``, so a quantity of length power ``k``
  (offset: 1; inertia ratios: 0) has ``dx/ds = -k x``.

A registration offset is exactly aliased with the centre-of-mass offset (``dc/dd = -I``) and a
misregistered frame turns the estimates (``dc/dtheta = [c]x``); no amount of tracking removes
either. Consider analysis (e.g. Tapley, Schutz & Born 2004, Sec. 6.3): with the sensitivity
``S = dx/dp`` (central differences of the estimator itself on transformed observations, so any
estimator that returns a vector and a formal covariance works) and the prior ``P = diag(sigma^2)``
of ``p = (s, theta, d)``::

    C_consider = S P S^T,        C_total = C_formal + C_consider.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import EstimationError

CONSIDER_NAMES = ("scale", "theta_x", "theta_y", "theta_z", "d_x", "d_y", "d_z")
"""The seven consider parameters: scale factor, rotation angles (rad), offset in B (m)."""


@dataclass(frozen=True, slots=True)
class ShapeModelPrior:
    """Prior 1-sigma of the registration errors.

    Defaults (assumptions, to be replaced by the shape modeller's numbers): scale 1 %; 1 deg
    per axis of frame orientation; 5 m per component of registration offset (below the
    7.5 m range resolution of 1-microsecond radar delay cells).

    Parameters
    ----------
    scale : float
        1-sigma of ``s`` (dimensionless).
    rotation_rad : float
        1-sigma of each rotation angle (rad).
    offset_m : float
        1-sigma of each offset component (m, B).
    """

    scale: float = 0.01
    rotation_rad: float = math.radians(1.0)
    offset_m: float = 5.0

    def __post_init__(self):
        for name in ("scale", "rotation_rad", "offset_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v >= 0):
                raise EstimationError(f"`{name}` of ShapeModelPrior must be a finite number "
                                      f">= 0, got {v!r}")

    @property
    def sigma(self) -> np.ndarray:
        """(7,) prior 1-sigma in the order of :data:`CONSIDER_NAMES`."""
        return np.r_[self.scale, [self.rotation_rad] * 3, [self.offset_m] * 3]

    @property
    def covariance(self) -> np.ndarray:
        return np.diag(self.sigma ** 2)

    def draw(self, rng) -> np.ndarray:
        """One registration error ``p`` (7,) from the Gaussian prior (``rng``: seed or
        Generator)."""
        return np.random.default_rng(rng).standard_normal(7) * self.sigma

    def to_dict(self) -> dict:
        return {"names": list(CONSIDER_NAMES), "sigma": self.sigma.tolist(),
                "units": ["1", "rad", "rad", "rad", "m", "m", "m"]}


def registered(obs, p):
    """``obs`` as reported through a shape model misregistered by ``p`` (module docstring).

    ``obs``: :class:`~flybyinv.observe.Observations` (or any frozen dataclass with ``r_o``,
    ``v_o``, ``q`` scalar-first B -> N, ``omega`` in B). The scale ``p[0]`` does not change the
    observations (it is applied to the estimates, :func:`consider_analysis`). Sigmas are kept.
    """
    p = np.asarray(p, dtype=float)
    if p.shape != (7,) or not np.all(np.isfinite(p)):
        raise EstimationError(f"`p` must be 7 finite registration errors {CONSIDER_NAMES}, "
                              f"got {p!r}")
    theta, d = p[1:4], p[4:7]
    rot_b = Rotation.from_quat(np.asarray(obs.q)[:, [1, 2, 3, 0]])       # B -> N
    turn = Rotation.from_rotvec(theta)                                    # M -> B
    q_m = (rot_b * turn).as_quat()[:, [3, 0, 1, 2]]
    q_m *= np.sign(np.einsum("ij,ij->i", q_m, obs.q))[:, None]            # keep the sign branch
    omega = np.array(obs.omega, dtype=float)   # a writable copy (scipy needs one)
    return dataclasses.replace(obs, r_o=obs.r_o + rot_b.apply(d),
                               v_o=obs.v_o + rot_b.apply(np.cross(omega, d)), q=q_m,
                               omega=turn.inv().apply(omega))


@dataclass(frozen=True)
class ConsiderResult:
    """Effect of the shape-model error on one estimate vector.

    Attributes
    ----------
    names : tuple of str
        The estimate's components.
    x : ndarray (m,)
        The estimate from the observations as given.
    sensitivity : ndarray (m, 7)
        ``dx/dp`` (columns :data:`CONSIDER_NAMES`).
    prior : ShapeModelPrior
    formal_covariance, consider_covariance, total_covariance : ndarray (m, m)
    """

    names: tuple
    x: np.ndarray
    sensitivity: np.ndarray
    prior: ShapeModelPrior
    formal_covariance: np.ndarray
    consider_covariance: np.ndarray

    @property
    def total_covariance(self) -> np.ndarray:
        return self.formal_covariance + self.consider_covariance

    @property
    def formal_sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.formal_covariance))

    @property
    def consider_sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.consider_covariance))

    @property
    def total_sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.total_covariance))

    def contributions(self) -> dict:
        """1-sigma of each estimate component from each consider group alone (scale, rotation,
        offset), ``{group: (m,)}``."""
        groups = {"scale": [0], "rotation": [1, 2, 3], "offset": [4, 5, 6]}
        s2 = self.prior.sigma ** 2
        return {g: np.sqrt((self.sensitivity[:, j] ** 2 * s2[j]).sum(axis=1))
                for g, j in groups.items()}

    def to_dict(self) -> dict:
        return {"names": list(self.names), "x": self.x.tolist(), "prior": self.prior.to_dict(),
                "sensitivity": self.sensitivity.tolist(),
                "formal_sigma": self.formal_sigma.tolist(),
                "consider_sigma": self.consider_sigma.tolist(),
                "total_sigma": self.total_sigma.tolist(),
                "contributions_sigma": {k: v.tolist() for k, v in self.contributions().items()}}


def consider_analysis(estimate: Callable, obs, prior: ShapeModelPrior | None = None, *,
                      length_power=None, names=None, step=None) -> ConsiderResult:
    """Consider covariance of an estimator's output for the shape-model registration error.

    Parameters
    ----------
    estimate : callable
        ``estimate(obs) -> (x (m,), formal covariance (m, m))``, e.g. a wrapper of
        :func:`~flybyinv.invert.invert_com_offset` returning ``(est.x, est.covariance)``.
        It must be deterministic (same data, same answer: seed a stochastic estimator).
    obs : Observations
        The data as registered with the nominal model.
    prior : ShapeModelPrior, optional
        Default :class:`ShapeModelPrior()`.
    length_power : array (m,), optional
        Length power ``k`` of each component (offset in m: 1; ratios: 0); default 0 (no scale
        effect).
    names : tuple of str, optional
    step : array (7,), optional
        Central-difference steps of ``p``; default the prior sigmas (the estimators are smooth
        in ``p`` over the prior: the offset's and the frame's effects are linear and quadratic in
        ``theta``, whose second-order terms cancel in central differences). A zero-sigma
        parameter gets a zero column.

    Returns
    -------
    ConsiderResult
    """
    prior = ShapeModelPrior() if prior is None else prior
    if not isinstance(prior, ShapeModelPrior):
        raise EstimationError(f"`prior` must be a ShapeModelPrior, got {type(prior).__name__}")
    x0, cov0 = estimate(obs)
    x0 = np.asarray(x0, dtype=float)
    m = x0.size
    cov0 = np.full((m, m), np.nan) if cov0 is None else np.asarray(cov0, dtype=float)
    k = np.zeros(m) if length_power is None else np.asarray(length_power, dtype=float)
    if k.shape != (m,):
        raise EstimationError(f"`length_power` must have one entry per estimate component "
                              f"({m}), got shape {k.shape}")
    h = prior.sigma if step is None else np.asarray(step, dtype=float)
    if h.shape != (7,) or np.any(~np.isfinite(h)) or np.any(h < 0):
        raise EstimationError(f"`step` must be 7 finite steps >= 0, got {step!r}")
    S = np.zeros((m, 7))
    S[:, 0] = -k * x0                                         # x_M = x / (1 + s)^k
    for j in range(1, 7):
        if h[j] == 0:
            continue
        e = np.zeros(7)
        e[j] = h[j]
        xp = np.asarray(estimate(registered(obs, e))[0], dtype=float)
        xm = np.asarray(estimate(registered(obs, -e))[0], dtype=float)
        S[:, j] = (xp - xm) / (2.0 * h[j])
    C = S @ prior.covariance @ S.T
    return ConsiderResult(tuple(names) if names is not None else tuple(f"x{i}" for i in range(m)),
                          x0, S, prior, cov0, C)


def apply_scale(x, p, length_power) -> np.ndarray:
    """The estimate stated in the misregistered model's units: ``x / (1 + s)^k``."""
    return np.asarray(x, dtype=float) / (1.0 + float(p[0])) ** np.asarray(length_power, float)
