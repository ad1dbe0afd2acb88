"""The batch fit's least-squares problem: whitened residuals, their Jacobian, and one LM solve.

Unknowns ``x = [phi0 (3, rad), omega0 (3, rad/s), ratios (5), u (n_m, m)]``
(:mod:`flybyinv.invert.inertia.batch`); residuals, each divided by its 1-sigma::

    attitude:  Log(q_model(t_k)^-1 ⊗ q_obs(t_k)) / sigma_att       (body-frame rotation vector)
    omega:     (omega_obs(t_k) - omega_model(t_k)) / sigma_omega

with the exact Jacobian from the variational equations of the attitude arc
(:class:`flybyinv.invert.attitude.AttitudeArc`).

Solvers (issue 23). ``solve(method="gn")`` (the continuous-arc path of the batch fit): Gauss-Newton,
each iteration one propagation with its sensitivities and the Cholesky factor of the whitened
normal matrix,
stopping when a step would move no unknown by more than :data:`GN_STEP_SIGMA` of its formal
sigma (the solution is then the evaluated point, so the covariance reuses its Jacobian), or
applying a last step below :data:`GN_FINAL_SIGMA` to the linearised residuals (2 propagations
per degree on the paper window instead of 3); the propagations after the first carry the orbit
columns of the consider covariance. It falls back to
Levenberg-Marquardt from the same start when the chi-square grows or the iteration does not
settle. ``method="lm"``: MINPACK's LM (the staged multi-start fits, and the fall-back): it
re-factorises the 48,006 x 11-18 Jacobian unblocked at every trial step and needs ~12
evaluations per fit where Gauss-Newton needs 3-4.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import OptimizeResult, least_squares

from ...core.observe.observables import quat_multiply_many, quats_to_rotvecs
from ...core.rotation import quat_multiply, rotvec_to_quat
from ..attitude import right_jacobian

GN_STEP_SIGMA = 1e-6
"""Gauss-Newton stops when its next step would move no unknown by more than this fraction of
its formal sigma (the fitted point is then within that of the minimum)."""
GN_FINAL_SIGMA = 1e-2
"""A Gauss-Newton step below this fraction of sigma is the last: it is applied with the
residuals and Jacobian linearised from the evaluated point (``r + J dx``; the iteration
converges quadratically, so the result is within ~``GN_FINAL_SIGMA^2`` sigma of the minimum,
1e-7 sigma measured), without a propagation at the new point. The propagations after the first
carry the orbit columns (the consider covariance's Jacobian comes with the last one)."""


def x_scale(n_m: int) -> np.ndarray:
    """Typical sizes of the unknowns (MINPACK's initial trust region is 100 ``x_scale``):
    attitude 1e-4 rad, omega 1e-10 rad/s, ratios 1e-5, moments 1 m."""
    return np.r_[[1e-4] * 3, [1e-10] * 3, [1e-5] * 5, [1.0] * n_m]


class BatchProblem:
    """Whitened residuals and Jacobian of the batch fit for a given arc and data.

    Parameters
    ----------
    arc : AttitudeArc
        Orbit, RK4 grid and torque model.
    q_obs, w_obs : ndarray (n, 4), (n, 3)
        Observed attitude (B -> N, scalar first) and angular velocity (rad/s, B).
    s_att, s_w : ndarray (n, 3)
        Their 1-sigma (rad, rad/s).
    q_ref : (4,)
        Reference attitude of ``phi0`` (``q(t0) = q_ref ⊗ exp(phi0)``).
    n_m : int
        Degree-3 moment coordinates fitted (0 or 7).
    """

    CACHE = 4
    """Evaluations kept (by ``x``)."""

    def __init__(self, arc, q_obs, w_obs, s_att, s_w, q_ref, n_m):
        self.arc = arc
        self.q_obs = np.ascontiguousarray(q_obs)
        self.w_obs = w_obs
        self.s_att, self.s_w = s_att, s_w
        self.q_ref = np.asarray(q_ref, dtype=float)
        self.n_m = int(n_m)
        self.n_x = 11 + self.n_m
        self._cache = {}
        self.nprop = 0
        self._gn_nfev = 0
        self._neg_s_att = -np.asarray(s_att, dtype=float)[:, :, None]
        self._neg_s_w = -np.asarray(s_w, dtype=float)[:, :, None]

    def unpack(self, x):
        phi, w0, ratios, u = x[0:3], x[3:6], x[6:11], x[11:11 + self.n_m]
        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(phi)))
        return q0, w0, ratios, u

    def _initial_sens(self, phi, n_o):
        Z0 = np.zeros((6, self.n_x + n_o))
        Z0[0:3, 0:3] = right_jacobian(phi)
        Z0[3:6, 3:6] = np.eye(3)
        return Z0

    def evaluate(self, x, orbit=False):
        """``(white residuals (n, 6), Jacobian (n, 6, P), q, omega)``, cached for the last
        ``CACHE`` points (a multi-start's solutions are revisited by the covariance)."""
        key = x.tobytes() + bytes([orbit])
        if key in self._cache:
            return self._cache[key]
        with_orbit = x.tobytes() + bytes([True])
        if not orbit and with_orbit in self._cache:  # the same propagation, orbit columns on
            white, J, q, w = self._cache[with_orbit]
            return white, J[:, :, :self.n_x], q, w
        q0, w0, ratios, u = self.unpack(x)
        n_o = 6 if orbit else 0
        q, w, Z = self.arc.propagate(q0, w0, ratios, u, self._initial_sens(x[0:3], n_o),
                                     sens=True, orbit=orbit)
        self.nprop += 1
        dq = quat_multiply_many(q * np.array([1.0, -1.0, -1.0, -1.0]), self.q_obs)
        e_att = quats_to_rotvecs(dq)
        n = e_att.shape[0]
        white = np.empty((n, 6))
        np.divide(e_att, self.s_att, out=white[:, 0:3])
        np.subtract(self.w_obs, w, out=white[:, 3:6])
        white[:, 3:6] /= self.s_w
        # -Z / sigma, written in place (-(a / b) is a / (-b) exactly)
        J = np.empty((n, 6, Z.shape[2]))
        np.divide(Z[:, 0:3, :], self._neg_s_att, out=J[:, 0:3, :])
        np.divide(Z[:, 3:6, :], self._neg_s_w, out=J[:, 3:6, :])
        if len(self._cache) >= self.CACHE:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = (white, J, q, w)
        return white, J, q, w

    prior_u = None
    prior_w = None

    def set_prior(self, u, sigma):
        """Gaussian prior on the moment coordinates (pseudo-observations ``(u - u_p)/sigma``)."""
        self.prior_u = np.asarray(u, dtype=float)
        self.prior_w = 1.0 / np.broadcast_to(np.asarray(sigma, dtype=float), self.prior_u.shape)

    def prior_rows(self, x, n_cols):
        """Residuals (7,) and Jacobian rows (7, n_cols) of the prior (empty without one)."""
        if self.prior_u is None:
            return np.zeros(0), np.zeros((0, n_cols))
        r = (x[11:11 + self.n_m] - self.prior_u) * self.prior_w
        J = np.zeros((self.n_m, n_cols))
        J[:, 11:11 + self.n_m] = np.diag(self.prior_w)
        return r, J

    def fun(self, x):
        return np.concatenate([self.evaluate(x)[0].ravel(), self.prior_rows(x, x.size)[0]])

    def jac(self, x):
        J = self.evaluate(x)[1]
        return np.vstack([J.reshape(-1, J.shape[2]), self.prior_rows(x, J.shape[2])[1]])

    def solve(self, x0, max_nfev, xtol=1e-12, ftol=1e-14, method="lm", orbit_columns=False):
        """Least squares from ``x0``: ``method`` "lm" (Levenberg–Marquardt,
        ``scipy.optimize.least_squares``, MINPACK; ``xtol``, ``ftol``: its relative step and
        chi-square-reduction tolerances) or "gn" (Gauss-Newton, LM when it does not settle;
        ``orbit_columns``: its last propagations carry the orbit columns)."""
        x0 = np.asarray(x0, dtype=float)
        if method == "gn":
            res = self._gauss_newton(x0, max_nfev, orbit_columns)
            if res is not None:
                return res
            max_nfev = max(1, max_nfev - self._gn_nfev)
        return least_squares(self.fun, x0, jac=self.jac, method="lm",
                             x_scale=x_scale(self.n_m), xtol=xtol, ftol=ftol, gtol=1e-14,
                             max_nfev=max_nfev)

    def _normal(self, x, orbit):
        """``(G = J^T J, g = J^T r, r^T r)`` of the whitened rows at ``x`` (prior included),
        from the full Jacobian in place (with orbit columns: their rows and columns dropped
        from the small product, no copy of the tall matrix)."""
        white, J = self.evaluate(x, orbit=orbit)[:2]
        P = self.n_x
        Jf = J.reshape(-1, J.shape[2])  # a view: J is contiguous (n, 6, P [+ 6])
        G = (Jf.T @ Jf)[:P, :P]
        g = (white.ravel() @ Jf)[:P]
        rr = float(white.ravel() @ white.ravel())
        r_p, J_p = self.prior_rows(x, P)
        if r_p.size:
            G, g, rr = G + J_p.T @ J_p, g + r_p @ J_p, rr + float(r_p @ r_p)
        return G, g, rr, white

    def _gauss_newton(self, x0, max_nfev, orbit_columns):
        """Gauss-Newton from ``x0`` (module docstring); an ``OptimizeResult`` like
        ``least_squares``' (``status`` 3: settled), or None (chi-square grew, rank-deficient,
        or not settled in ``max_nfev`` propagations).

        Each step from the Cholesky factor of the column-scaled normal matrix: squaring the
        condition number costs the step accuracy only relative to the step itself, which the
        next iteration corrects (the covariance is taken by QR: ``normal_inverse``); a
        normal matrix that is not numerically positive definite (relative pivots below 1e-6,
        condition above ~1e12) is left to LM."""
        P = self.n_x
        x, orbit = x0, False
        G, g, cost, white = self._normal(x, orbit)
        self._gn_nfev = nfev = 1
        while True:
            scale = np.sqrt(np.diag(G))
            scale[scale == 0] = 1.0
            try:
                R = np.linalg.cholesky(G / np.outer(scale, scale)).T
            except np.linalg.LinAlgError:
                return None
            dR = np.abs(np.diag(R))
            if not np.all(dR > 1e-6 * dR.max()):
                return None
            R_inv = solve_triangular(R, np.eye(P))
            step = -(R_inv @ (R_inv.T @ (g / scale)))
            sigma = np.linalg.norm(R_inv, axis=1)  # formal 1-sigma of the scaled unknowns
            moves = float(np.max(np.abs(step) / sigma))
            if moves <= GN_STEP_SIGMA:
                r_p = self.prior_rows(x, P)[0]
                return OptimizeResult(
                    x=x, cost=0.5 * cost, fun=np.concatenate([white.ravel(), r_p]), status=3,
                    success=True, nfev=nfev, njev=nfev,
                    message=f"Gauss-Newton: the next step is {moves:.1e} sigma "
                            f"(<= {GN_STEP_SIGMA:g})")
            if moves <= GN_FINAL_SIGMA and (orbit or not orbit_columns):
                return self._last_step(x, step / scale, orbit, moves, nfev)
            if nfev >= max_nfev:
                return None
            orbit = orbit_columns
            x_new = x + step / scale
            G_new, g_new, cost_new, white_new = self._normal(x_new, orbit)
            self._gn_nfev = nfev = nfev + 1
            if not cost_new <= cost * (1.0 + 1e-9):
                return None
            x, G, g, cost, white = x_new, G_new, g_new, cost_new, white_new

    def _last_step(self, x, dx, orbit, moves, nfev):
        """The result ``x + dx`` with the evaluation at ``x`` linearised to it (residuals
        ``r + J dx``, the same Jacobian and model attitude), cached as the evaluation at the
        new point (:data:`GN_FINAL_SIGMA`)."""
        white, J, q, w = self.evaluate(x, orbit=orbit)
        x_f = x + dx
        white_f = white + J[:, :, :self.n_x] @ dx
        key = x_f.tobytes() + bytes([orbit])
        if len(self._cache) >= self.CACHE:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = (white_f, J, q, w)
        r_p = self.prior_rows(x_f, self.n_x)[0]
        fun = np.concatenate([white_f.ravel(), r_p])
        return OptimizeResult(
            x=x_f, cost=0.5 * float(fun @ fun), fun=fun, status=3, success=True, nfev=nfev,
            njev=nfev, message=f"Gauss-Newton: the last step ({moves:.1e} sigma <= "
                               f"{GN_FINAL_SIGMA:g}) applied to the linearised residuals")
