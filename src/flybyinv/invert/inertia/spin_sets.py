"""Spin-only fit in AIME's parameters, conventions and likelihood, or flybyinv's (issue 18).

The same data and forward model as :mod:`flybyinv.invert.inertia.spin_only` (the inertial spin
vector; the attitude arc of :class:`flybyinv.invert.attitude.AttitudeArc`, Euler's equation with
the degree-2/3 tidal torque along a Kepler orbit), with the unknowns written as Dinsmore & de Wit
(2022, AIME) write them and with the choices each code makes named as options:

``parameters``
    ``"aime"`` -- ``gamma0, K22, K20, ReK33, ImK33, ReK32, ImK32, ReK31, ImK31, K30`` (AIME's
    ten, Sec. 2.3), the initial spin ``spin0`` known; ``"aime-k2"`` -- ``gamma0, K22, K20`` with
    the ``K3m`` held (torque degree 2 when they are zero); ``"full"`` -- AIME's ten plus the
    initial pole (two tilts ``pole_t1, pole_t2``, rad, about ``spin0`` on the axes
    :func:`tangent_axes`) and rate (``rate_rel = |omega0| / |spin0| - 1``): flybyinv's 13.
``convention`` (``gamma0``)
    ``"aime"`` -- the third z-y-z Euler angle, ``M = Rz(alpha) Ry(beta) Rz(gamma0)`` from the
    pole's frame (:func:`flybyinv.invert.common.aime.aime_attitude`); ``"perigee"`` -- the roll of
    body x from the perigee direction projected on the spin plane
    (:func:`flybyinv.invert.inertia.spin_only.reference_attitude`; AIME's pi/8 is 130.93 deg in it
    on the reference geometry).
``pole_likelihood``
    ``"aime"`` -- AIME's Eq. (log-likelihood): the pole angle over ``sigma_theta`` (each
    transverse component weighted by ``sigma_theta``); ``"noise"`` -- the components' own
    variance ``sigma_theta^2 / 2`` of the noise model (flybyinv's default in ``spin_only``).
``prior`` (:class:`SpinPrior`)
    A Gaussian prior on the initial pole (``pole_sigma``, rad, isotropic) and rate
    (``rate_sigma_rel``), centred on ``spin0``: residual rows ``t1/sigma, t2/sigma,
    rate_rel/sigma``. As the sigmas go to 0 the ``full`` set's covariance of AIME's ten tends
    to the ``aime`` set's (tested).

The map ``theta -> (phi0, omega0, ratios, u)`` of the native problem is smooth and cheap; its
Jacobian is taken by central differences (steps 1e-6 rad, 1e-7 in the K's: truncation ~1e-12,
far below the ~1e-8 relative precision a covariance needs), the propagation's by its
variational equations. ``K22, K20 -> ratios`` and ``K3m -> u`` are
:func:`flybyinv.invert.common.aime.ratios_from_k2` and :func:`~flybyinv.invert.common.aime.u_from_k3`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from ...core.rotation import quats_to_matrices
from ...errors import EstimationError
from ..attitude import AttitudeArc
from ..common.aime import AIME_K3_ORDER, aime_attitude, ratios_from_k2, u_from_k3
from .batch import _normal_inverse
from .spin_only import _perigee_direction, _Problem, reference_attitude

AIME10 = ("gamma0", "K22", "K20") + AIME_K3_ORDER
PARAMETER_SETS = {"aime": AIME10, "aime-k2": AIME10[:3],
                  "full": AIME10 + ("pole_t1", "pole_t2", "rate_rel")}
CONVENTIONS = ("aime", "perigee")
POLE_LIKELIHOODS = ("aime", "noise")
AIME_BOUNDS = {"gamma0": (-math.pi / 4, math.pi / 4), "K3": (-1.0, 1.0)}
"""AIME's flat-prior support (Sec. 2.3 and Eq. parameter-bounds): ``|gamma0| < pi/4``,
``-1/4 <= K20 <= 0``, ``|K22| <= |K20| / 2``, ``|K3m| < 1``."""


def _choice(name, value, allowed):
    if value not in allowed:
        raise EstimationError(f"`{name}` must be one of {', '.join(map(repr, allowed))}, got "
                              f"{value!r}")
    return value


@dataclass(frozen=True)
class SpinPrior:
    """Gaussian prior on the initial spin: pole (rad, isotropic 1-sigma of the tilt) and
    relative rate (1-sigma of ``|omega0| / |spin0| - 1``), centred on the known ``spin0``."""

    pole_sigma: float
    rate_sigma_rel: float

    def __post_init__(self):
        for name in ("pole_sigma", "rate_sigma_rel"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) \
                    or not math.isfinite(v) or v <= 0:
                raise EstimationError(f"`{name}` of the spin prior must be a finite number > 0,"
                                      f" got {v!r}")


def tangent_axes(s) -> np.ndarray:
    """(2, 3) unit axes perpendicular to the unit vector ``s`` (``e1 = s x ref``, ``e2 = s x e1``,
    ``ref`` = x unless ``s`` is within 26 deg of it, then y)."""
    s = np.asarray(s, float) / np.linalg.norm(s)
    ref = np.array([1.0, 0, 0]) if abs(s[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = np.cross(s, ref)
    e1 /= np.linalg.norm(e1)
    return np.stack([e1, np.cross(s, e1)])


class SpinModel:
    """Whitened residuals, Jacobian and log-likelihood of spin-only data in ``theta``.

    Parameters
    ----------
    obs : SpinObservations
    spin0 : (3,) array
        Known (``aime``) or prior-centre (``full``) initial spin in N (rad/s).
    parameters, convention, pole_likelihood, prior
        Module docstring.
    k3_fixed : (7,) array, optional
        ``K3m`` held in ``aime-k2`` (AIME's order; default zeros).
    a_aime : float
        AIME's length ``a`` (m).
    max_step : float
        RK4 step (s).
    """

    def __init__(self, obs, spin0, *, parameters="aime", convention="aime",
                 pole_likelihood="aime", prior=None, k3_fixed=None, a_aime=1000.0,
                 max_step=60.0):
        self.parameters = _choice("parameters", parameters, tuple(PARAMETER_SETS))
        self.convention = _choice("convention", convention, CONVENTIONS)
        self.pole_likelihood = _choice("pole_likelihood", pole_likelihood, POLE_LIKELIHOODS)
        if prior is not None and not isinstance(prior, SpinPrior):
            raise EstimationError(f"`prior` must be a SpinPrior, got {prior!r}")
        if prior is not None and parameters != "full":
            raise EstimationError("`prior` applies to `parameters`='full' only (the other sets "
                                  "hold the initial spin known)")
        s0 = np.asarray(spin0, dtype=float)
        if s0.shape != (3,) or not np.all(np.isfinite(s0)) or np.linalg.norm(s0) <= 0:
            raise EstimationError(f"`spin0` must be a finite non-zero (3,) spin in N (rad/s), "
                                  f"got {spin0!r}")
        self.names = PARAMETER_SETS[parameters]
        self.prior = prior
        self.rate0 = float(np.linalg.norm(s0))
        self.s0 = s0 / self.rate0
        self.axes = tangent_axes(self.s0)
        self.a = float(a_aime)
        self.k3_fixed = np.zeros(7) if k3_fixed is None else np.asarray(k3_fixed, float)
        r0, v0, t0 = obs.ephemeris
        self.x_perigee = _perigee_direction(np.asarray(r0, float), np.asarray(v0, float),
                                            obs.gm)
        self.arc = AttitudeArc(np.asarray(obs.t, float), (np.asarray(r0, float),
                                                          np.asarray(v0, float), float(t0)),
                               obs.gm, max_step=max_step)
        self.q_ref = self.attitude(self.s0, 0.0)
        self.n_m = 0 if parameters == "aime-k2" and not np.any(self.k3_fixed) else 7
        cols = np.array([0, 1, 2, 5, 6, 7, *range(11, 11 + self.n_m)])
        self.prob = _Problem(obs, self.arc, cols, True, self.n_m, self.q_ref)
        self.prob.s_perp = (max(obs.sigma_theta, 1e-12)
                            * (1.0 if pole_likelihood == "aime" else 1 / math.sqrt(2.0)))
        self.n_data = 3 * np.asarray(obs.t).size
        self.ncalls = 0

    def attitude(self, s, gamma) -> np.ndarray:
        """q0 (scalar first, B -> N) with body z along ``s`` and roll ``gamma``."""
        if self.convention == "aime":
            return aime_attitude(s, gamma)
        return reference_attitude(s, self.x_perigee, gamma)

    def split(self, theta):
        """``(gamma0, K22, K20, K3 (7), tilt (2), rate_rel)`` of a parameter vector."""
        th = np.asarray(theta, float)
        k3 = th[3:10] if th.size >= 10 else self.k3_fixed
        tilt = th[10:12] if th.size == 13 else np.zeros(2)
        rate = th[12] if th.size == 13 else 0.0
        return th[0], th[1], th[2], k3, tilt, rate

    def native(self, theta) -> np.ndarray:
        """The native parameters ``[phi0 (3), omega0_z, Iyy/Ixx, Izz/Ixx, u (n_m)]``."""
        g, k22, k20, k3, tilt, rate = self.split(theta)
        s = Rotation.from_rotvec(tilt @ self.axes).apply(self.s0)
        q0 = self.attitude(s, g)
        qr = self.q_ref
        d = (Rotation.from_quat([qr[1], qr[2], qr[3], qr[0]]).inv()
             * Rotation.from_quat([q0[1], q0[2], q0[3], q0[0]]))
        u = u_from_k3(k3, k22, k20, self.a) if self.n_m else np.zeros(0)
        return np.r_[d.as_rotvec(), self.rate0 * (1.0 + rate), ratios_from_k2(k22, k20), u]

    def _dnative(self, theta) -> np.ndarray:
        th = np.asarray(theta, float)
        steps = np.where(np.arange(th.size) < 1, 1e-6, 1e-7)
        if th.size == 13:
            steps[10:] = 1e-6
        cols = []
        for i, h in enumerate(steps):
            e = np.zeros(th.size)
            e[i] = h
            cols.append((self.native(th + e) - self.native(th - e)) / (2 * h))
        return np.column_stack(cols)

    def _prior_rows(self, theta):
        if self.prior is None:
            return np.zeros(0), np.zeros((0, len(self.names)))
        th = np.asarray(theta, float)
        r = np.r_[th[10:12] / self.prior.pole_sigma, th[12] / self.prior.rate_sigma_rel]
        J = np.zeros((3, th.size))
        J[0, 10] = J[1, 11] = 1.0 / self.prior.pole_sigma
        J[2, 12] = 1.0 / self.prior.rate_sigma_rel
        return r, J

    def residuals(self, theta) -> np.ndarray:
        """Whitened residuals (data rows, then prior rows)."""
        white, _, _ = self.prob.evaluate(self.native(theta))
        self.ncalls += 1
        return np.r_[white.ravel(), self._prior_rows(theta)[0]]

    def jacobian(self, theta) -> np.ndarray:
        """d residuals / d theta (variational equations x the map's differences)."""
        _, J, _ = self.prob.evaluate(self.native(theta))
        return np.vstack([J @ self._dnative(theta), self._prior_rows(theta)[1]])

    def fisher(self, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Covariance ``(J^T J)^-1`` at ``theta``, the relative singular values, and a mask of
        the parameters in an unobservable direction (singular value < 1e-10: sigma infinite;
        e.g. gamma0 of a body symmetric about its spin axis, AIME's symmetric case)."""
        J = self.jacobian(theta)
        cov, sv, _ = _normal_inverse(J)
        scale = np.linalg.norm(J, axis=0)
        scale[scale == 0] = 1.0
        _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
        null = np.abs(Vt[s <= 1e-10 * s[0]]) > 1e-3
        null = np.any(null, axis=0) if null.size else np.zeros(J.shape[1], bool)
        # a sigma wider than the parameter's physical range is no constraint either (a
        # near-zero column rescaled to unit norm hides from the singular values)
        width = {"gamma0": math.pi / 2, "K22": 0.25, "K20": 0.25, "pole_t1": math.pi,
                 "pole_t2": math.pi, "rate_rel": 1.0}
        sig = np.sqrt(np.clip(np.diag(cov), 0, None))
        null |= np.array([sig[i] > width.get(n, 2.0) for i, n in enumerate(self.names)])
        return cov, sv, null

    def log_likelihood(self, theta) -> float:
        """``-1/2 |r|^2`` from one propagation without sensitivities (the samplers' call)."""
        p = self.native(theta)
        from ...core.rotation import quat_multiply, rotvec_to_quat

        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(p[0:3])))
        w0 = np.array([0.0, 0.0, p[3]])
        ratios = np.array([p[4], p[5], 0.0, 0.0, 0.0])
        q, w, _ = self.arc.propagate(q0, w0, ratios, p[6:6 + self.n_m] if self.n_m else None,
                                     np.zeros((6, 0)), sens=False)
        self.ncalls += 1
        R = quats_to_matrices(np.ascontiguousarray(q))
        w_n = np.einsum("nij,nj->ni", R, w)
        rate = np.linalg.norm(w_n, axis=1)
        s_m = w_n / rate[:, None]
        pr = self.prob
        r_rate = (pr.log_rate - np.log(rate)) / pr.s_par
        r_dir = np.einsum("nkj,nj->nk", pr.E, np.cross(s_m, pr.s_obs)) / pr.s_perp
        chi2 = float(r_rate @ r_rate + np.sum(r_dir * r_dir))
        pri = self._prior_rows(theta)[0]
        return -0.5 * (chi2 + float(pri @ pri))

    def in_support(self, theta) -> bool:
        """AIME's flat-prior support (:data:`AIME_BOUNDS`)."""
        g, k22, k20, k3, _, _ = self.split(theta)
        lo, hi = AIME_BOUNDS["gamma0"]
        return bool(lo < g < hi and -0.25 <= k20 <= 0 and abs(k22) <= abs(k20) / 2
                    and np.all(np.abs(k3) < 1))

    def log_posterior(self, theta) -> float:
        """Log-likelihood within AIME's flat-prior support, ``-inf`` outside."""
        return self.log_likelihood(theta) if self.in_support(theta) else -np.inf


@dataclass(frozen=True)
class SpinFit:
    """Result of :func:`fit_spin`: ``x`` (``names``), ``covariance``, ``sigma`` (dict by name),
    ``status`` (1 converged, 3 budget reached, < 0 failed or a sampler not converged: ``message``),
    ``chi2``, ``n_data``, ``posterior`` (:class:`flybyinv.invert.common.posterior.Posterior` with
    ``method`` "mcmc"/"nested") and ``meta`` (the options)."""

    names: tuple
    x: np.ndarray
    covariance: np.ndarray
    sigma: dict
    status: int
    message: str
    chi2: float
    n_data: int
    nfev: int
    wall_time: float
    posterior: object = None
    meta: dict = field(default_factory=dict)

    @property
    def success(self) -> bool:
        return self.status > 0


def fit_spin(obs, spin0, start, *, parameters="aime", convention="aime", pole_likelihood="aime",
             prior=None, k3_fixed=None, a_aime=1000.0, max_step=60.0, max_nfev=30,
             method="lsq", rng=None, sampler_options=None, fisher_only=False) -> SpinFit:
    """Fit spin-only data in a named parameter set (module docstring), optionally sample.

    Parameters
    ----------
    obs : SpinObservations
    spin0 : (3,)
        Known / prior initial spin (rad/s, N).
    start : dict or array
        Starting ``theta`` (names of the set; missing K3m and spin terms default to 0). The LM
        fit is local: start it from a search (``invert_spin_only``'s gamma0 grid) or the truth.
    method : {"lsq", "mcmc", "nested"}
        Least squares only, or then sample the posterior from its solution and covariance
        (:mod:`flybyinv.invert.common.posterior`; MCMC within AIME's flat-prior support).
    rng : int or Generator
        Sampler seed (required for "mcmc" / "nested").
    sampler_options : dict, optional
        Passed to the sampler (``tau_factor``, ``max_steps``, ``nlive``, ``box_sigma``, ...).
    fisher_only : bool
        No fit: the covariance at ``start`` (AIME's Fisher width at the truth).
    """
    t_wall = time.perf_counter()
    _choice("method", method, ("lsq", "mcmc", "nested"))
    model = SpinModel(obs, spin0, parameters=parameters, convention=convention,
                      pole_likelihood=pole_likelihood, prior=prior, k3_fixed=k3_fixed,
                      a_aime=a_aime, max_step=max_step)
    names = model.names
    if isinstance(start, dict):
        unknown = set(start) - set(names)
        if unknown:
            raise EstimationError(f"`start` names {sorted(unknown)} not in the "
                                  f"'{parameters}' set {names}")
        x0 = np.array([float(start.get(n, 0.0)) for n in names])
    else:
        x0 = np.asarray(start, dtype=float)
        if x0.shape != (len(names),):
            raise EstimationError(f"`start` must have {len(names)} values ({names}), got "
                                  f"shape {x0.shape}")
    status, nfev, msg = 1, 0, "Fisher matrix at the given parameters (no fit)"
    x = x0
    if not fisher_only:
        res = least_squares(model.residuals, x0, jac=model.jacobian, method="lm",
                            max_nfev=max_nfev, xtol=1e-12, ftol=1e-14, gtol=1e-14,
                            x_scale="jac")
        x, nfev = res.x, int(res.nfev)
        status = 1 if res.status > 0 else 3
        msg = "converged: least squares (LM)" if status == 1 else \
            "maximum number of function evaluations reached"
    cov, sv, null = model.fisher(x)
    r = model.residuals(x)
    sig = np.where(null, np.inf, np.sqrt(np.clip(np.diag(cov), 0, None)))
    sigma = dict(zip(names, sig))
    if np.any(null):
        status = -2
        msg = (f"not observable: {', '.join(n for n, b in zip(names, null) if b)} "
               f"unconstrained (singular normal matrix; sigma reported as inf)")
    post = None
    if method != "lsq" and status == -2:
        raise EstimationError(f"cannot sample: {msg}")
    if method != "lsq":
        from ..common.posterior import sample_mcmc, sample_nested

        opts = dict(sampler_options or {})
        if method == "mcmc":
            post = sample_mcmc(model.log_posterior, x, cov, names=names, rng=rng, **opts)
        else:
            post = sample_nested(model.log_likelihood, x, cov, names=names, rng=rng, **opts)
        if not post.success:
            status, msg = -1, f"posterior sampler ({method}) {post.message}"
    meta = {"parameters": parameters, "convention": convention,
            "pole_likelihood": pole_likelihood, "max_step_s": max_step, "a_aime_m": a_aime,
            "prior": None if prior is None else {"pole_sigma_rad": prior.pole_sigma,
                                                 "rate_sigma_rel": prior.rate_sigma_rel},
            "singular_values": sv.tolist(), "likelihood_calls": model.ncalls}
    return SpinFit(names=names, x=x, covariance=cov, sigma=sigma, status=status, message=msg,
                   chi2=float(r[:model.n_data] @ r[:model.n_data]), n_data=model.n_data,
                   nfev=nfev, wall_time=time.perf_counter() - t_wall, posterior=post, meta=meta)
