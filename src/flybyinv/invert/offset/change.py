"""The centre-of-mass jump ``dc`` as a parameter of the joint orbit fit (issue 20).

A change in the mass distribution at ``t_c`` moves the centre of mass relative to the body's
reference point by ``dc`` (B); the centre of mass's orbit is continuous, so the tracked
reference point jumps (:mod:`flybyinv.dynamics.mass_change`)::

    r_o = r_c(t; r0, v0) - R (c + H(t - t_c) dc),   v_o = v_c - R [omega]x (c + H dc)

with ``R``, ``omega`` the observed attitude and angular velocity (``omega`` after the change
is the data's ``omega+``). Unknowns ``[r0 (3), v0 (3), c (3), dc (3)]``; residuals whitened as
the joint fit (:class:`flybyinv.invert.orbit.JointModel`, Kepler; ``perturbations``: the
perturbed orbit of :class:`~flybyinv.invert.orbit_perturbed.PerturbedJointModel`). The rigid
joint fit is the nested model ``dc = 0`` on the same data: ``LR = chi2_rigid - chi2`` is
chi-square(3) without a jump (checked: ``tests/invert/offset/test_offset_change.py``). The
Cramér–Rao form of the same model is :func:`flybyinv.studies.change.offset_change_bound`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from ...errors import EstimationError
from ...observe.whitening import whiteners
from ..common.wls import FLOOR_REL
from ..orbit import JointModel, joint_fit


@dataclass(frozen=True)
class OffsetChangeFit:
    """Result of :func:`fit_offset_change` (SI: m, m/s).

    ``x`` (12,) ``[r0, v0, c, dc]`` at ``t0`` (the first sample), ``covariance`` (12, 12);
    ``dc``, ``sigma_dc`` (3,), ``covariance_dc`` (3, 3); ``chi2``, ``chi2_rigid``; ``lr`` and
    its chi-square(3) tail ``p_value``; ``x_rigid`` (9,) the joint fit without the jump."""

    t_c: float
    t0: float
    x: np.ndarray
    covariance: np.ndarray
    dc: np.ndarray
    sigma_dc: np.ndarray
    covariance_dc: np.ndarray
    x_rigid: np.ndarray
    chi2: float
    chi2_rigid: float
    lr: float
    p_value: float
    nfev: int

    def directed(self, u) -> dict:
        """Amplitude ``a`` of a jump ``dc = a u`` of known direction (``u`` (3,), e.g. the slide's
        displacement): ``a_hat``, ``sigma_a``, ``z = a_hat / sigma_a``."""
        u = np.asarray(u, dtype=float)
        Ciu = np.linalg.solve(self.covariance_dc, u)
        info = float(u @ Ciu)
        a = float(Ciu @ self.dc) / info
        s = 1.0 / np.sqrt(info)
        return {"a": a, "sigma_a": s, "z": a / s}


class _StepModel:
    """The joint model with the jump (module docstring), on a rigid ``base`` model."""

    def __init__(self, base: JointModel, t, t_c):
        self.base = base
        self.H = (np.asarray(t, dtype=float) >= t_c).astype(float)[:, None]

    def predict(self, x):
        r, v = self.base.predict(np.r_[x[:6], 0.0, 0.0, 0.0])
        cc = x[6:9][None, :] + self.H * x[9:12][None, :]
        ro = r - np.einsum("kij,kj->ki", self.base.R, cc)
        vo = v - np.einsum("kij,kj->ki", self.base.Rw, cc) if self.base.velocities else None
        return ro, vo

    def residuals(self, x):
        b = self.base
        ro, vo = self.predict(x)
        res = [b._whiten(b.W_r, b._w_r, b.r_o - ro).ravel()]
        if b.velocities:
            res.append(b._whiten(b.W_v, b._w_v, b.v_o - vo).ravel())
        return np.concatenate(res)

    def jacobian(self, x):
        b = self.base
        Phi = b.transition(np.r_[x[:6], 0.0, 0.0, 0.0], refresh=True)
        n = self.H.shape[0]
        H = self.H[:, :, None]
        Jr = b._whiten(b.W_r, b._w_r, np.concatenate([Phi[:, 0:3, :], -b.R, -b.R * H], axis=2))
        blocks = [-Jr.reshape(3 * n, 12)]
        if b.velocities:
            Jv = b._whiten(b.W_v, b._w_v, np.concatenate([Phi[:, 3:6, :], -b.Rw, -b.Rw * H],
                                                         axis=2))
            blocks.append(-Jv.reshape(3 * n, 12))
        return np.vstack(blocks)


def fit_offset_change(win, *, gm, t_c, perturbations=None, max_nfev=30) -> OffsetChangeFit:
    """Fit ``[r0, v0, c, dc]`` with the jump at known ``t_c`` (module docstring) and the
    rigid joint fit on the same data; ``win``: observations with positions and velocities (and
    the attitude and angular velocity that carry the offset)."""
    t = np.asarray(win.t, dtype=float)
    if np.sum(t < t_c) < 2 or np.sum(t >= t_c) < 2:
        raise EstimationError(f"`t_c` = {t_c} s must leave >= 2 samples on each side")
    velocities = "velocity" in win.observables
    factory = JointModel
    if perturbations is not None:
        from ..orbit_perturbed import PerturbedJointModel, perturbations_from
        factory = functools.partial(PerturbedJointModel,
                                    perturbations=perturbations_from(perturbations))
    rigid = joint_fit(win, gm=gm, velocities=velocities, model_factory=None if
                      perturbations is None else factory)
    nr = np.linalg.norm(win.r_o, axis=1)[:, None]
    W_r = whiteners(win.sigma_r, win.corr_r, FLOOR_REL * nr)
    W_v = (whiteners(win.sigma_v, win.corr_v, FLOOR_REL * np.linalg.norm(win.v_o, axis=1)[:, None])
           if velocities else None)
    base = factory(t, win.r_o, win.v_o, win.q, win.omega, W_r, W_v, gm, velocities)
    model = _StepModel(base, t, t_c)
    x0 = np.r_[np.asarray(rigid["x"], dtype=float), 0.0, 0.0, 0.0]
    J0 = model.jacobian(x0)
    res = least_squares(lambda d: model.residuals(x0 + d), np.zeros(12), jac=lambda d: J0,
                        method="lm", x_scale=np.r_[[10.0] * 3, [1e-3] * 3, [10.0] * 6],
                        xtol=1e-12, ftol=1e-14, gtol=1e-14, max_nfev=max_nfev)
    x = x0 + res.x
    J = model.jacobian(x)
    white = model.residuals(x)
    scale = np.linalg.norm(J, axis=0)
    scale[scale == 0] = 1.0
    _, s, Vt = np.linalg.svd(J / scale, full_matrices=False)
    if s[-1] <= 1e-14 * s[0]:
        raise EstimationError("the centre-of-mass jump is not observable on these data")
    cov = (Vt.T / s ** 2) @ Vt / np.outer(scale, scale)
    cov = 0.5 * (cov + cov.T)
    chi2 = float(white @ white)
    chi2_r = float(np.sum(base.residuals(np.asarray(rigid["x"], dtype=float)) ** 2))
    lr = max(chi2_r - chi2, 0.0)
    return OffsetChangeFit(
        t_c=float(t_c), t0=float(t[0]), x=x, covariance=cov, dc=x[9:12],
        sigma_dc=np.sqrt(np.diag(cov)[9:12]), covariance_dc=cov[9:12, 9:12],
        x_rigid=np.asarray(rigid["x"], dtype=float), chi2=chi2, chi2_rigid=chi2_r, lr=lr,
        p_value=float(stats.chi2.sf(lr, 3)), nfev=int(res.nfev))
