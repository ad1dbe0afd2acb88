"""The Cramér–Rao bound of a change in the mass distribution and the change test as a trust
check of the rigid batch fit (issue 20; the fit itself: :mod:`flybyinv.invert.inertia.change`)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

from .batch_setup import normal_inverse
from .change import N_CHANGE, P5_TWO_SIDED, ChangeProblem, _arcs, profile_change, setup, split_times


@dataclass(frozen=True)
class ChangeBound:
    """Cramér–Rao bound of the change parameters (:func:`change_bound`).

    ``F_att``, ``F_omega`` (17, 17): the Fisher information of the attitude and of the
    angular-velocity samples at the data's sigmas (noise scaled by ``k_att``, ``k_omega``:
    ``F = F_att / k_att^2 + F_omega / k_omega^2``). ``covariance`` (6, 6), ``sigma`` (6,): of
    ``dN`` with the other 11 parameters marginalised, at the data's sigmas."""

    t_c: float
    F_att: np.ndarray
    F_omega: np.ndarray
    covariance: np.ndarray
    sigma: np.ndarray

    def information(self, k_att=1.0, k_omega=1.0) -> np.ndarray:
        return self.F_att / k_att ** 2 + self.F_omega / k_omega ** 2

    def change_covariance(self, k_att=1.0, k_omega=1.0) -> np.ndarray:
        """``(F^-1)[dN, dN]`` at noise scaled by ``k_att``, ``k_omega`` (inverted with its
        columns scaled to unit diagonal: the raw ``F`` spans ~30 decades). Infinite (with a
        warning) when the scaled ``F``'s condition exceeds 1e13: a pseudo-inverse would give
        the directions the data do not fix zero variance, not an infinite one (measured:
        ground + Ramses before perigee, where the after arc is ~1e10 more informative than
        the before arc; :mod:`flybyinv.studies.change_ramses` eliminates locally instead)."""
        F = self.information(k_att, k_omega)
        d = np.sqrt(np.diag(F))
        d[d == 0] = 1.0
        Fs = F / np.outer(d, d)
        w = np.linalg.eigvalsh(0.5 * (Fs + Fs.T))
        if not w[0] > 1e-13 * w[-1]:
            warnings.warn(f"ChangeBound at t_c = {self.t_c:.0f} s: the information is singular "
                          f"to double precision (condition {w[-1] / max(w[0], 1e-300):.2g}); "
                          "the change's covariance is taken as infinite", stacklevel=2)
            return np.full((6, 6), np.inf)
        return (np.linalg.pinv(Fs, rcond=1e-13) / np.outer(d, d))[11:17, 11:17]

    def omnibus_threshold(self, g, *, p=P5_TWO_SIDED, power=0.9, n_times=1, k_att=1.0,
                          k_omega=1.0) -> float:
        """Smallest amplitude ``a`` of ``dN = a g`` that the 6-dof LR test (unknown direction)
        at false-alarm ``p`` (Bonferroni over ``n_times`` candidate ``t_c``) detects with
        probability ``power``: the noncentrality ``lambda = (a / sigma_a)^2`` solving
        ``P(ncx2(6, lambda) > chi2_6.isf(p / n_times)) = power``."""
        from scipy.optimize import brentq
        q = stats.chi2.isf(p / n_times, N_CHANGE)
        lam = brentq(lambda x: stats.ncx2.sf(q, N_CHANGE, x) - power, 1e-6, 1e4)
        return math.sqrt(lam) * self.directed_sigma(g, k_att, k_omega)

    def directed_sigma(self, g, k_att=1.0, k_omega=1.0) -> float:
        """1-sigma of the amplitude ``a`` of a change ``dN = a g`` (``g`` (6,))."""
        g = np.asarray(g, dtype=float)
        C = self.change_covariance(k_att, k_omega)
        if not np.all(np.isfinite(C)):
            return math.inf
        return 1.0 / math.sqrt(float(g @ np.linalg.solve(C, g)))


