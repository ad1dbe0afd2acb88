"""Did the mass distribution change at ``t_c``? The batch attitude fit with a step (issue 20).

Model (:mod:`flybyinv.dynamics.mass_change`). Before ``t_c`` the normalised tensor is
``N- = I-/Ixx-`` (the five ratios ``rho``); at ``t_c`` it steps to ``M = N- + dN`` with
``dN = dI / Ixx-`` (six components ``[xx, yy, zz, xy, xz, yz]``), the attitude is continuous and
the spin angular momentum conserved, ``omega+ = M^-1 N- omega-``. After ``t_c`` the attitude flies
with the ratios ``rho+ = [Myy, Mzz, Mxy, Mxz, Myz] / Mxx``. All six ``dN`` are observable: five
through ``rho+`` (the torque-free tumbling and the tidal torque after ``t_c``), the sixth (a
common scale) through the jump of ``omega``.

Unknowns ``x = [phi0 (3), omega0 (3), rho (5), dN (6)]`` (as the batch fit, :mod:`.batch`, plus
``dN``); residuals and whitening as the batch fit (degree-2 torque; Kepler or perturbed orbit).
Two RK4 arcs: ``[t0, t_c]`` (the variational equations of :class:`~flybyinv.invert.attitude.
AttitudeArc`) and ``[t_c, t_end]`` started from the state after the jump with identity
sensitivities, chained::

    J2 = G_state S_c + G_rho R,    S_c = d(phi, omega+)(t_c)/dx,   R = d rho+/dx

``d omega+ / d rho_k = M^-1 E_k (omega- - omega+)``, ``d omega+ / d dN_j = -M^-1 F_j omega+``
(``E_k``, ``F_j`` the unit tensors of the components).

Test of "no change" (:func:`fit_change`): the rigid fit is the same problem with ``dN = 0``
(nested, on the same grid), the likelihood ratio ``LR = chi2_rigid - chi2_change`` is
chi-square with 6 degrees of freedom under "no change" (checked by simulation:
tests/invert/test_change.py, ``flybyinv study change``). A change of known geometry (a slide
of known path, unknown mass: ``dN = a g``) has the directed statistic ``z = a_hat / sigma_a``
(standard normal under "no change"; :meth:`ChangeFit.directed`). Unknown ``t_c``:
:func:`profile_change` (the LR on a grid of ``t_c``; its maximum is not chi-square(6): calibrate
it by simulation).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import stats
from scipy.optimize import least_squares

from ...core.observe.observables import quat_multiply_many, quats_to_rotvecs
from ...core.rotation import quat_multiply, rotvec_to_quat
from ...errors import EstimationError
from ..attitude import STEP_TOL, AttitudeArc, right_jacobian
from ..common.validate import ObservationWindow, observation_window
from ..common.wls import inertia_matrix
from .batch_fit import PAPER_STEP, ArcFit
from .batch_setup import BatchOptions, normal_inverse

CHANGE_NAMES = ("dIxx/Ixx", "dIyy/Ixx", "dIzz/Ixx", "dIxy/Ixx", "dIxz/Ixx", "dIyz/Ixx")
"""The six change parameters ``dI / Ixx-`` (``Ixx-`` before the change)."""

N_CHANGE = 6
Z5 = 5.0
"""The discovery convention: 5 sigma."""
P5_TWO_SIDED = 2.0 * stats.norm.sf(Z5)
"""False-alarm probability of a 5-sigma two-sided Gaussian deviation (5.7e-7)."""

_RATIO_UNIT = [np.zeros((3, 3)) for _ in range(5)]
for _k, (_i, _j) in enumerate([(1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]):
    _RATIO_UNIT[_k][_i, _j] = _RATIO_UNIT[_k][_j, _i] = 1.0
_CHANGE_UNIT = [np.zeros((3, 3)) for _ in range(6)]
for _k, (_i, _j) in enumerate([(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]):
    _CHANGE_UNIT[_k][_i, _j] = _CHANGE_UNIT[_k][_j, _i] = 1.0


def tensor_after(ratios, dN) -> np.ndarray:
    """``M = N(rho) + dN`` (normalised by ``Ixx-``)."""
    xx, yy, zz, xy, xz, yz = np.asarray(dN, dtype=float)
    return inertia_matrix(ratios) + np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def ratios_after(ratios, dN) -> np.ndarray:
    """``rho+``: the five ratios of ``M``."""
    M = tensor_after(ratios, dN)
    return np.array([M[1, 1], M[2, 2], M[0, 1], M[0, 2], M[1, 2]]) / M[0, 0]


def split_times(t, t_c):
    """Sample indices before/after ``t_c`` and the two arcs' times (``t_c`` a node of both)."""
    t = np.asarray(t, dtype=float)
    i1 = np.flatnonzero(t < t_c)
    i2 = np.flatnonzero(t >= t_c)
    if i1.size < 2 or i2.size < 2:
        raise EstimationError(f"`t_c` = {t_c} s must leave >= 2 samples on each side "
                              f"(samples span [{t[0]}, {t[-1]}] s)")
    t1 = np.r_[t[i1], t_c]
    extra2 = t[i2[0]] > t_c
    t2 = np.r_[t_c, t[i2]] if extra2 else t[i2]
    return i1, i2, t1, t2, extra2


