"""The joint orbit + offset fit on any mix of state observations and instrument measurements
(issue 17, item 4).

Unknowns ``x = [r_c(t0), v_c(t0), c]`` as :mod:`.joint` (``t0`` the first sample of all the
data). Every datum is a function of the reference point's state at its sample time::

    r_o(t_k) = r_c(t_k) - R_k c,     v_o(t_k) = v_c(t_k) - R_k (omega_k × c)
    y_k = h(r_o, v_o)                 h: identity (state observations), delay, Doppler, RA/Dec

with ``(r_c, v_c)(t_k)`` the orbit of the data's force model (Kepler or Earth J2 + Moon + Sun,
:mod:`flybyinv.invert.orbit_perturbed`) through the union of all sample times, and the chain
rule ``dy/dx0 = P_r Phi_r + P_v Phi_v``, ``dy/dc = -P_r R_k - P_v R_k [omega_k]×`` with the
measurement model's partials ``P`` (:mod:`flybyinv.observe.measurements`). Each datum is
weighted by its own covariance: the state observations by their per-sample 3 × 3 covariances,
the measurements by their :class:`~flybyinv.observe.whitening.BlockWhitener` (per sample, or
per observatory-night for astrometry with a common night error).

**Attitude.** The offset enters through ``R_k c``: the fit needs the attitude (and angular
velocity, for ``v_o``) at every sample. It takes it from *attitude samples* — observations that
record attitude and angular velocity (e.g. the radar-imaging track), or the truth
(a :class:`~flybyinv.dynamics.Trajectory`), or a batch attitude fit's arc, anything with ``t``,
``q``, ``omega`` — on the same samples: every sample time must match one of theirs within
1 µs (the ADES time resolution), as :func:`flybyinv.observe.merge.merge_tracks` requires. No
attitude is interpolated (an interpolated tumbling attitude would be a silent model error);
a sample without one is an :class:`~flybyinv.errors.EstimationError` naming the kind, the time
and how many samples lack it. The <= 1 µs difference moves ``R c`` by ``|omega| 1e-6 |c|``
(< 1e-8 m), and attitude noise is not propagated (as :mod:`.joint`).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import least_squares

from ...core.rotation import quats_to_matrices
from ...errors import EstimationError
from ...observe.measurements.base import (
    TIME_MATCH_TOL,
    Measurements,
    ReferenceState,
    measurement_model,
)
from ...observe.whitening import whiten, whiteners
from ..common.adequacy import check_model, fit_statistics
from ..common.estimate import ComOffsetEstimate
from ..common.options import (
    EstimatorOptions,
    check_force_model,
    integer,
    option,
    options_class,
    real,
)
from ..common.validate import perturbations_from
from ..common.wls import FLOOR_REL, skew
from ..orbit import kepler_states, orbit_stm
from ..orbit_perturbed import PerturbedOrbit
from .joint import PARAMETER_NAMES, STATUS


def attitude_at(source, t, who: str):
    """``q (n, 4)``, ``omega (n, 3)`` of ``source`` (fields ``t``, ``q``, ``omega``) at the
    times ``t`` (module docstring: samples within 1 µs, never interpolated).

    Raises
    ------
    EstimationError
        A time with no attitude sample, naming ``who``, the time and the count.
    """
    ts = np.asarray(source.t, dtype=float)
    q = getattr(source, "q", None)
    w = getattr(source, "omega", None)
    if q is None or w is None:
        raise EstimationError(f"the attitude source of {who} records no attitude and angular "
                              "velocity: give observations with both (or the truth's "
                              "trajectory, or a batch attitude fit)")
    k = np.clip(np.searchsorted(ts, t), 1, max(ts.size - 1, 1))
    k = np.where(np.abs(ts[k - 1] - t) <= np.abs(ts[np.minimum(k, ts.size - 1)] - t), k - 1, k)
    k = np.minimum(k, ts.size - 1)
    miss = np.abs(ts[k] - t) > TIME_MATCH_TOL
    if np.any(miss):
        j = int(np.argmax(miss))
        raise EstimationError(
            f"{who}: no attitude sample at t = {t[j]:.6f} s ({np.count_nonzero(miss)} of "
            f"{t.size} samples lack one; the nearest is {abs(ts[k[j]] - t[j]):.3g} s away). The "
            "offset fit needs the attitude at every sample: give attitude observations on the "
            "same samples (same cadence and passes) or an attitude model covering them (the "
            "truth's trajectory, a batch attitude fit)")
    qq = np.asarray(q, dtype=float)[k]
    return qq / np.linalg.norm(qq, axis=1, keepdims=True), np.asarray(w, dtype=float)[k]


class _Block:
    """One datum set: its times, attitude and whitening, and how to predict it."""

    def __init__(self, item, attitude, index, velocities):
        self.item = item
        self.index = index
        self.is_state = not isinstance(item, Measurements)
        who = (f"{item.kind} ({item.meta.get('track') or item.meta.get('source') or 'data'})"
               if not self.is_state else "the state observations")
        q, w = attitude_at(attitude, item.t, who)
        self.q, self.omega = q, w
        self.R = quats_to_matrices(np.ascontiguousarray(q))
        self.Rw = self.R @ skew(w)
        if self.is_state:
            self.velocities = velocities and item.v_o is not None
            nr = np.linalg.norm(item.r_o, axis=1)[:, None]
            self.W_r = whiteners(item.sigma_r, item.corr_r, FLOOR_REL * nr)
            if self.velocities:
                nv = np.linalg.norm(item.v_o, axis=1)[:, None]
                self.W_v = whiteners(item.sigma_v, item.corr_v, FLOOR_REL * nv)
        else:
            self.model = measurement_model(item)
            self.W = item.whitener()

    def state(self, r_c, v_c, c):
        r = r_c[self.index] - self.R @ c
        v = v_c[self.index] - self.Rw @ c
        return ReferenceState(self.item.t, r, v, self.q, self.omega)

    def residuals(self, r_c, v_c, c):
        s = self.state(r_c, v_c, c)
        if self.is_state:
            out = [whiten(self.W_r, self.item.r_o - s.r).ravel()]
            if self.velocities:
                out.append(whiten(self.W_v, self.item.v_o - s.v).ravel())
            return np.concatenate(out)
        return self.W.apply(self.item.residuals(self.model.predict(s)))

    def jacobian(self, Phi, r_c, v_c, c):
        """d(residual)/dx (rows, 9): minus the whitened d(prediction)/dx."""
        P = Phi[self.index]
        if self.is_state:
            Jr = whiten(self.W_r, np.concatenate([P[:, 0:3, :], -self.R], axis=2))
            blocks = [-Jr.reshape(-1, 9)]
            if self.velocities:
                Jv = whiten(self.W_v, np.concatenate([P[:, 3:6, :], -self.Rw], axis=2))
                blocks.append(-Jv.reshape(-1, 9))
            return np.vstack(blocks)
        d = self.model.partials(self.state(r_c, v_c, c))
        Pr, Pv = d["r"], d["v"]
        J = np.concatenate([np.einsum("kdi,kip->kdp", Pr, P[:, 0:3, :])
                            + np.einsum("kdi,kip->kdp", Pv, P[:, 3:6, :]),
                            -np.einsum("kdi,kij->kdj", Pr, self.R)
                            - np.einsum("kdi,kij->kdj", Pv, self.Rw)], axis=2)
        return -self.W.apply(J)


class MeasuredJointModel:
    """Residuals and Jacobian of the joint fit on ``data`` (module docstring)."""

    def __init__(self, data, attitude, gm, perturbations=None, velocities=True):
        self.t = np.unique(np.concatenate([np.asarray(d.t, dtype=float) for d in data]))
        self.t0 = float(self.t[0])
        self.dt = self.t - self.t0
        self.gm = float(gm)
        self.orbit = None if perturbations is None else PerturbedOrbit(self.t, gm, perturbations)
        self.blocks = [_Block(d, attitude, np.searchsorted(self.t, d.t), velocities)
                       for d in data]
        self._stm = None

    def states(self, x, stm=False):
        if self.orbit is not None:
            return self.orbit.states(x[:3], x[3:6], stm=stm)
        if stm:
            return orbit_stm(x[:3], x[3:6], self.dt, self.gm, central=True)
        return kepler_states(x[:3], x[3:6], self.dt, self.gm)

    def residuals(self, x):
        r, v = self.states(x)[:2]
        return np.concatenate([b.residuals(r, v, x[6:9]) for b in self.blocks])

    def jacobian(self, x, refresh=False):
        if self._stm is None or refresh:
            self._stm = self.states(x, stm=True)[2]
        r, v = self.states(x)[:2]
        return np.vstack([b.jacobian(self._stm, r, v, x[6:9]) for b in self.blocks])

    def check_visible(self, x):
        r, v = self.states(x)[:2]
        for b in self.blocks:
            if not b.is_state:
                b.model.check_visible(b.state(r, v, x[6:9]))


def _noise_free(data) -> bool:
    for d in data:
        if isinstance(d, Measurements):
            if not d.model.noise.is_none:
                return False
        elif not d.is_noise_free:
            return False
    return True


def fit_measured(data, *, attitude, gm, perturbations=None, x0, max_nfev=30,
                 velocities=True) -> dict:
    """Weighted least squares of ``[r_c(t0), v_c(t0), c]`` on ``data`` (module docstring).

    ``x0`` (9,): the a-priori orbit state at the first sample and offset (e.g. from an SPK,
    :func:`flybyinv.observe.measurements.spk.read_spk`). Returns the dict of
    :func:`flybyinv.invert.orbit.joint_fit` (``x``, ``covariance``, ``sigma``, ``white``, ...)."""
    model = MeasuredJointModel(data, attitude, gm, perturbations, velocities)
    x0 = np.asarray(x0, dtype=float)
    model.check_visible(x0)
    res = least_squares(lambda d: model.residuals(x0 + d), np.zeros(9),
                        jac=lambda d: model.jacobian(x0 + d), method="lm",
                        x_scale=np.r_[10.0, 10.0, 10.0, 1e-3, 1e-3, 1e-3, 10.0, 10.0, 10.0],
                        xtol=1e-12, ftol=1e-14, gtol=1e-14, max_nfev=max_nfev)
    x = x0 + res.x
    J = model.jacobian(x, refresh=True)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    with np.errstate(divide="ignore"):
        inv = np.where(s > s[0] * 1e-15, 1.0 / s, np.inf)
    cov = (Vt.T * inv ** 2) @ Vt / np.outer(scale, scale)
    if np.any(~np.isfinite(inv)):
        cov = np.where(np.isfinite(cov), cov, np.inf)
    white = model.residuals(x)
    with np.errstate(invalid="ignore"):
        sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    return {"x": x, "covariance": cov, "c": x[6:9].tolist(), "sigma": sig,
            "sigma_c": sig[6:9].tolist(), "t0": model.t0, "white": white[:, None],
            "nfev": int(res.nfev), "cost": float(2 * res.cost), "noise_free": _noise_free(data),
            "singular_values": (s / s[0]).tolist(), "lsq_status": int(res.status),
            "n_residuals": int(white.size)}


@options_class
class JointMeasuredOptions(EstimatorOptions):
    """Options of the joint orbit and offset fit on state observations and measurements
    (``method="joint-measured"``, module docstring)."""

    method = "joint-measured"
    perturbations: object = option("data", "'data', None or Perturbations", "the orbit's force "
                                   "model: the data's record by default, None for Kepler",
                                   check=check_force_model)
    std_max_frac: float = option(0.05, "float", "status -2 when a sigma exceeds this fraction "
                                 "of the box width", check=real(positive=True))
    max_nfev: int = option(30, "int", "least-squares evaluations", check=integer(1))


def joint_measured(data, *, attitude=None, bounds, x0=None, gm=None, truth=None,
                   options: JointMeasuredOptions | None = None) -> ComOffsetEstimate:
    """The offset from any mix of state observations and measurements (module docstring).

    Parameters
    ----------
    data : sequence of Observations and Measurements values
        All of one run (epoch, GM, frame and force model agree).
    attitude : object with ``t``, ``q``, ``omega``, optional
        Attitude samples (module docstring); default the state observations in ``data`` that
        record attitude and angular velocity.
    bounds : (3, 2) array
        The body's box in B (m): status -2 when a sigma exceeds ``std_max_frac`` of its width.
    x0 : (9,) or (6,), optional
        A-priori ``[r_c(t0), v_c(t0)(, c)]``; default the first position/velocity sample of the
        state observations (measurements alone need it).
    gm : float, optional
        Default the data's.
    options : JointMeasuredOptions, optional
        Force model, conditioning test, evaluations.
    """
    t_wall = time.perf_counter()
    o = JointMeasuredOptions() if options is None else options
    data = list(data)
    if not data:
        raise EstimationError("no data to fit")
    models = [d.model for d in data]
    for m in models[1:]:
        for key in ("epoch", "gm", "frame"):
            if getattr(m, key) != getattr(models[0], key):
                raise EstimationError(f"the data are not of one run: `{key}` "
                                      f"{getattr(m, key)!r} vs {getattr(models[0], key)!r}")
        if not models[0].same_force_model(m.perturbations):
            raise EstimationError("the data are not of one run: force models "
                                  f"{m.force_model} vs {models[0].force_model}")
    gm = models[0].gm if gm is None else float(gm)
    pert = (models[0].perturbations if isinstance(o.perturbations, str)
            else perturbations_from(o.perturbations))
    states = [d for d in data if not isinstance(d, Measurements)]
    if attitude is None:
        attitude = next((d for d in states if d.q is not None and d.omega is not None), None)
        if attitude is None:
            raise EstimationError("the offset fit needs the attitude at every sample: pass "
                                  "`attitude=` (attitude observations on the same samples, the "
                                  "truth's trajectory or a batch attitude fit)")
    if x0 is None:
        pos = next((d for d in states if d.r_o is not None and d.v_o is not None), None)
        if pos is None:
            raise EstimationError("measurements alone need an a-priori orbit: pass `x0` "
                                  "(e.g. from an SPK kernel, observe.measurements.spk)")
        t_first = min(float(np.min(d.t)) for d in data)
        if abs(float(pos.t[0]) - t_first) > TIME_MATCH_TOL:
            raise EstimationError("the a-priori orbit comes from the first state sample, which "
                                  "is not the first sample of the data: pass `x0`")
        x0 = np.r_[pos.r_o[0], pos.v_o[0]]
    x0 = np.asarray(x0, dtype=float)
    if x0.shape == (6,):
        x0 = np.r_[x0, 0.0, 0.0, 0.0]
    fit = fit_measured(data, attitude=attitude, gm=gm, perturbations=pert, x0=x0,
                       max_nfev=o.max_nfev)
    x, cov = fit["x"], fit["covariance"]
    c, sig = x[6:9], fit["sigma"][6:9]
    bounds = np.asarray(bounds, dtype=float)
    width = bounds[:, 1] - bounds[:, 0]
    status = -2 if np.any(~(sig <= o.std_max_frac * width)) else 1
    fs = fit_statistics(fit["white"], 9, noise_free=fit["noise_free"])
    kinds = sorted({getattr(d, "kind", None) or "+".join(d.observables) for d in data})
    meta = {"kinds": kinds, "n_residuals": fit["n_residuals"], "epoch_s": fit["t0"],
            "initial_state": x[:6].tolist(), "parameter_names": list(PARAMETER_NAMES),
            "covariance_full": cov.tolist(), "sigma_full": fit["sigma"].tolist(),
            "sigma": sig.tolist(), "gm": gm, "fit": fs, "lsq_status": fit["lsq_status"],
            "dynamics": "kepler" if pert is None else "perturbed: " + "+".join(pert.names),
            "singular_values": fit["singular_values"], "noise_free": fit["noise_free"],
            "bounds_m": bounds.tolist(), "attitude_source": type(attitude).__name__}
    status = check_model(meta, status, fs, "joint (measurements)")
    truth = None if truth is None else np.asarray(getattr(truth, "com_offset", truth), float)
    return ComOffsetEstimate(
        x=c, truth=truth, errors=None if truth is None else c - truth, fitness=fit["cost"],
        nit=fit["nfev"], nfev=fit["nfev"], wall_time=time.perf_counter() - t_wall,
        method="joint", seed=None, status=status, message=STATUS[status], history_x=c[None],
        history_f=np.array([fit["cost"]]), covariance=cov[6:9, 6:9], covariance_reason="",
        meta=meta, options=o)