def change_bound(win, *, gm, t_c, truth, delta=None, orbit, perturbations=None,
                 max_step=None) -> ChangeBound:
    """Fisher information of the change fit at the truth (``F = J^T J``, the Jacobian of the
    whitened residuals of :class:`ChangeProblem`), no fitting.

    Parameters
    ----------
    win : Observations-like
        Sample times and sigmas (the values are not used: the Jacobian depends only on the
        truth); its attitude ``q[0]`` must be the true ``q(t0)``.
    truth : (11,)
        ``[phi0 = 0 (3), omega(t0) (3, rad/s, B), ratios (5)]``.
    delta : (6,), optional
        The true ``dN`` (default 0: the bound at "no change", the one detection needs).
    orbit : dict(r0, v0, t0) or ComOffsetEstimate
        The centre-of-mass orbit (taken as known).
    """
    x11 = np.asarray(truth, dtype=float)
    fit, _ = setup(win, gm=gm, orbit=orbit, perturbations=perturbations, start=x11[6:11],
                   max_step=max_step)
    split = split_times(fit.win.t, t_c)
    prob = ChangeProblem(_arcs(fit, t_c, split), t_c, fit.win.q, fit.win.omega, fit.s_att,
                         fit.s_w, fit.win.q[0], split)
    x = np.r_[x11, np.zeros(6) if delta is None else np.asarray(delta, dtype=float)]
    J = prob.evaluate(x)[1]
    Ja = J[:, 0:3, :].reshape(-1, 17)
    Jw = J[:, 3:6, :].reshape(-1, 17)
    Fa, Fw = Ja.T @ Ja, Jw.T @ Jw
    cov = normal_inverse(J.reshape(-1, 17))[0]
    return ChangeBound(float(t_c), Fa, Fw, cov[11:17, 11:17],
                       np.sqrt(np.clip(np.diag(cov)[11:17], 0, None)))


P_FLAG = 1e-3
"""Family-wise false-alarm probability of :func:`flag_mass_change` over its ``t_c`` grid (the
model-adequacy tests' ``P_MODEL``)."""


def flag_mass_change(est, win, *, gm, t_grid, orbit=None, perturbations=None,
                     p_flag=P_FLAG):
    """The change test as a trust check of a rigid batch estimate ``est``.

    The change fit (:func:`profile_change`, started at ``est``'s ratios) at every ``t_c`` of
    ``t_grid`` (s); when the largest LR exceeds the chi-square(6) quantile at ``p_flag / len
    (t_grid)`` (Bonferroni over the grid) the estimate gets status -8
    (:data:`~flybyinv.invert.common.trust.STATUS_MASS_CHANGE`, replacing -5 and positive
    statuses), a message naming the change and its time, and ``meta['mass_change_check']``.
    Returns the (possibly new) estimate."""
    from dataclasses import replace

    from ..common.trust import STATUS_MASS_CHANGE, STATUS_MODEL_REJECTED

    t_grid = np.atleast_1d(np.asarray(t_grid, dtype=float))
    prof = profile_change(win, gm=gm, t_grid=t_grid, orbit=orbit, perturbations=perturbations,
                          start=np.asarray(est.x, dtype=float))
    best = prof["best"]
    q = float(stats.chi2.isf(p_flag / t_grid.size, N_CHANGE))
    record = {"t_grid_s": t_grid.tolist(), "lr": prof["lr"].tolist(), "threshold": q,
              "p_flag": p_flag, "t_c_best_s": best.t_c, "delta_best": best.delta.tolist(),
              "sigma_best": best.sigma.tolist(), "significant": bool(best.statistic > q)}
    meta = dict(est.meta, mass_change_check=record)
    if best.statistic <= q:
        return replace(est, meta=meta)
    msg = (f"possible change in the mass distribution at t_c ~ {best.t_c:.0f} s: the attitude "
           f"before and after it fits two rigid bodies far better than one (LR = {best.statistic:.3g}"
           f" against {q:.3g} at p = {p_flag:g} over {t_grid.size} times; largest dI/Ixx = "
           f"{best.delta[np.argmax(np.abs(best.delta / best.sigma))]:.3g}); not a missing torque"
           f" term, which would not make a step: fit it with "
           f"flybyinv.invert.inertia.change.fit_change")
    meta.setdefault("flags", []).append({"status": STATUS_MASS_CHANGE, "message": msg})
    warnings.warn(msg, stacklevel=3)
    status = est.status
    if status > 0 or status == STATUS_MODEL_REJECTED:
        status = STATUS_MASS_CHANGE
    message = msg if status == STATUS_MASS_CHANGE else est.message
    return replace(est, status=status, message=message, meta=meta)
