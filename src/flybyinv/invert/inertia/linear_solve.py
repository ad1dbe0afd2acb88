"""The closed form's weighted solve at one stencil step (:mod:`flybyinv.invert.inertia.linear`).

:class:`StencilSolve` holds the data of one window and solves the Euler residual at a given
stencil spacing ``k`` (step ``k h``): the design rows, the residual covariances ``C_k`` (the
omega_dot noise of the stencil, plus the omega, attitude and position noise through the
gyroscopic and torque terms), the whitened QR solve, and with ``diagnostics`` the sandwich
covariance, the errors-in-variables bias and the Richardson truncation estimate that score the
step. Per-sample 3×3 algebra runs in :mod:`flybyinv.core.invert.euler_noise`.

What is computed once, and reused (issue 23): the per-sample maps that do not depend on the
tensor (``d(torque column)/d r_B`` of every unknown, the covariance of ``r_B``) are computed
once per window and shared by the degree-2 and degree-3 solves (:class:`SampleMaps`); the part
of ``C_k`` that does not depend on the step (omega through the gyroscopic term, attitude and
position through the torque, the second-order attitude term) once per tensor; only the stencil
term changes with ``k``.
"""

from __future__ import annotations

import numpy as np

from ...core.invert.attitude_batch import torque_and_gradient
from ...core.invert.euler import euler_design_matrix
from ...core.invert.euler_noise import (
    maccullagh_torque_gradient,
    matmul3,
    residual_cholesky,
    residual_noise_base,
)
from ..common import moments3 as M3
from ..common.stencil import spaced_derivative
from ..common.wls import (
    FLOOR_REL,
    gyro_jacobian,
    inertia_matrix,
    skew,
    that_vector,
    weighted_solve,
)
from . import linear_errors as E


def design_rows(w, wd, r_b, att_var, gm, moments3, B3):
    """Design rows (n, 3, 6 [+ 7]). ``att_var`` (n,): mean attitude variance per component
    (rad^2): the torque columns are divided by their mean shrink under random attitude errors,
    ``E[Y_l(R(e) u)] = exp(-l(l+1) sigma^2 / 2) Y_l(u)`` (degree-l pattern: 1 + 3 sigma^2 for the
    quadrupole, 1 + 6 sigma^2 for the octupole), removing that second-order bias."""
    z = np.zeros_like(w)
    r_b = np.ascontiguousarray(r_b)
    A6 = euler_design_matrix(np.ascontiguousarray(w), np.ascontiguousarray(wd), r_b, float(gm))
    if att_var is not None and np.any(att_var):
        A_tau = euler_design_matrix(z, z, r_b, float(gm))  # -torque columns only
        A6 = A6 + (3.0 * att_var)[:, None, None] * A_tau
    if not moments3:
        return A6
    D = M3.torque3_design(r_b, gm) @ B3  # (n, 3, 7)
    if att_var is not None:
        D = D * (1.0 + 6.0 * att_var)[:, None, None]
    return np.concatenate([A6, -D], axis=2)


class SampleMaps:
    """Per-sample quantities of one window that do not depend on the tensor: the noise
    variances, ``-[s]×`` and ``R^T`` (``s = R^T r_o``), the covariance of ``r_B`` from the
    attitude and position noise, and ``d(torque column)/d r_B`` of every unknown (computed at
    the first degree that asks; the degree-2 columns are the first five of degree 3)."""

    def __init__(self, r_b, s, R, s_w, s_a, s_r, gm):
        self.r_b, self.gm = r_b, float(gm)
        self.var_w, self.var_a, self.var_r = s_w ** 2, s_a ** 2, s_r ** 2
        self.minus_skew_s = -skew(s)
        self.Rt = np.ascontiguousarray(np.swapaxes(R, 1, 2))
        self.Srb = (E.congruence(skew(s), self.var_a) + E.congruence(self.Rt, self.var_r))
        self._cols = {}

    def torque_columns(self, degree):
        """``d(torque column)/d r_B`` (n, 5 [+ 7], 3, 3) of the unknowns at ``degree``."""
        if degree not in self._cols:
            if degree == 2 and 3 in self._cols:
                return self._cols[3][:, :5]
            self._cols[degree] = E.torque_column_gradients(self.r_b, self.gm, degree == 3,
                                                           M3.observable_basis())
        return self._cols[degree]