class ChangeProblem:
    """Whitened residuals and Jacobian (module docstring) on two arcs split at ``t_c``.

    ``arcs``: (arc before, arc after) :class:`AttitudeArc` on the times of
    :func:`split_times`; ``q_obs, w_obs, s_att, s_w`` as :class:`~.batch_problem.BatchProblem`."""

    def __init__(self, arcs, t_c, q_obs, w_obs, s_att, s_w, q_ref, split):
        self.arc1, self.arc2 = arcs
        self.t_c = float(t_c)
        self.q_obs = np.ascontiguousarray(q_obs)
        self.w_obs, self.s_att, self.s_w = w_obs, s_att, s_w
        self.q_ref = np.asarray(q_ref, dtype=float)
        self.i1, self.i2, _, _, self.extra2 = split
        self.nprop = 0
        self._cache = {}

    def evaluate(self, x):
        """``(white (n, 6), J (n, 6, 17), q (n, 4), omega (n, 3))`` at ``x`` (17,)."""
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        phi, w0, rho, dN = x[0:3], x[3:6], x[6:11], x[11:17]
        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(phi)))
        Z0 = np.zeros((6, 11))
        Z0[0:3, 0:3] = right_jacobian(phi)
        Z0[3:6, 3:6] = np.eye(3)
        q1, w1, Z1 = self.arc1.propagate(q0, w0, rho, None, Z0, sens=True)
        qc, wm, Zc = q1[-1], w1[-1], Z1[-1]
        N = inertia_matrix(rho)
        M = tensor_after(rho, dN)
        Minv = np.linalg.inv(M)
        A = Minv @ N
        wp = A @ wm
        S = np.zeros((6, 17))           # d(phi, omega+)(t_c) / dx
        S[0:3, 0:11] = Zc[0:3]
        S[3:6, 0:11] = A @ Zc[3:6]
        for k in range(5):
            S[3:6, 6 + k] += Minv @ _RATIO_UNIT[k] @ (wm - wp)
        for j in range(6):
            S[3:6, 11 + j] = -Minv @ _CHANGE_UNIT[j] @ wp
        rho_p = np.array([M[1, 1], M[2, 2], M[0, 1], M[0, 2], M[1, 2]]) / M[0, 0]
        R = np.zeros((5, 17))           # d rho+ / dx
        R[:, 6:11] = np.eye(5) / M[0, 0]
        R[:, 11] = -rho_p / M[0, 0]
        R[:, 12:17] = np.eye(5) / M[0, 0]
        G0 = np.zeros((6, 11))
        G0[:, 0:6] = np.eye(6)
        q2, w2, G = self.arc2.propagate(qc, wp, rho_p, None, G0, sens=True)
        Z2 = np.einsum("nij,jk->nik", G[:, :, 0:6], S) + np.einsum("nij,jk->nik",
                                                                    G[:, :, 6:11], R)
        k2 = slice(1, None) if self.extra2 else slice(None)
        Z1f = np.concatenate([Z1[:-1], np.zeros((Z1.shape[0] - 1, 6, 6))], axis=2)
        q = np.vstack([q1[:-1], q2[k2]])
        w = np.vstack([w1[:-1], w2[k2]])
        Z = np.concatenate([Z1f, Z2[k2]], axis=0)
        self.nprop += 2
        dq = quat_multiply_many(q * np.array([1.0, -1.0, -1.0, -1.0]), self.q_obs)
        white = np.concatenate([quats_to_rotvecs(dq) / self.s_att, (self.w_obs - w) / self.s_w],
                               axis=1)
        J = np.concatenate([-Z[:, 0:3, :] / self.s_att[:, :, None],
                            -Z[:, 3:6, :] / self.s_w[:, :, None]], axis=1)
        if len(self._cache) >= 4:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = (white, J, q, w)
        return white, J, q, w

    def orbit_jacobian(self, x, arcs):
        """Whitened sensitivity of the residuals to the six orbit parameters ``(r0, v0)`` at
        ``x`` (n, 6, 6): the same chain as :meth:`evaluate` with the orbit columns carried
        (``arcs``: the two arcs built with ``orbit_columns=True``). Before ``t_c`` the orbit
        forces the attitude through the tidal torque; after it, through the state at ``t_c``
        (``S_c``'s orbit columns, the jump ``omega+ = A omega-`` applied) and directly."""
        arc1, arc2 = arcs
        phi, w0, rho, dN = x[0:3], x[3:6], x[6:11], x[11:17]
        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(phi)))
        Z0 = np.zeros((6, 17))          # [phi0, omega0, rho (11), orbit (6)]
        Z0[0:3, 0:3] = right_jacobian(phi)
        Z0[3:6, 3:6] = np.eye(3)
        q1, w1, Z1 = arc1.propagate(q0, w0, rho, None, Z0, sens=True, orbit=True)
        Zc = Z1[-1]
        A = np.linalg.inv(tensor_after(rho, dN)) @ inertia_matrix(rho)
        Sc = np.zeros((6, 17))          # d(phi, omega+)(t_c) / d[x (11), orbit (6)]
        Sc[0:3] = Zc[0:3]
        Sc[3:6] = A @ Zc[3:6]
        qc, wp = q1[-1], A @ w1[-1]
        G0 = np.zeros((6, 17))
        G0[:, 0:6] = np.eye(6)
        G = arc2.propagate(qc, wp, ratios_after(rho, dN), None, G0, sens=True, orbit=True)[2]
        Zo2 = np.einsum("nij,jk->nik", G[:, :, 0:6], Sc[:, 11:17]) + G[:, :, 11:17]
        k2 = slice(1, None) if self.extra2 else slice(None)
        Zo = np.concatenate([Z1[:-1, :, 11:17], Zo2[k2]], axis=0)
        return np.concatenate([-Zo[:, 0:3, :] / self.s_att[:, :, None],
                               -Zo[:, 3:6, :] / self.s_w[:, :, None]], axis=1)

    def solve(self, x0, free, max_nfev):
        """LM over the parameters ``free`` (indices), the others held at ``x0``."""
        x0 = np.asarray(x0, dtype=float)
        free = np.asarray(free)

        def full(y):
            x = x0.copy()
            x[free] = y
            return x

        def fun(y):
            return self.evaluate(full(y))[0].ravel()

        def jac(y):
            J = self.evaluate(full(y))[1]
            return J.reshape(-1, J.shape[2])[:, free]

        scale = np.r_[[1e-4] * 3, [1e-10] * 3, [1e-5] * 5, [1e-5] * 6][free]
        res = least_squares(fun, x0[free], jac=jac, method="lm", x_scale=scale, xtol=1e-12,
                            ftol=1e-14, gtol=1e-14, max_nfev=max_nfev)
        return full(res.x), res


