"""The paper's centre-of-mass inversion: Kepler-orbit fit (Sec. 2.4.2, Eqs. 13–16) by PSO.

For a trial offset ``rho`` (m, in B) the observed reference-point states are moved to the trial
centre of mass (Eqs. 13–14), the state at the *first* sample starts an analytic Kepler orbit
(Eq. 15, universal variables), and ``J(rho) = sum_k |r_pre(t_k) - r_c_obs(t_k)|^2`` (Eq. 16, m^2)
is minimised by the paper's PSO inside the body's bounding box. The inertia tensor does not enter
Eqs. 13–16; it is accepted (``inertia=``) only to follow the paper's sequence (Sec. 2.5: "we first
invert for I, then fix I to invert for rho_c") and recorded in ``meta``.

Model error: the centre of mass moves on a Kepler orbit only if the body's extent does not couple
back into its orbit (paper assumption 3). The quadrupole force of a 250 m body perturbs the
acceleration by ~ GM/r^2 (a/r)^2, i.e. ~1e-11 m/s^2 at 3.8e7 m (~1e-3 m over 1e4 s) but
~3e-15 m/s^2 beyond 3e8 m; sub-millimetre offsets need a window far from Earth.

Speed (issue 7 item 8). The residual ``e_k(rho) = r_pre(t_k) - r_c_obs(t_k)`` is smooth in
``rho``, and over the body's bounding box (metres against an orbit of 1e7-1e9 m) a low-degree
polynomial in ``rho`` reproduces it to the rounding of ``r_pre`` itself.
:class:`PolynomialKeplerFit` interpolates every sample's residual by a tensor-product cubic
(Chebyshev basis, 4 Chebyshev nodes per axis of the box: 64 exact evaluations), stacks the 64
coefficients of every sample into a (3n, 64) matrix and keeps its triangular QR factor ``R``:
``J(rho) = |R T(rho)|^2`` exactly for the interpolant, with no cancellation near the minimum (as
the inertia fitness). A swarm evaluation then costs 64×64 per particle whatever the number of
samples, instead of ``n`` Kepler solves. The surrogate is *checked* against the exact Eq. 16
(:class:`KeplerFit`, warm-started universal-variable Newton solves, kernel
:mod:`flybyinv.core.invert.kepler_fit`) at 14 points of the box and at the PSO's answer; if
``|J_poly - J|`` exceeds ``1e-3 sigma_r^2 + 1e-7 J`` anywhere (:func:`surrogate_agrees`; a
thousandth of a unit of chi-square near the minimum; plus, for noisy data, the exact ``J``'s own
rounding error, :data:`SURROGATE_ROUNDING`), the PSO is rerun on the exact
objective (``meta['objective']`` says which one was minimised; the reported ``fitness`` is always
the exact ``J``; ``history_f`` is the minimised objective's).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import replace

import numpy as np
from scipy.linalg.lapack import dgeqrf

from ...core.invert.kepler_fit import (
    chebyshev_cubic_cost,
    kepler_fit_cost,
    kepler_fit_residual_matrix,
    kepler_fit_residuals,
    universal_anomalies,
)
from ...core.kepler import kepler_propagate
from ...core.rotation import quats_to_matrices
from ...errors import EstimationError, ObservabilityWarning
from ..common.estimate import COM_STATUS, ComOffsetEstimate
from ..common.options import choice, option, options_class, real
from ..common.pso import PsoOptions, pso_minimize
from ..common.trust import BOUND_TOL, check_bounds


class KeplerFit:
    """Eq. 16 as a swarm fitness, ``fit(X (m, 3)) -> J (m,)`` in m^2.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times (s), increasing (uniform sampling not required).
    r_o, v_o : ndarray, shape (n, 3)
        Observed reference-point position (m) and velocity (m/s) in N.
    q : ndarray, shape (n, 4)
        Unit attitude quaternions, scalar first, B -> N.
    omega : ndarray, shape (n, 3)
        Angular velocity in B (rad/s).
    gm : float
        Earth's GM (m^3/s^2).
    """

    def __init__(self, t, r_o, v_o, q, omega, gm):
        self.dt = np.ascontiguousarray(t - t[0], dtype=np.float64)
        self.r_o = np.ascontiguousarray(r_o, dtype=np.float64)
        self.v_o = np.ascontiguousarray(v_o, dtype=np.float64)
        self.omega = np.ascontiguousarray(omega, dtype=np.float64)
        self.Rm = quats_to_matrices(np.ascontiguousarray(q, dtype=np.float64))
        self.gm = float(gm)
        self.chi_ref = universal_anomalies(self.r_o[0], self.v_o[0], self.dt, self.gm)
        grad = np.empty((self.dt.size, 3))
        step = 1.0  # m; only a Newton guess, any step of the order of the offset works
        for i in range(3):
            e = np.zeros(3)
            e[i] = step
            cp = universal_anomalies(*self.initial_state(e), self.dt, self.gm)
            cm = universal_anomalies(*self.initial_state(-e), self.dt, self.gm)
            grad[:, i] = (cp - cm) / (2.0 * step)
        self.chi_grad = grad

    def initial_state(self, rho):
        """Eqs. 13–14 at the first sample: trial centre-of-mass ``(r0, v0)`` in N."""
        R0 = self.Rm[0]
        return self.r_o[0] + R0 @ rho, self.v_o[0] + R0 @ np.cross(self.omega[0], rho)

    def _args(self):
        return (self.dt, self.r_o, self.v_o, self.Rm, self.omega, self.chi_ref, self.chi_grad,
                self.gm)

    def __call__(self, X) -> np.ndarray:
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=np.float64)
        return kepler_fit_cost(X, *self._args())

    def residuals(self, rho) -> np.ndarray:
        """``r_pre(t_k) - r_c_obs(t_k)`` (n, 3), m, in N."""
        return kepler_fit_residuals(np.asarray(rho, dtype=np.float64), *self._args())

    def cost_naive(self, rho) -> float:
        """Eq. 16 with :func:`~flybyinv.core.kepler.kepler_propagate` (reference, O(n) cold
        Kepler solves)."""
        rho = np.asarray(rho, dtype=np.float64)
        r0, v0 = self.initial_state(rho)
        r_pre, _ = kepler_propagate(r0, v0, self.dt, self.gm)
        r_obs = self.r_o + np.einsum("kij,j->ki", self.Rm, rho)
        return float(np.sum((r_pre - r_obs) ** 2))

    def jacobian(self, rho, step=1.0) -> np.ndarray:
        """``d(residuals)/d(rho)`` (3n, 3) by central differences (dimensionless)."""
        rho = np.asarray(rho, dtype=np.float64)
        cols = []
        for i in range(3):
            e = np.zeros(3)
            e[i] = step
            cols.append(((self.residuals(rho + e) - self.residuals(rho - e)) / (2 * step)).ravel())
        return np.stack(cols, axis=1)


SURROGATE_CHI2 = 1e-3
"""The surrogate must agree with the exact Eq. 16 to this fraction of a unit of chi-square,
``1e-3 sigma_r^2`` (m^2; sigma_r the RMS position sigma) near the minimum ..."""
SURROGATE_RTOL = 1e-7
"""... and to this fraction of ``J`` far from it (at the box corners ``J`` is ~1e3 times its
minimum; the interpolant's error there is ~1e-9 of ``J``, measured in bench/bench_com_pso.py).
Noise-free data (every sigma zero) have no statistical scale: the check at the answer then
fails and the exact objective is used."""


NODES = np.cos(np.pi * (2 * np.arange(4) + 1) / 8.0)
"""Chebyshev nodes (4 per axis) of the surrogate's interpolation grid on [-1, 1]."""


def _basis(S) -> np.ndarray:
    """(m, 64) tensor-product Chebyshev polynomials ``T_a(s1) T_b(s2) T_c(s3)``, a, b, c <= 3."""
    V = [np.polynomial.chebyshev.chebvander(S[:, i], 3) for i in range(3)]
    return np.einsum("ma,mb,mc->mabc", *V).reshape(S.shape[0], 64)


GRID = np.stack(np.meshgrid(NODES, NODES, NODES, indexing="ij"), axis=-1).reshape(-1, 3)
"""The 64 interpolation nodes on [-1, 1]^3."""

_BASIS_INV_T = np.ascontiguousarray(np.linalg.inv(_basis(GRID)).T)
"""``B^-T`` of the nodes' basis matrix ``B = _basis(GRID)`` (a constant, condition ~8)."""


class PolynomialKeplerFit:
    """Eq. 16 with each sample's residual replaced by its tensor-product cubic interpolant in
    ``rho`` over ``bounds`` (module docstring). ``fit(X (m, 3)) -> J (m,)`` in m^2, like
    :class:`KeplerFit`.

    Set-up (issue 23): the residuals ``F`` (64, 3n) at the nodes in one compiled call, the
    triangular factor ``R_F`` of ``F^T`` (LAPACK ``dgeqrf`` in place), then ``R`` = the factor
    of the 64x64 ``R_F B^-T``: the coefficients are ``B^-1 F``, so ``coef^T = Q_F (R_F B^-T)``
    and ``|coef^T T(s)| = |R T(s)|`` without forming ``B^-1 F`` (a solve with 3n right-hand
    sides) or factoring it (the same ``R`` up to row signs and rounding). Evaluation: one
    compiled loop (:func:`~flybyinv.core.invert.kepler_fit.chebyshev_cubic_cost`).

    Parameters
    ----------
    exact : KeplerFit
        The exact objective (its residuals are evaluated at the 64 grid points).
    bounds : ndarray, shape (3, 2)
        The box (m, B) over which the cubic interpolates.
    """

    def __init__(self, exact: KeplerFit, bounds):
        b = np.asarray(bounds, dtype=float)
        self.centre = 0.5 * (b[:, 0] + b[:, 1])
        self.half = 0.5 * (b[:, 1] - b[:, 0])
        P = np.ascontiguousarray(self.centre + self.half * GRID)
        F = kepler_fit_residual_matrix(P, *exact._args())          # (64, 3n), C order
        qr, _tau, _work, info = dgeqrf(F.T, overwrite_a=1)          # F^T is Fortran order
        if info != 0:  # pragma: no cover - LAPACK argument error
            raise np.linalg.LinAlgError(f"dgeqrf failed (info {info})")
        r_f = np.triu(qr[:64])
        R = np.linalg.qr(r_f @ _BASIS_INV_T, mode="r")
        # fewer than 64 residual components (a window of < 22 samples): zero rows, no change
        self.r_factor = np.ascontiguousarray(np.vstack([R, np.zeros((64 - R.shape[0], 64))]))
        self.n_samples = F.shape[1] // 3

    def __call__(self, X) -> np.ndarray:
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=np.float64)
        return chebyshev_cubic_cost(X, self.centre, self.half, self.r_factor)

    def reference(self, X) -> np.ndarray:
        """The same ``|R T(s)|^2`` in numpy (``chebvander``, ``einsum``, BLAS), for the tests."""
        S = (np.atleast_2d(np.asarray(X, dtype=float)) - self.centre) / self.half
        Y = _basis(S) @ self.r_factor.T
        return np.einsum("ij,ij->i", Y, Y)


