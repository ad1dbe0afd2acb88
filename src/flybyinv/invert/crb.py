"""Cramér–Rao bound of the flyby inversion for any scenario (issue 4, item 6).

"How well could *any* unbiased estimator do with this tracking?" For Gaussian observation noise
with known sigmas the Fisher information is ``F = J^T J``, ``J`` the Jacobian of the whitened
noise-free observables with respect to all unknowns, evaluated on the truth; the bound is
``Cov >= F^-1``. Unknowns (all estimated jointly)::

    attitude:  phi0 (3, rad; body-frame rotation of q(t0)), omega0 (3, rad/s, B)
    inertia:   Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx, Iyz/Ixx, [u (7, m): observable degree-3 moments]
    orbit:     r_c(t0) (3, m, N), v_c(t0) (3, m/s, N)
    offset:    c (3, m, B)

Observables and their sensitivities (docs/design.md §6 conventions): attitude and angular velocity from the
variational equations of :mod:`flybyinv.core.invert.attitude_batch` (including the orbit's effect
through the torque); ``r_o = r_c - R c`` and ``v_o = v_c - R (omega × c)`` through the orbit's
state-transition matrix (Kepler, or the truth's own force model — Earth J2, Moon, Sun — with its
variational equations and tidal torques, read from the trajectory through the one observation
record, :class:`~flybyinv.observe.model.ObservationModel`), ``-R`` / ``-R [omega]×`` for ``c``
and ``R [c]× dphi``, ``R [omega × c]× dphi + R [c]× domega`` for the attitude. Sigmas from the noise
law evaluated on the truth (relative noise: ``level × |x|``; line-of-sight noise whitened with its
full covariance, :mod:`flybyinv.observe.whitening`). The truth model's degree-4 torque and coupled
orbit differ from the bound's degree-2/3 torque and point-mass orbit by ~1e-11 relative.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..body.mass_model import RATIO_NAMES
from ..core.rotation import quats_to_matrices
from ..errors import EstimationError, ObservabilityWarning
from ..observe import NoiseModel, observe
from ..observe.measurements import measurement_model
from ..observe.measurements.simulate import true_state
from ..observe.model import ObservationModel
from ..observe.noise_spec import noise_from_spec
from ..observe.whitening import whiten, whiteners
from .attitude import AttitudeArc, right_jacobian
from .common import moments3 as M3
from .common.estimate import _jsonable
from .common.wls import skew
from .orbit import orbit_stm
from .orbit_perturbed import PerturbedOrbit

ORBIT_NAMES = ("r_x(t0)", "r_y(t0)", "r_z(t0)", "v_x(t0)", "v_y(t0)", "v_z(t0)")
COM_NAMES = ("rho_x", "rho_y", "rho_z")
ATTITUDE_NAMES = ("phi0_x", "phi0_y", "phi0_z", "omega0_x", "omega0_y", "omega0_z")


@dataclass(frozen=True)
class CramerRaoBound:
    """Result of :func:`cramer_rao_bound`.

    Attributes
    ----------
    names : tuple of str
        Parameter names, in the order of ``covariance``.
    covariance : ndarray (P, P)
        The bound ``F^-1`` (inf on the diagonal of unobservable directions).
    sigma : ndarray (P,)
        ``sqrt(diag(covariance))``.
    information : ndarray (P, P)
        Fisher information ``F``.
    meta : dict
        Window, cadence, noise model, truth values, ``moments3``, the bounds for the ratios
        with the orbit and offset known (``ratios_sigma_orbit_known``) and for the offset from
        the position and velocity data alone (``com_sigma_translation_data_only``: the attitude
        data also carry orbit information, through the torque's dependence on the direction
        of r_B, which tightens the joint bound by a few per cent near perigee).
    """

    names: tuple
    covariance: np.ndarray
    sigma: np.ndarray
    information: np.ndarray
    meta: dict = field(default_factory=dict)

    def _pick(self, names):
        idx = [self.names.index(n) for n in names]
        return self.sigma[idx]

    @property
    def ratios_sigma(self) -> np.ndarray:
        """1-sigma bound of the five ratios (dimensionless)."""
        return self._pick(RATIO_NAMES)

    @property
    def ratios_relative_sigma(self) -> np.ndarray:
        """Bound relative to |truth| (NaN where the truth is 0)."""
        t = np.asarray(self.meta["truth_ratios"])
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(t != 0, self.ratios_sigma / np.abs(t), np.nan)

    @property
    def com_sigma(self) -> np.ndarray:
        """1-sigma bound of the centre-of-mass offset (m, B)."""
        return self._pick(COM_NAMES)

    @property
    def moments3_sigma(self):
        """1-sigma bounds of the ten (observable projections of) ``T3 / Ixx`` (m), or None."""
        if not self.meta.get("moments3"):
            return None
        idx = [self.names.index(f"u{i}") for i in range(7)]
        B = M3.observable_basis()
        C = B @ self.covariance[np.ix_(idx, idx)] @ B.T
        return np.sqrt(np.clip(np.diag(C), 0, None))

    def to_dict(self) -> dict:
        return _jsonable({"names": list(self.names), "sigma": self.sigma,
                          "ratios_sigma": self.ratios_sigma, "com_sigma": self.com_sigma,
                          "moments3_sigma": self.moments3_sigma, "meta": self.meta})


def _resolve_source(source):
    """(body, trajectory, scenario or None) from a Simulation-like object or a pair.

    (invert/ may not import scenarios/, a later pipeline stage: simulate a scenario first,
    ``cramer_rao_bound(simulate(load_scenario(name)), ...)``.)"""
    if hasattr(source, "body") and hasattr(source, "trajectory"):
        return source.body, source.trajectory, getattr(source, "scenario", None)
    try:
        body, traj = source
    except (TypeError, ValueError):
        raise EstimationError("`source` must be a Simulation (flybyinv.scenarios.simulate) or a "
                              "(MassModel, Trajectory) pair") from None
    return body, traj, None


def _noise(noise, source, scenario):
    """The noise law: the argument (a law or any spec of the one noise grammar,
    :func:`flybyinv.observe.noise.noise_from_spec`), else the simulation's observations' model,
    else the scenario's ``observation.noise``, else the paper's baseline."""
    if noise is not None:
        return noise_from_spec(noise, where="noise"), "argument"
    obs = getattr(source, "observations", None)
    model = getattr(obs, "model", None)
    if model is not None and not model.noise.is_none:
        return model.noise, "the simulation's observations"
    spec = getattr(scenario, "observation", {}).get("noise") if scenario is not None else None
    if spec is not None:
        law = noise_from_spec(spec, where="scenario observation.noise")
        if not law.is_none:
            return law, "scenario"
    return NoiseModel.paper_baseline(), "paper baseline (the scenario is noise-free)"


def cramer_rao_bound(source, *, noise=None, window=None, cadence=None,
                     moments3: bool | None = None, gm: float | None = None,
                     max_step: float = 5.0, data=("position", "velocity", "attitude",
                                                  "angular_velocity"),
                     observations=None, measurements=()) -> CramerRaoBound:
    """Cramér–Rao bound of the ratios, third-degree moments, offset, orbit and attitude.

    Parameters
    ----------
    source : Simulation or (MassModel, Trajectory)
        The truth, e.g. ``flybyinv.scenarios.simulate(load_scenario(name))`` for any
        scenario. Its force model (the trajectory's, read through
        :class:`~flybyinv.observe.model.ObservationModel`) is the bound's orbit and torque model.
    noise : NoiseModel, TrackNoise or a noise spec, optional
        Observation noise; default the simulation's observations', else the scenario's, else the
        paper's baseline.
    window : (float, float), optional
        Observation window (s) on the trajectory's time base; default all of it.
    cadence : float, optional
        Observation interval (s); default every trajectory sample.
    moments3 : bool, optional
        Include the seven observable third-degree moments as unknowns; default True when the
        body's ``|T3 / Ixx|`` exceeds 1e-6 m (asymmetric bodies).
    gm : float, optional
        Earth's GM (m^3/s^2); default the trajectory's.
    max_step : float
        RK4 step of the sensitivity propagation (s).
    data : tuple of str
        Which observables carry information (any of position, velocity, attitude,
        angular_velocity).
    observations : Observations, optional
        A tracking plan's samples instead of ``window``/``cadence``/``noise`` (e.g. the merged
        tracks of ``sim.tracks``, :func:`flybyinv.observe.merge.merge_tracks`): their times,
        observables, per-sample sigmas and line-of-sight correlations.
    measurements : sequence of Measurements values, optional
        Radar delays/Dopplers, optical astrometry, photometry and landmark imaging
        (:mod:`flybyinv.observe.measurements`) of the same truth, with their own covariances
        (whitened by their ``whitener()``); their information enters through the same
        sensitivities as ``r_o`` and ``v_o``, chained with each model's ``partials``, and for
        the attitude kinds (a ``"phi"`` block) through the attitude arc's ``dphi(t)/dx`` (the
        measurement times must lie within 1 µs of the trajectory's samples, as simulated ones
        do). Imaging's relative trajectory is taken as known.

    Returns
    -------
    CramerRaoBound

    Examples
    --------
    >>> sim = simulate(load_scenario("paper-ellipsoid-uniform"))                # doctest: +SKIP
    >>> crb = cramer_rao_bound(sim, window=(0.0, 4.0e4))                        # doctest: +SKIP
    >>> crb.ratios_sigma, crb.com_sigma                                         # doctest: +SKIP
    """
    body, traj, scenario = _resolve_source(source)
    model = ObservationModel.from_trajectory_meta(traj.meta)
    pert = model.perturbations
    gm = float(gm if gm is not None else model.gm)
    unknown = set(data) - {"position", "velocity", "attitude", "angular_velocity"}
    if unknown:
        raise EstimationError(f"`data` has unknown observable(s) {sorted(unknown)}")
    if observations is None:
        noise, noise_source = _noise(noise, source, scenario)
        obs = observe(traj, body.com_offset, cadence=cadence, window=window, noise=noise, rng=0)
    else:
        if noise is not None or cadence is not None:
            raise EstimationError("`observations` gives the samples and their noise: do not pass "
                                  "`noise` or `cadence` as well")
        obs = observations if window is None else observations.window(*window)
        noise, noise_source = obs.model.noise, "observations"
        data = tuple(k for k in data if k in obs.observables)
    m3_true = M3.normalised_moments3(body)
    if moments3 is None:
        moments3 = bool(np.max(np.abs(m3_true)) > 1e-6)
    t_obs = np.asarray(obs.t)
    n = t_obs.size
    if n < 4:
        raise EstimationError(f"the window holds {n} samples; the bound needs at least 4")
    measurements = list(measurements or ())
    t = np.unique(np.concatenate([t_obs, *[np.asarray(m.t) for m in measurements]]))
    k_obs = np.searchsorted(t, t_obs)
    i0 = int(np.argmin(np.abs(np.asarray(traj.t) - t[0])))
    r0, v0 = np.array(traj.r_c[i0]), np.array(traj.v_c[i0])
    q0, w0 = np.array(traj.q[i0]), np.array(traj.omega[i0])
    ratios = np.array(body.normalised_ratios)
    B3 = M3.observable_basis()
    u = B3.T @ m3_true if moments3 else np.zeros(0)
    n_m = u.size
    arc = AttitudeArc(t, (r0, v0, t[0]), gm, max_step=max_step, orbit_columns=True,
                      perturbations=pert)
    P_att = 11 + n_m
    Z0 = np.zeros((6, P_att + 6))
    Z0[0:3, 0:3] = right_jacobian(np.zeros(3))
    Z0[3:6, 3:6] = np.eye(3)
    q, w, Z = arc.propagate(q0, w0, ratios, u, Z0, sens=True, orbit=True)
    P = P_att + 6 + 3
    names = (*ATTITUDE_NAMES, *RATIO_NAMES, *[f"u{i}" for i in range(n_m)], *ORBIT_NAMES,
             *COM_NAMES)
    F = np.zeros((P, P))
    floor = 1e-300
    def sig(name):  # an observable the data do not record carries no information
        a = getattr(obs, name)
        return np.zeros((n, 3)) if a is None else np.asarray(a)
    s_att = np.maximum(sig("sigma_att"), floor)
    s_w = np.maximum(sig("sigma_omega"), floor)
    W_r = whiteners(sig("sigma_r"), getattr(obs, "corr_r", None), floor)
    W_v = whiteners(sig("sigma_v"), getattr(obs, "corr_v", None), floor)

    F_tr = np.zeros((P, P))  # position and velocity data only

    def add(Jk, translation=False):  # Jk (n, 3, P): whitened sensitivities of one observable
        Jm = Jk.reshape(-1, P)
        F[:] += Jm.T @ Jm
        if translation:
            F_tr[:] += Jm.T @ Jm

    Zfull = np.zeros((t.size, 6, P))
    Zfull[:, :, :P_att + 6] = Z
    Phi_all, Om_all = Zfull[:, 0:3, :], Zfull[:, 3:6, :]
    Phi, Om = Phi_all[k_obs], Om_all[k_obs]
    if "attitude" in data and np.any(sig("sigma_att")):
        add(Phi / s_att[:, :, None])
    if "angular_velocity" in data and np.any(sig("sigma_omega")):
        add(Om / s_w[:, :, None])
    R_all = quats_to_matrices(np.ascontiguousarray(q))
    c = np.array(body.com_offset)
    if pert is None:
        _, _, STM_all = orbit_stm(r0, v0, t - t[0], gm, central=True)
    else:
        _, _, STM_all = PerturbedOrbit(t, gm, pert).states(r0, v0, stm=True)
    orb = slice(P_att, P_att + 6)
    com = slice(P_att + 6, P)

    def d_position(k):  # d r_o / d params at the samples k of t
        J = np.einsum("kij,jl,klp->kip", R_all[k], skew(c[None])[0], Phi_all[k])  # R [c]× dphi
        J[:, :, orb] += STM_all[k, 0:3, :]
        J[:, :, com] -= R_all[k]
        return J

    def d_velocity(k):  # d v_o / d params
        wk, Rk = w[k], R_all[k]
        J = np.einsum("kij,kjl,klp->kip", Rk, skew(np.cross(wk, c)), Phi_all[k])
        J += np.einsum("kij,jl,klp->kip", Rk, skew(c[None])[0], Om_all[k])   # R [c]× domega
        J[:, :, orb] += STM_all[k, 3:6, :]
        J[:, :, com] -= Rk @ skew(wk)
        return J

    if "position" in data and np.any(sig("sigma_r")):
        add(whiten(W_r, d_position(k_obs)), translation=True)
    if "velocity" in data and np.any(sig("sigma_v")):
        add(whiten(W_v, d_velocity(k_obs)), translation=True)
    for m in measurements:  # instrument kinds: their partials chained with the same blocks
        k = np.searchsorted(t, m.t)
        ki = np.clip(np.searchsorted(traj.t, m.t - 1e-6), 0, len(traj.t) - 1)
        state, _, _ = true_state(traj, c, ki, np.asarray(m.t), gm)
        d = measurement_model(m).partials(state)
        Jm = np.einsum("kdi,kip->kdp", d["r"], d_position(k)) \
            + np.einsum("kdi,kip->kdp", d["v"], d_velocity(k))
        if "phi" in d:  # attitude kinds (photometry, imaging): through the attitude arc
            Jm = Jm + np.einsum("kdi,kip->kdp", d["phi"], Phi_all[k])
        Jw = m.whitener().apply(Jm)
        F[:] += Jw.T @ Jw
        if "phi" not in d:
            F_tr[:] += Jw.T @ Jw
    cov, singular = _inverse(F)
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    if singular:
        warnings.warn("Cramér–Rao bound: the Fisher information is singular; some parameters "
                      "are not observable with these data (their bound is infinite)",
                      ObservabilityWarning, stacklevel=2)
    att = list(range(P_att))
    cov_known, _ = _inverse(F[np.ix_(att, att)])
    tr = list(range(P_att, P))  # orbit + offset from the position/velocity data alone
    cov_tr, _ = _inverse(F_tr[np.ix_(tr, tr)])
    meta = {
        "com_sigma_translation_data_only": np.sqrt(np.clip(np.diag(cov_tr)[6:9], 0,
                                                           None)).tolist(),
        "window_s": [float(t[0]), float(t[-1])], "n_samples": int(n),
        "cadence_s": None if cadence is None else float(cadence), "noise": noise.to_dict(),
        "noise_source": noise_source, "moments3": moments3, "gm": gm, "data": list(data),
        "force_model": model.force_model,
        "measurements": {m.kind: len(m) for m in measurements},
        "truth_ratios": ratios.tolist(), "truth_com_offset": c.tolist(),
        "truth_moments3_observable": M3.observable_part(m3_true).tolist(),
        "ratios_sigma_orbit_known": np.sqrt(np.clip(np.diag(cov_known)[6:11], 0,
                                                    None)).tolist(),
        "singular": singular, "scenario": None if scenario is None else scenario.name,
    }
    return CramerRaoBound(names=names, covariance=cov, sigma=sig, information=F, meta=meta)


def _inverse(F):
    """Inverse of a Fisher matrix by SVD of the scaled matrix; inf where singular."""
    d = np.sqrt(np.abs(np.diag(F)))
    d[d == 0] = 1.0
    Fs = F / np.outer(d, d)
    U, s, Vt = np.linalg.svd(Fs)
    singular = bool(s[-1] <= 1e-14 * s[0]) or not np.all(np.diag(F) > 0)
    inv = np.where(s > 1e-14 * s[0], 1.0 / np.where(s > 0, s, 1.0), 0.0)
    cov = (Vt.T * inv) @ U.T / np.outer(d, d)
    if singular:
        bad = np.abs(Vt[s <= 1e-14 * s[0]]).max(axis=0) > 1e-6 if np.any(s <= 1e-14 * s[0]) \
            else (np.diag(F) <= 0)
        bad = bad | (np.diag(F) <= 0)
        cov[bad, :] = np.inf
        cov[:, bad] = np.inf
    return 0.5 * (cov + cov.T), singular


def _is_finite(x):
    return math.isfinite(float(x))