class StencilSolve:
    """Data of one window and the weighted solve at a given stencil spacing.

    The per-sample noise maps (torque gradient, gyroscopic Jacobian, torque-column gradients)
    depend on the tensor only through the weights; they are computed once, at the tensor of
    the first reweighted solve (:meth:`set_tensor`), for every sample, and indexed per spacing.
    ``fixed``: the :class:`SampleMaps` of the window (shared by the degree-2 and degree-3
    solves of one fit)."""

    def __init__(self, win, h, order, gm, moments3, s, r_b, R, s_w, s_a, s_r, fixed=None):
        self.win, self.h, self.order, self.gm, self.moments3 = win, h, order, gm, moments3
        self.s, self.r_b, self.R = s, r_b, R
        self.s_w, self.s_a, self.s_r = s_w, s_a, s_r
        self.fixed = SampleMaps(r_b, s, R, s_w, s_a, s_r, gm) if fixed is None else fixed
        self.B3 = M3.observable_basis()
        self.degree = 3 if moments3 else 2
        self.nsolve = 0
        self._cache = {}
        self.maps = None

    def set_tensor(self, x):
        """Per-sample maps at the tensor ``x`` (all samples)."""
        f = self.fixed
        Ihat = inertia_matrix(x[:5])
        m10 = self.B3 @ x[5:] if self.moments3 else None
        if m10 is None or not np.any(m10):  # degree 2 (or no octupole yet): MacCullagh
            tau, Gt = maccullagh_torque_gradient(self.r_b, Ihat, float(self.gm))
        else:
            tau, Gt = torque_and_gradient(self.r_b, that_vector(x[:5], m10), self.degree,
                                          self.gm)
        Gam = gyro_jacobian(Ihat, self.win.omega)
        Gt = np.ascontiguousarray(Gt)
        Matt, Mr = matmul3(Gt, f.minus_skew_s), -matmul3(Gt, f.Rt)  # stacked 3x3, compiled
        # second order in the attitude error (~ sigma_att^2 |tau|): the first-order torque error
        # has no component along one direction, which must not get an unbounded weight
        var_2 = (np.sum(f.var_a, axis=1) * np.linalg.norm(tau, axis=1)) ** 2
        self.maps = {
            "Ihat": Ihat, "tau": tau, "Gt": Gt, "Gam": Gam, "Matt": Matt, "Mr": Mr,
            "var_2": var_2, "base": residual_noise_base(Gam, f.var_w, Matt, f.var_a, Mr,
                                                        f.var_r, var_2),
            "Gcols": f.torque_columns(self.degree), "Srb": f.Srb,
        }

    def ladder(self):
        """Candidate spacings ``k = 1, 2, 4, ...``, the stencil span (order k h) at most a
        tenth of the window."""
        n, out, k = self.win.t.size, [], 1
        while 10 * self.order * k < n and n - 2 * self.order * k > 10 * (6 + 7 * self.moments3):
            out.append(k)
            k *= 2
        return out or [1]

    def _geometry(self, k):
        if k not in self._cache:
            idx, wd, offs, cw = spaced_derivative(self.win.omega, self.h, self.order, k)
            S_st = np.zeros_like(wd)
            for j, cj in zip(offs, cw):
                S_st += cj * cj * (self.fixed.var_w[idx + j * k] + self.fixed.var_w[idx - j * k])
            S_st /= (k * self.h) ** 2
            att_var = np.mean(self.win.sigma_att[idx] ** 2, axis=1)
            A = design_rows(self.win.omega[idx], wd, self.r_b[idx], att_var, self.gm,
                            self.moments3, self.B3)
            self._cache = {k: (idx, wd, offs, cw, S_st, A)}  # keep one spacing in memory
        return self._cache[k]

    def _factors(self, idx, S_st, wd, weights):
        """Cholesky factors (m, 3, 3) of the residual covariances: the stencil term
        ``Ihat S_st Ihat^T`` plus the step-free part (:meth:`set_tensor`); unweighted (or before
        the tensor is known), the stencil term of a unit tensor with a rounding floor."""
        if not weights or self.maps is None:
            d = np.sqrt(S_st + (FLOOR_REL * np.abs(wd)).max() ** 2)
            L = np.zeros((idx.size, 3, 3))
            for i in range(3):
                L[:, i, i] = d[:, i]
            return L
        L, ok = residual_cholesky(self.maps["Ihat"], S_st, self.maps["base"], idx)
        if not ok:
            raise np.linalg.LinAlgError("a residual covariance of the closed form is not "
                                        "positive definite")
        return L

    def second_order_var(self, idx):
        """Variance (m,) of the second-order torque error from the attitude noise,
        ``(sigma_att^2 |tau|)^2`` per component, in the weights and in the covariance alike."""
        return self.maps["var_2"][idx]

    def solve(self, k, weights=True, diagnostics=False):
        idx, wd, offs, cw, S_st, A = self._geometry(k)
        L = self._factors(idx, S_st, wd, weights)
        x, Hinv, G, white, sv, chi2, singular = weighted_solve(A, L=L, gain=diagnostics)
        self.nsolve += 1
        out = {"k": k, "x": x, "Hinv": Hinv, "G": G, "white": white, "sv": sv, "chi2": chi2,
               "singular": singular, "idx": idx, "wd": wd, "S_st": S_st}
        if not diagnostics:
            return out
        m, f = self.maps, self.fixed
        Ihat = m["Ihat"]
        n = self.win.t.size
        cov = E.sandwich(G, Ihat, m["Gam"], m["Matt"], m["Mr"], idx, offs, cw, k, self.h,
                         f.var_w, f.var_a, f.var_r)
        cov2 = E.weighted_gram(G, np.repeat(self.second_order_var(idx)[:, None], 3, axis=1))
        cov += cov2
        out["second_order_share"] = float(np.max(np.diag(cov2)[:5] / np.maximum(
            np.diag(cov)[:5], 1e-300)))
        eiv = E.eiv_bias(L, Hinv, Ihat, self.win.omega, S_st, f.var_w, m["Gt"], m["Gcols"],
                         m["Srb"], idx)
        # truncation of D_k estimated from D_2k on the samples where it exists
        trunc, out["idx2"] = np.zeros(x.size), None
        mm = self.order // 2
        if n - 2 * mm * 2 * k > 2:
            idx2, wd2, _, _ = spaced_derivative(self.win.omega, self.h, self.order, 2 * k)
            d = np.zeros_like(wd)
            pos = idx2 - idx[0]
            d[pos] = (wd2 - wd[pos]) / (2 ** self.order - 1)
            trunc = -np.tensordot(G, d @ Ihat.T, axes=([0, 1], [0, 1]))
            out["idx2"] = idx2
        # absolute errors of the ratios (i.e. relative to Ixx)
        out.update(offs=offs, cw=cw, cov=cov, eiv=eiv, trunc=trunc, score=float(np.sum(
            np.diag(cov)[:5] + trunc[:5] ** 2 + (0.1 * eiv[:5]) ** 2)))
        return out