@dataclass(frozen=True)
class ChangeFit:
    """Result of :func:`fit_change` (units: ``dN`` dimensionless, ``dI / Ixx-``).

    Attributes
    ----------
    t_c : float
        Time of the change (s).
    delta, covariance, sigma : (6,), (6, 6), (6,)
        ``dN`` (:data:`CHANGE_NAMES`), its covariance with every other parameter marginalised,
        1-sigma.
    x, covariance_full : (17,), (17, 17)
        All parameters ``[phi0, omega0, rho, dN]`` and their covariance.
    x_rigid : (11,)
        The rigid fit (``dN = 0``) on the same grid.
    chi2, chi2_rigid : float
        Residual sums of squares of the two fits.
    lr : float
        ``chi2_rigid - chi2`` (the orbit held at its estimate).
    statistic, p_value : float
        The test statistic of "no change" and its chi-square(6) tail probability: ``lr``
        when the orbit is given without a covariance; with the orbit's consider covariance
        (``consider`` not None) the Wald statistic ``dN^T C^-1 dN`` with ``C`` the total
        covariance, so an orbit error that the fixed-orbit fits both absorb does not count as
        a change (``lr`` then overstates the evidence by the orbit's share).
    covariance_noise_only, consider : (6, 6)
        The two parts of ``covariance`` (``consider`` None without the orbit's covariance):
        ``C = C_noise + S P_orbit S^T``, ``S = -(J^T J)^-1 J^T J_orbit`` (as the rigid batch
        fit, :mod:`.batch_fit`), the orbit's error independent of the attitude data.
    status : int
        1 converged; 3 evaluation limit; -1 the change is not observable (singular).
    """

    t_c: float
    delta: np.ndarray
    covariance: np.ndarray
    sigma: np.ndarray
    x: np.ndarray
    covariance_full: np.ndarray
    x_rigid: np.ndarray
    chi2: float
    chi2_rigid: float
    lr: float
    p_value: float
    status: int
    message: str
    meta: dict = field(default_factory=dict)
    statistic: float | None = None
    covariance_noise_only: np.ndarray | None = None
    consider: np.ndarray | None = None

    def __post_init__(self):
        if self.statistic is None:
            object.__setattr__(self, "statistic", self.lr)
        if self.covariance_noise_only is None:
            object.__setattr__(self, "covariance_noise_only", self.covariance)

    @property
    def ratios_before(self) -> np.ndarray:
        return self.x[6:11]

    @property
    def ratios_after(self) -> np.ndarray:
        return ratios_after(self.x[6:11], self.delta)

    def bayes_factor(self, prior_sigma=None) -> dict:
        """``B01`` of "no change" over "change" with ``dN ~ N(0, prior_sigma^2 I)`` under
        "change" (Laplace = Savage–Dickey; :func:`.change_bayes.bayes_factor`; default width
        :data:`.change_bayes.PRIOR_SIGMA`)."""
        from .change_bayes import PRIOR_SIGMA, bayes_factor
        return bayes_factor(self.delta, self.covariance, self.statistic,
                            prior_sigma=PRIOR_SIGMA if prior_sigma is None else prior_sigma)

    def directed(self, g) -> dict:
        """Directed test along a change of known geometry ``dN = a g`` (``g`` (6,), e.g.
        ``dN`` per kg of a slide): GLS ``a_hat = g^T C^-1 dN / g^T C^-1 g``,
        ``sigma_a = (g^T C^-1 g)^-1/2``, ``z = a_hat / sigma_a`` (N(0, 1) without a change)."""
        g = np.asarray(g, dtype=float)
        Cig = np.linalg.solve(self.covariance, g)
        info = float(g @ Cig)
        a = float(Cig @ self.delta) / info
        s = 1.0 / math.sqrt(info)
        return {"a": a, "sigma_a": s, "z": a / s, "p_one_sided": float(stats.norm.sf(a / s))}


