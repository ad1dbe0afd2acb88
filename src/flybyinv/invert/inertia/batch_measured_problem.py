"""The batch attitude fit's least-squares problem on measurements (issue 17, item 6).

Unknowns as the state-vector batch fit (:mod:`flybyinv.invert.inertia.batch_problem`)::

    x = [phi0 (3, rad), omega0 (3, rad/s, B), ratios (5), u (n_m, m)]

``q(t0) = q_ref ⊗ exp(phi0)``. The attitude arc (:class:`~flybyinv.invert.attitude.AttitudeArc`:
Euler's equation with the tidal torque along the centre-of-mass orbit) gives the attitude
``q(t_k)``, angular velocity and their variational sensitivities ``Z(t_k) = d[phi, omega](t_k)/dx``
at the union of the measurement times (``dphi`` body-frame, ``q -> q ⊗ exp(dphi)``). Each
attitude-dependent measurement (photometry, landmark imaging: :mod:`flybyinv.observe.measurements`)
is predicted at the reference point's state::

    r_o(t_k) = r_c(t_k) - R(q_k) c,      y_k = h(r_o, q_k)

and its residuals whitened by its own covariance (``value.whitener()``: per sample, or per
session for a photometric zero point); the Jacobian chains the model's partials with the arc::

    dy/dx = P_phi Z_phi + P_r R [c]× Z_phi                 (d(R c)/dphi = -R [c]×)
    dy/d(orbit0) = P_phi Z_phi,orbit + P_r Phi_r           (consider covariance only)

``c`` (the centre-of-mass offset) and the orbit are given (a joint or radar + astrometry fit's),
not fitted here. State-vector attitude and angular-velocity samples may be added "besides"
(:class:`AttitudeSamples`: the residuals of :class:`~flybyinv.invert.inertia.batch_problem.
BatchProblem`).
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from ...core.observe.observables import quat_multiply_many, quats_to_rotvecs
from ...core.rotation import quat_multiply, quats_to_matrices, rotvec_to_quat
from ...errors import EstimationError
from ...observe.measurements.base import ReferenceState, measurement_model
from ..attitude import right_jacobian
from ..common.wls import skew
from .batch_problem import x_scale


class MeasuredBlock:
    """One attitude-dependent measurement value on the arc's times (module docstring).

    ``index`` (n,) into the arc's times; ``r_c``, ``v_c`` (n, 3) the orbit there (N);
    ``stm_r`` (n, 3, 6) ``dr_c/d[r0, v0]`` or None; ``c`` (3,) the offset (m, B)."""

    def __init__(self, value, index, r_c, v_c, c, stm_r=None):
        self.value = value
        self.model = measurement_model(value)
        if not self.model.needs_attitude:
            raise EstimationError(f"{value.kind} carries no attitude information: the batch "
                                  "attitude fit takes photometry and landmark imaging (fit "
                                  "radar and astrometry with the joint orbit fit)")
        self.W = value.whitener()
        self.index = np.asarray(index)
        self.r_c, self.v_c, self.c, self.stm_r = r_c, v_c, np.asarray(c, float), stm_r
        self.rows = len(value) * value.dim

    def state(self, q, w):
        R = quats_to_matrices(np.ascontiguousarray(q))
        r = self.r_c - R @ self.c
        v = self.v_c - np.einsum("kij,kj->ki", R, np.cross(w, self.c))
        return ReferenceState(self.value.t, r, v, q, w), R

    def residuals(self, q, w):
        s, _ = self.state(q[self.index], w[self.index])
        return self.W.apply(self.value.residuals(self.model.predict(s)))

    def jacobian(self, q, w, Z, n_x, orbit=False):
        """Whitened ``d(residual)/d[x (, orbit0)]`` (rows, n_x (+ 6))."""
        k = self.index
        s, R = self.state(q[k], w[k])
        d = self.model.partials(s)
        Zphi = Z[k, 0:3, :]
        P = d["phi"] + np.einsum("kdi,kij,jl->kdl", d["r"], R, skew(self.c[None])[0])
        J = np.einsum("kdi,kip->kdp", P, Zphi)
        if orbit:
            J[:, :, n_x:] += np.einsum("kdi,kip->kdp", d["r"], self.stm_r)
        return -self.W.apply(J)


class AttitudeSamples:
    """State-vector attitude and angular-velocity samples "besides" the measurements: ``q_obs``
    (n, 4), ``w_obs`` (n, 3), their sigmas ``s_att`` (rad), ``s_w`` (rad/s), (n, 3)."""

    def __init__(self, index, q_obs, w_obs, s_att, s_w):
        self.index = np.asarray(index)
        self.q_obs = np.ascontiguousarray(q_obs)
        self.w_obs, self.s_att, self.s_w = w_obs, s_att, s_w
        self.rows = 6 * self.index.size

    def residuals(self, q, w):
        k = self.index
        dq = quat_multiply_many(q[k] * np.array([1.0, -1.0, -1.0, -1.0]), self.q_obs)
        return np.concatenate([quats_to_rotvecs(dq) / self.s_att,
                               (self.w_obs - w[k]) / self.s_w], axis=1).ravel()

    def jacobian(self, q, w, Z, n_x, orbit=False):
        k = self.index
        J = np.concatenate([-Z[k, 0:3, :] / self.s_att[:, :, None],
                            -Z[k, 3:6, :] / self.s_w[:, :, None]], axis=1)
        return J.reshape(-1, J.shape[2])


class MeasuredAttitudeProblem:
    """Whitened residuals and Jacobian of the batch fit on measurements (module docstring).

    Parameters
    ----------
    arc : AttitudeArc
        On the union of the blocks' times (``arc.t``).
    blocks : list of MeasuredBlock and AttitudeSamples
    q_ref : (4,)
        Reference attitude of ``phi0``.
    n_m : int
        Degree-3 moment coordinates fitted (0 or 7).
    """

    CACHE = 4

    def __init__(self, arc, blocks, q_ref, n_m):
        self.arc = arc
        self.blocks = list(blocks)
        self.q_ref = np.asarray(q_ref, dtype=float)
        self.n_m = int(n_m)
        self.n_x = 11 + self.n_m
        self._cache = {}
        self.nprop = 0
        self.prior_u = None

    def unpack(self, x):
        phi, w0, ratios, u = x[0:3], x[3:6], x[6:11], x[11:11 + self.n_m]
        q0 = quat_multiply(self.q_ref, rotvec_to_quat(np.ascontiguousarray(phi)))
        return q0, w0, ratios, u

    def propagate(self, x, sens=True, orbit=False):
        """``q (N, 4), omega (N, 3), Z (N, 6, P)`` on the arc's times (cached by ``x``)."""
        key = x.tobytes() + bytes([sens, orbit])
        if key not in self._cache:
            q0, w0, ratios, u = self.unpack(x)
            n_o = 6 if orbit else 0
            Z0 = np.zeros((6, self.n_x + n_o))
            Z0[0:3, 0:3] = right_jacobian(x[0:3])
            Z0[3:6, 3:6] = np.eye(3)
            if len(self._cache) >= self.CACHE:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = self.arc.propagate(q0, w0, ratios, u, Z0, sens=sens,
                                                  orbit=orbit)
            self.nprop += 1
        return self._cache[key]

    def fun(self, x):
        q, w, _ = self.propagate(x, sens=False)
        return np.concatenate([b.residuals(q, w) for b in self.blocks])

    def white(self, x):
        """Whitened residuals as (rows, 1), time order within each block."""
        return self.fun(x)[:, None]

    def jac(self, x, orbit=False):
        q, w, Z = self.propagate(x, sens=True, orbit=orbit)
        return np.vstack([b.jacobian(q, w, Z, self.n_x, orbit) for b in self.blocks])

    def solve(self, x0, max_nfev, xtol=1e-12, ftol=1e-14):
        """Levenberg–Marquardt (``scipy.optimize.least_squares``, MINPACK) from ``x0``."""
        return least_squares(self.fun, np.asarray(x0, dtype=float), jac=self.jac, method="lm",
                             x_scale=x_scale(self.n_m), xtol=xtol, ftol=ftol, gtol=1e-14,
                             max_nfev=max_nfev)
