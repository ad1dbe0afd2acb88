"""Particle swarm optimisation exactly as the paper's Sec. 2.5 (Eqs. 17–18).

The paper fixes: 50 particles, inertia weight ``w`` decreasing linearly from 0.8 to 0.4 over the
iterations, ``c1 = c2 = 1.5``, at most 2000 iterations, global-best topology. It leaves open the
random numbers, the initial velocities, the bounds handling and the convergence test; the choices
made here (all documented on :func:`pso_minimize`) are:

* ``r1``, ``r2`` in Eq. 17 are uniform on [0, 1), drawn at every iteration. The paper typesets
  them as scalars (``r_1^t``, not bold like the vectors), so by default (``r_mode="particle"``)
  each particle draws one scalar pair per iteration. That makes the update rotation-invariant:
  it does not depend on the coordinate axes, which matters here because the Euler fitness is a
  quadratic whose valley is not aligned with the ratio axes (Hessian condition ~1e4 on the
  paper's far-from-Earth 40000 s window). With ``r_mode="dimension"`` (the textbook
  Shi-Eberhart form, one draw per particle and dimension) the same PSO stalls there at O(1)
  errors; it explores multimodal functions (Rastrigin) better. Measured in the tests and in
  the report of issue 3.
* Initial velocities are zero (Engelbrecht 2012, "Particle swarm optimization: velocity
  initialization", recommends zero or small ones; with zero the first move is pure attraction).
* Velocity clamp ``|v_d| <= v_max_frac * (ub_d - lb_d)`` (default 0.2 of the box width), then
  positions are clipped to the box and the velocity component that hit a wall is set to zero.
* Convergence stop (whichever comes first): (1) the global-best fitness improved by less than
  ``ftol`` relative over the last ``patience`` iterations; (2) the swarm diameter (largest
  per-dimension spread of the particle positions divided by the box width) fell below ``xtol``;
  otherwise (3) ``max_iter`` reached, which the paper counts as a normal end.

A non-finite fitness (NaN or inf, e.g. a penalised infeasible particle) counts as +inf: it never
becomes a personal or global best.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...errors import EstimationError
from .options import EstimatorOptions, choice, integer, option, options_class, real

PSO_STATUS = {
    1: "converged: relative improvement of the global best below `ftol` for `patience` iterations",
    2: "converged: swarm diameter below `xtol` (relative to the box width)",
    3: "maximum number of iterations reached (the paper's stop)",
}
"""Status code -> message of :class:`PSOResult` (all > 0: the paper treats each as an answer)."""

R_MODES = ("particle", "dimension")
"""How ``r1``, ``r2`` of Eq. 17 are drawn (see the module docstring)."""


@dataclass(frozen=True, slots=True)
class PSOResult:
    """Outcome of :func:`pso_minimize`.

    Attributes
    ----------
    x : ndarray, shape (D,)
        Global best position.
    fun : float
        Fitness at ``x``.
    nit : int
        Iterations performed (Eqs. 17–18 applied ``nit`` times).
    nfev : int
        Particle fitness evaluations, ``n_particles * (nit + 1)``.
    status : int
        Key of :data:`PSO_STATUS`.
    message : str
        ``PSO_STATUS[status]``.
    history_x : ndarray, shape (nit + 1, D)
        Global best after initialisation (row 0) and after every iteration.
    history_f : ndarray, shape (nit + 1,)
        Its fitness (non-increasing).
    wall_time : float
        Seconds spent in the optimiser, fitness included.
    """

    x: np.ndarray
    fun: float
    nit: int
    nfev: int
    status: int
    message: str
    history_x: np.ndarray
    history_f: np.ndarray
    wall_time: float

    @property
    def success(self) -> bool:
        return self.status > 0


def _box(bounds) -> tuple[np.ndarray, np.ndarray]:
    b = np.asarray(bounds, dtype=np.float64)
    if b.ndim != 2 or b.shape[1] != 2:
        raise EstimationError(f"`bounds` must have shape (D, 2) [[lo, hi], ...], got {b.shape}")
    if not np.all(np.isfinite(b)):
        raise EstimationError("`bounds` must be finite")
    if not np.all(b[:, 1] > b[:, 0]):
        raise EstimationError("`bounds` must have hi > lo in every dimension")
    return b[:, 0].copy(), b[:, 1].copy()


def _evaluate(fitness, X: np.ndarray) -> np.ndarray:
    f = np.asarray(fitness(X), dtype=np.float64)
    if f.shape != (X.shape[0],):
        raise EstimationError(f"`fitness` must return shape ({X.shape[0]},) for X of shape "
                              f"{X.shape}, got {f.shape}")
    return np.where(np.isfinite(f), f, np.inf)


def pso_minimize(fitness, bounds, *, n_particles: int = 50, max_iter: int = 2000,
                 w_start: float = 0.8, w_end: float = 0.4, c1: float = 1.5, c2: float = 1.5,
                 v_max_frac: float = 0.2, ftol: float = 1e-12, patience: int = 100,
                 xtol: float = 1e-12, r_mode: str = "particle", x0=None,
                 rng=None) -> PSOResult:
    """Minimise ``fitness`` over a box with the paper's global-best PSO (Eqs. 17–18).

    Parameters
    ----------
    fitness : callable
        ``fitness(X) -> f`` with ``X`` shape (n_particles, D) and ``f`` shape (n_particles,),
        vectorised over the swarm. Non-finite values count as +inf (rejected particles).
    bounds : array_like, shape (D, 2)
        Search box ``[[lo, hi], ...]``.
    n_particles : int
        Swarm size (paper: 50).
    max_iter : int
        Largest number of iterations (paper: 2000).
    w_start, w_end : float
        Inertia weight, linear in the iteration index from ``w_start`` (first iteration) to
        ``w_end`` (iteration ``max_iter``) (paper: 0.8 -> 0.4).
    c1, c2 : float
        Cognitive and social factors (paper: 1.5, 1.5).
    v_max_frac : float
        Velocity clamp as a fraction of the box width in each dimension.
    ftol : float
        Stop (status 1) when ``f_best[k - patience] - f_best[k] <= ftol * |f_best[k - patience]|``.
        ``0`` disables it.
    patience : int
        Window (iterations) of the ``ftol`` test.
    xtol : float
        Stop (status 2) when ``max_d (max_i x_id - min_i x_id) / (ub_d - lb_d) <= xtol``.
        ``0`` disables it.
    r_mode : {"particle", "dimension"}
        ``r1``, ``r2`` of Eq. 17: one scalar per particle per iteration (rotation-invariant,
        default) or one per particle and dimension.
    x0 : array_like, shape (n_particles, D), optional
        Initial positions (clipped to the box). Default: uniform in the box.
    rng : numpy.random.Generator or int, optional
        Random source; the same seed gives the same sequence of swarms.

    Returns
    -------
    PSOResult

    Raises
    ------
    EstimationError
        Bad ``bounds`` or ``r_mode``, ``x0`` of the wrong shape, a fitness of the wrong shape,
        or no finite fitness in the initial swarm.

    Examples
    --------
    >>> res = pso_minimize(lambda X: np.sum((X - 0.3) ** 2, axis=1), [[-1, 1]] * 2, rng=1)
    >>> bool(np.allclose(res.x, 0.3, atol=1e-8)), res.success
    (True, True)
    """
    t_wall = time.perf_counter()
    lb, ub = _box(bounds)
    D = lb.size
    width = ub - lb
    if int(n_particles) < 2:
        raise EstimationError(f"`n_particles` must be >= 2, got {n_particles}")
    if int(max_iter) < 1:
        raise EstimationError(f"`max_iter` must be >= 1, got {max_iter}")
    n_particles, max_iter, patience = int(n_particles), int(max_iter), max(1, int(patience))
    if r_mode not in R_MODES:
        raise EstimationError(f"`r_mode` must be one of {R_MODES}, got {r_mode!r}")
    r_shape = (n_particles, 1) if r_mode == "particle" else (n_particles, D)
    gen = np.random.default_rng(rng)
    if x0 is None:
        X = lb + gen.random((n_particles, D)) * width
    else:
        X = np.array(x0, dtype=np.float64)
        if X.shape != (n_particles, D):
            raise EstimationError(f"`x0` must have shape ({n_particles}, {D}), got {X.shape}")
        X = np.clip(X, lb, ub)
    V = np.zeros_like(X)
    v_max = v_max_frac * width
    f = _evaluate(fitness, X)
    if not np.any(np.isfinite(f)):
        raise EstimationError("`fitness` is non-finite (or infeasible) for every initial particle: "
                              "check `bounds` / `x0`")
    P, fP = X.copy(), f.copy()  # personal bests
    g = int(np.argmin(fP))
    hist_x = np.empty((max_iter + 1, D))
    hist_f = np.empty(max_iter + 1)
    hist_x[0], hist_f[0] = P[g], fP[g]
    status, nit = 3, max_iter
    # The loop's numpy calls are written in place (issue 23: the per-iteration cost around a
    # cheap fitness was ~0.1 ms, most of it temporaries and `np.clip`'s wrapper); every element
    # sees the same operations in the same order as the textbook form in the comments, so the
    # swarm is the same bit for bit (tests/invert/common/test_pso.py).
    neg_v_max = -v_max
    xtol_abs = xtol * width
    T = np.empty_like(X)
    for k in range(1, max_iter + 1):
        w = w_start + (w_end - w_start) * (k - 1) / max(1, max_iter - 1)
        r1 = gen.random(r_shape)
        r2 = gen.random(r_shape)
        # V = w * V + c1 * r1 * (P - X) + c2 * r2 * (P[g] - X)  (Eq. 17)
        V *= w
        np.subtract(P, X, out=T)
        T *= c1 * r1
        V += T
        np.subtract(P[g], X, out=T)
        T *= c2 * r2
        V += T
        np.maximum(V, neg_v_max, out=V)  # np.clip(V, -v_max, v_max)
        np.minimum(V, v_max, out=V)
        X = X + V  # Eq. 18
        hit = (X < lb) | (X > ub)
        np.maximum(X, lb, out=X)  # np.clip(X, lb, ub)
        np.minimum(X, ub, out=X)
        np.copyto(V, 0.0, where=hit)  # a particle that hits a wall stops in that dimension
        f = _evaluate(fitness, X)
        better = f < fP
        np.copyto(P, X, where=better[:, None])
        np.copyto(fP, f, where=better)
        g = int(np.argmin(fP))
        hist_x[k], hist_f[k] = P[g], fP[g]
        if ftol > 0 and k >= patience:
            f_old = hist_f[k - patience]
            if f_old - hist_f[k] <= ftol * abs(f_old):
                status, nit = 1, k
                break
        # swarm diameter: two particles' spread bounds it from below, so this cheap first
        # test (with a factor 2 for rounding) never rejects a swarm the full test accepts
        if xtol > 0 and np.all(np.abs(X[0] - X[-1]) <= 2.0 * xtol_abs) \
                and np.max((X.max(axis=0) - X.min(axis=0)) / width) <= xtol:
            status, nit = 2, k
            break
    return PSOResult(x=hist_x[nit].copy(), fun=float(hist_f[nit]), nit=nit,
                     nfev=n_particles * (nit + 1), status=status, message=PSO_STATUS[status],
                     history_x=hist_x[:nit + 1].copy(), history_f=hist_f[:nit + 1].copy(),
                     wall_time=time.perf_counter() - t_wall)


@options_class
class PsoOptions(EstimatorOptions):
    """The PSO settings of the paper's estimators (Sec. 2.5, Eqs. 17–18; :func:`pso_minimize`)."""

    n_particles: int = option(50, "int", "swarm size (paper: 50)", check=integer(2))
    max_iter: int = option(2000, "int", "largest number of iterations (paper: 2000)",
                           check=integer(1))
    w_start: float = option(0.8, "float", "inertia weight at the first iteration (paper: 0.8)",
                            check=real(nonneg=True))
    w_end: float = option(0.4, "float", "inertia weight at iteration `max_iter` (paper: 0.4)",
                          check=real(nonneg=True))
    c1: float = option(1.5, "float", "cognitive factor (paper: 1.5)", check=real(nonneg=True))
    c2: float = option(1.5, "float", "social factor (paper: 1.5)", check=real(nonneg=True))
    v_max_frac: float = option(0.2, "float", "velocity clamp, fraction of the box width",
                               check=real(positive=True))
    ftol: float = option(1e-12, "float", "relative improvement of the global best below which "
                         "the swarm stops after `patience` iterations (0: off)",
                         check=real(nonneg=True))
    patience: int = option(100, "int", "window (iterations) of the `ftol` test",
                           check=integer(1))
    xtol: float = option(1e-12, "float", "swarm diameter (relative to the box) below which it "
                         "stops", check=real(nonneg=True))
    r_mode: str = option("particle", "str", "'particle': scalar r1, r2 per particle as typeset "
                         "in Eq. 17; 'dimension': per-component draws",
                         check=choice("particle", "dimension"))

    def pso_settings(self) -> dict:
        """The keyword arguments of :func:`pso_minimize`."""
        return {name: getattr(self, name) for name in PsoOptions.names()}