def _arcs(fit: ArcFit, t_c, split, orbit_columns=False):
    """The two arcs on the checked grid of the rigid set-up, split at ``t_c``."""
    _, _, t1, t2, _ = split
    r0, v0, t0 = fit.orbit[:3]
    arc = fit.arc
    if arc.dense:
        b = arc.node_t[0::2]
        b1 = np.r_[b[b < t_c], t_c]
        b2 = np.r_[t_c, b[b > t_c]]
        if b1.size < 2:
            b1 = np.array([t1[0], t_c])
        if b2.size < 2:
            b2 = np.array([t_c, t2[-1]])
        make = [(t1, b1, math.inf), (t2, b2, math.inf)]
    else:
        step = PAPER_STEP if fit.options.max_step is None else float(fit.options.max_step)
        make = [(t1, None, step), (t2, None, step)]
    return tuple(AttitudeArc(tt, (r0, v0, t0), fit.gm, max_step=ms, perturbations=fit.pert,
                             step=bb, orbit_columns=orbit_columns) for tt, bb, ms in make)


def setup(win, *, gm, orbit=None, perturbations=None, start=None, dense=True,
          step_tol=STEP_TOL, max_step=None):
    """The rigid set-up (orbit, sigmas, closed-form start, checked grid) of the batch fit."""
    if not isinstance(win, ObservationWindow):
        win = observation_window(win, None)
    fit = ArcFit(win=win, gm=gm, truth=None, seed=None, options=BatchOptions(
        orbit=orbit, start=start, max_step=max_step, consider_orbit=False, max_nfev=50,
        perturbations=perturbations, dense=dense, step_tol=step_tol))
    if start is None:
        lin = fit.closed_form(False)
        if lin is None:
            raise EstimationError("the change fit needs starting ratios: the closed-form start "
                                  "failed; pass `start=` (5,) ratios")
        rho0 = np.array(lin.x)
    else:
        rho0 = np.array(getattr(start, "x", start), dtype=float)
    x_att = np.r_[np.zeros(3), win.omega[0]]
    fit.make_arc(x_att, rho0, np.zeros(0))
    return fit, np.r_[x_att, rho0]