SURROGATE_ROUNDING = 64.0
"""The exact Eq. 16 has a rounding error of its own: each residual component is a difference
of ~|r_o| (3e8 m) quantities, exact to a few ``eps |r_o|`` (~1e-7 m), so ``J = sum e^2`` is
exact to ~``2 eps |r_o| sqrt(J)`` times a few and jumps by that much between offsets 1e-6 m
apart, where the interpolant is smooth (measured on the paper-section-3.3 draws with
``sigma_r = 0``: the exact ``J`` scatters by up to 18 ``eps |r_o| sqrt(J)`` around the PSO's
answer and the surrogate differs from it by up to 10; docs/campaigns.md). A difference below
``SURROGATE_ROUNDING eps max|r_o| sqrt(J)`` (m^2) cannot be told from that error, so it is
added to the tolerance of :func:`surrogate_agrees` for noisy data. It decides only where
``sigma_r`` is ~0 and ``J`` small (position noise off, attitude noise on: ``1e-7 J`` is then
below the exact objective's own resolution and the check failed on rounding alone, rerunning
the swarm on the exact objective, ~30x the cost, for an answer that differs by ~1e-6 of its
scatter)."""


def surrogate_agrees(exact, quad, points, sigma_r, rounding=True) -> tuple[bool, float]:
    """``(ok, worst |J_poly - J| / tolerance)`` at ``points`` (m, 3), tolerance
    ``SURROGATE_CHI2 sigma_r^2 + SURROGATE_RTOL J`` (m^2), plus the exact objective's rounding
    ``SURROGATE_ROUNDING eps max|r_o| sqrt(J)`` when ``rounding`` (noisy data)."""
    je, jq = exact(points), quad(points)
    tol = SURROGATE_CHI2 * sigma_r ** 2 + SURROGATE_RTOL * je
    if rounding:
        scale = np.finfo(float).eps * float(np.max(np.abs(exact.r_o)))
        tol = tol + SURROGATE_ROUNDING * scale * np.sqrt(np.maximum(je, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        worst = float(np.max(np.where(tol > 0, np.abs(jq - je) / tol, np.inf)))
    return worst <= 1.0, worst


def _check_points(bounds, gen) -> np.ndarray:
    """The 8 corners, the centre and 5 uniform points of the box (m, 3)."""
    b = np.asarray(bounds, dtype=float)
    corners = np.array([[b[0, i], b[1, j], b[2, k]] for i in (0, 1) for j in (0, 1)
                        for k in (0, 1)])
    inner = b[:, 0] + gen.random((5, 3)) * (b[:, 1] - b[:, 0])
    return np.vstack([corners, 0.5 * (b[:, 0] + b[:, 1])[None], inner])


def _x0_shape(name, v):
    if v is not None and np.ndim(v) != 2:
        raise EstimationError(f"`{name}` must have shape (n_particles, 3), got {np.shape(v)}")


@options_class
class PaperPsoComOptions(PsoOptions):
    """Options of ``invert_com_offset(method="paper-pso")``: Eq. 16 minimised by the paper's
    PSO over the body's bounding box (Sec. 2.4.2)."""

    method = "paper-pso"
    std_max_frac: float = option(0.01, "float", "conditioning test: largest predicted 1-sigma "
                                 "as a fraction of the box width (status -2 above)",
                                 check=real(nonneg=True))
    x0: np.ndarray | None = option(None, "(n_particles, 3) or None", "initial swarm (m, B); "
                                   "None: uniform in the box", check=_x0_shape)
    bound_tol: float = option(BOUND_TOL, "float", "a solution within this fraction of the box "
                              "width of a face is status -4", check=real(nonneg=True))
    objective: str = option("auto", "str", "'auto': the PSO minimises a cubic surrogate of Eq. "
                            "16 checked against the exact objective; 'exact': always the exact "
                            "one", check=choice("auto", "exact"))

    def validate(self):
        if self.x0 is not None and np.shape(self.x0) != (self.n_particles, 3):
            raise EstimationError(f"`x0` must have shape (n_particles, 3), got "
                                  f"{np.shape(self.x0)}")


def paper_pso(win, *, gm, bounds, inertia=None, truth=None, gen, seed,
              options: PaperPsoComOptions | None = None) -> ComOffsetEstimate:
    """Engine of ``invert_com_offset(method="paper-pso")``; inputs validated by the front end.

    ``x0`` defaults to uniform in the bounding box (the paper initialises within the body's
    volume). Observability (status -2): the linearised 1-sigma of each component for white
    position noise ``max(rms sigma_r, eps max|r_o|)`` must be below ``std_max_frac`` of the box
    width; otherwise the answer comes with an :class:`~flybyinv.errors.ObservabilityWarning`.
    A solution within ``bound_tol`` (fraction of the width) of a face of the box is status -4
    with an :class:`~flybyinv.errors.EstimateWarning` (the centre of mass lies inside the body,
    so a solution on the bounding box's face says the fit wanted to leave it).

    ``objective``: "auto" (default) minimises the checked cubic surrogate of Eq. 16
    (:class:`PolynomialKeplerFit`; the exact objective when the check fails), "exact" always the
    exact one (the paper's cost: one Kepler solve per sample per particle).
    """
    t_wall = time.perf_counter()
    o = PaperPsoComOptions() if options is None else options
    fit = KeplerFit(win.t, win.r_o, win.v_o, win.q, win.omega, gm)
    settings = {**o.pso_settings(), "x0": o.x0}
    sig_r = float(np.sqrt(np.mean(np.asarray(win.sigma_r) ** 2)))
    check_gen = np.random.default_rng(0)  # fixed check points: the swarm's stream is untouched
    used, worst = "exact", None
    noisy = any(np.nansum(getattr(win, s)) for s in  # as the front end's noise-free test
                ("sigma_r", "sigma_v", "sigma_att", "sigma_omega"))
    if o.objective == "auto":
        quad = PolynomialKeplerFit(fit, bounds)
        ok, worst = surrogate_agrees(fit, quad, _check_points(bounds, check_gen), sig_r,
                                     rounding=noisy)
        if ok:
            gen_state = gen.bit_generator.state
            res = pso_minimize(quad, bounds, rng=gen, **settings)
            ok, w2 = surrogate_agrees(fit, quad, res.x[None], sig_r, rounding=noisy)
            worst = max(worst, w2)
            if ok:
                used = "cubic surrogate of Eq. 16 (checked)"
            else:
                gen.bit_generator.state = gen_state  # rerun on the same stream
    if used == "exact":
        res = pso_minimize(fit, bounds, rng=gen, **settings)
    res = replace(res, fun=float(fit(res.x[None])[0]))
    jac = fit.jacobian(res.x)
    sv = np.linalg.svd(jac, compute_uv=False)
    floor_r = max(sig_r, np.finfo(float).eps * float(np.max(np.abs(win.r_o))))
    with np.errstate(divide="ignore", invalid="ignore"):
        try:
            std = floor_r * np.sqrt(np.diag(np.linalg.inv(jac.T @ jac)))
        except np.linalg.LinAlgError:
            std = np.full(3, np.inf)
    width = bounds[:, 1] - bounds[:, 0]
    status = res.status
    if np.any(~(std <= o.std_max_frac * width)):
        status = -2
        warnings.warn(f"centre-of-mass offset: {COM_STATUS[status]}", ObservabilityWarning,
                      stacklevel=3)
    errors = None if truth is None else res.x - truth
    meta = {"bound_tol": o.bound_tol, "objective": used, "surrogate_check_worst": worst}
    status = check_bounds(meta, status, "paper-pso centre-of-mass offset", res.x, bounds,
                          ("rho_x", "rho_y", "rho_z"), o.bound_tol)
    meta.update({
        "window_s": [float(win.t[0]), float(win.t[-1])], "n_samples_used": int(win.t.size),
        "gm": gm, "bounds_m": bounds.tolist(), "pso_status": res.status,
        "pso_wall_time_s": res.wall_time,
        "jacobian_singular_values": sv.tolist(), "predicted_std_m": std.tolist(),
        "position_noise_floor_m": floor_r,
        "inertia_ratios_fixed": None if inertia is None else np.asarray(inertia).tolist(),
        "initial_state": "first observation (paper Eq. 13-14)",
        "pso_settings": o.pso_settings(),
    })
    return ComOffsetEstimate(
        x=res.x, truth=truth, errors=errors, fitness=res.fun, nit=res.nit, nfev=res.nfev,
        wall_time=time.perf_counter() - t_wall, method="paper-pso", seed=seed, status=status,
        message=COM_STATUS[status], history_x=res.history_x, history_f=res.history_f,
        covariance=None,
        covariance_reason="paper-pso gives no formal covariance (the initial state is pinned to "
                          "the first noisy observation, so residuals are correlated); "
                          "meta['predicted_std_m'] is a white-noise linearised guide only",
        meta=meta)