def fit_change(win, *, gm, t_c, orbit=None, perturbations=None, start=None, dense=True,
               max_nfev=60, step_tol=STEP_TOL, max_step=None, prepared=None,
               consider_orbit=True) -> ChangeFit:
    """Fit the attitude arc with and without a step ``dN`` at known ``t_c`` (module docstring).

    Parameters
    ----------
    win : ObservationWindow or Observations-like
        Attitude and angular-velocity samples with their sigmas (as the batch fit).
    gm : float
        Earth's GM (m^3/s^2).
    t_c : float
        Time of the change (s); >= 2 samples on each side.
    orbit, perturbations, start, dense, step_tol, max_step
        As :func:`flybyinv.invert.inertia.batch.fit_attitude_arc` (``orbit`` None: the joint
        centre-of-mass fit on the window, its covariance the consider covariance).
    consider_orbit : bool
        Add the orbit's uncertainty as a consider covariance when the orbit has one (the joint
        fit's, ``orbit=None``; a given ``{"r0", "v0", "t0", "covariance"}``; a joint
        estimate), and test "no change" with the Wald statistic of the total covariance
        (:class:`ChangeFit`). A given orbit without a covariance is taken as exact.
    prepared : (ArcFit, x11), optional
        A :func:`setup` of the same window to reuse (a profile over ``t_c``).
    """
    fit, x11 = prepared if prepared is not None else setup(
        win, gm=gm, orbit=orbit, perturbations=perturbations, start=start, dense=dense,
        step_tol=step_tol, max_step=max_step)
    split = split_times(fit.win.t, t_c)
    prob = ChangeProblem(_arcs(fit, t_c, split), t_c, fit.win.q, fit.win.omega, fit.s_att,
                         fit.s_w, fit.win.q[0], split)
    x_r, res_r = prob.solve(np.r_[x11, np.zeros(6)], np.arange(11), max_nfev)
    chi2_r = float(np.sum(prob.evaluate(x_r)[0] ** 2))
    x, res = prob.solve(x_r, np.arange(17), max_nfev)
    white, J, _, _ = prob.evaluate(x)
    chi2 = float(np.sum(white ** 2))
    cov, sv, singular = normal_inverse(J.reshape(-1, 17))
    lr = max(chi2_r - chi2, 0.0)
    cov_noise = cov
    consider = None
    cov_orb = fit.orbit[3]
    if consider_orbit and cov_orb is not None:
        Jo = prob.orbit_jacobian(x, _arcs(fit, t_c, split, orbit_columns=True))
        Jf = J.reshape(-1, 17)
        S = -cov @ (Jf.T @ Jo.reshape(-1, 6))
        consider_full = S @ np.asarray(cov_orb, dtype=float) @ S.T
        cov = cov + 0.5 * (consider_full + consider_full.T)
        consider = cov[11:17, 11:17] - cov_noise[11:17, 11:17]
    c6 = cov[11:17, 11:17]
    statistic = lr
    if consider is not None and not singular:
        statistic = float(x[11:17] @ np.linalg.solve(c6, x[11:17]))
    status = -1 if singular else (3 if (res.status == 0 or res_r.status == 0) else 1)
    msg = {1: "converged: batch fit with a mass change at t_c (LM)",
           3: "maximum number of function evaluations reached",
           -1: "not observable: the change parameters are singular on this arc"}[status]
    if status < 0:
        warnings.warn(f"fit_change: {msg}", stacklevel=2)
    return ChangeFit(
        t_c=float(t_c), delta=x[11:17], covariance=c6,
        sigma=np.sqrt(np.clip(np.diag(cov)[11:17], 0, None)), x=x, covariance_full=cov,
        x_rigid=x_r[:11], chi2=chi2, chi2_rigid=chi2_r, lr=lr,
        p_value=float(stats.chi2.sf(statistic, N_CHANGE)), status=status, message=msg,
        statistic=statistic, covariance_noise_only=cov_noise[11:17, 11:17], consider=consider,
        meta={"nfev": int(res.nfev + res_r.nfev), "propagations": prob.nprop,
              "n_samples": int(fit.win.t.size), "noise_free": fit.noise_free,
              "orbit_source": fit.orbit[4], "singular_values": sv.tolist(),
              "grid": {k: fit.step_info[k] for k in ("kappa", "steps")}})


def profile_change(win, *, gm, t_grid, **kw) -> dict:
    """The change fit at every ``t_c`` of ``t_grid`` on one set-up: ``{"t_c", "lr", "best"}``
    (``lr``: each fit's test statistic, :attr:`ChangeFit.statistic`; ``best``: the
    :class:`ChangeFit` of largest statistic, the profile-likelihood estimate of
    ``t_c`` on the grid). The maximum LR over a grid is *not* chi-square(6)."""
    keys = ("orbit", "perturbations", "start", "dense", "step_tol", "max_step")
    prepared = setup(win, gm=gm, **{k: kw[k] for k in keys if k in kw})
    fits = [fit_change(win, gm=gm, t_c=float(tc), prepared=prepared,
                       max_nfev=kw.get("max_nfev", 60),
                       consider_orbit=kw.get("consider_orbit", True)) for tc in t_grid]
    lr = np.array([f.statistic for f in fits])
    return {"t_c": np.asarray(t_grid, dtype=float), "lr": lr, "fits": fits,
            "best": fits[int(np.argmax(lr))]}

