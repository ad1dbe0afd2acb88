"""The paper's PSO (Sec. 2.5, Eqs. 17-18) on textbook functions."""

import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.common.pso import PSO_STATUS, pso_minimize


def rosenbrock(U):
    return np.sum(100.0 * (U[:, 1:] - U[:, :-1] ** 2) ** 2 + (1.0 - U[:, :-1]) ** 2, axis=1)


@pytest.mark.parametrize("D", [2, 3, 4, 5])
def test_shifted_sphere(D):
    s = np.random.default_rng(D).uniform(-3, 3, D)
    res = pso_minimize(lambda X: np.sum((X - s) ** 2, axis=1), [[-5, 5]] * D, rng=0)
    # A convex quadratic: the swarm collapses onto the minimum to rounding (observed <= 2e-16);
    # 1e-10 is the "tight" bar with margin.
    assert np.max(np.abs(res.x - s)) < 1e-10
    assert res.success and res.status in (1, 2)


@pytest.mark.parametrize("D", [2, 3, 4, 5])
def test_shifted_rosenbrock(D):
    # u = x - s + 1 in [0, 2.5]^D: for D >= 4 Rosenbrock has a second local minimum near
    # u_1 = -1, which this box excludes (PSO is a local-ish search; the paper's problems are
    # unimodal).
    s = np.random.default_rng(10 + D).uniform(-1, 1, D)
    box = np.stack([s - 1.0, s + 1.5], axis=1)
    res = pso_minimize(lambda X: rosenbrock(X - s + 1.0), box, rng=1)
    # Observed 1e-16 (rotation-invariant r_mode); 1e-8 allows for the curved valley.
    assert np.max(np.abs(res.x - s)) < 1e-8


def test_seed_reproducible():
    f = lambda X: np.sum((X - 0.25) ** 2, axis=1)
    a = pso_minimize(f, [[-1, 1]] * 3, rng=42, max_iter=50)
    b = pso_minimize(f, [[-1, 1]] * 3, rng=np.random.default_rng(42), max_iter=50)
    c = pso_minimize(f, [[-1, 1]] * 3, rng=43, max_iter=50)
    np.testing.assert_array_equal(a.history_x, b.history_x)  # same seed: bit-identical
    np.testing.assert_array_equal(a.history_f, b.history_f)
    assert not np.array_equal(a.history_x, c.history_x)


def test_history_monotone_and_shapes():
    res = pso_minimize(lambda X: rosenbrock(X), [[-2, 2]] * 3, rng=3, max_iter=300)
    assert res.history_x.shape == (res.nit + 1, 3) and res.history_f.shape == (res.nit + 1,)
    assert np.all(np.diff(res.history_f) <= 0.0)  # the global best never gets worse (exact)
    np.testing.assert_array_equal(res.history_x[-1], res.x)
    assert res.fun == res.history_f[-1]
    assert res.nfev == 50 * (res.nit + 1)


def test_bounds_respected_and_wall_minimum():
    seen = []

    def f(X):
        seen.append(X.copy())
        return np.sum((X - np.array([3.0, -0.5])) ** 2, axis=1)  # minimum outside in x

    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    res = pso_minimize(f, np.stack([lo, hi], axis=1), rng=5, v_max_frac=0.5)
    X = np.concatenate(seen)
    assert np.all(X >= lo) and np.all(X <= hi)  # every evaluated particle inside (exact)
    assert res.x[0] == 1.0  # the constrained minimum sits on the wall (exact after clipping)
    # f ~ 4 at the constrained minimum, so the ftol stop (relative improvement 1e-12) allows
    # (y + 0.5)^2 ~ 4e-12, i.e. |y + 0.5| up to ~2e-6 (observed 2e-8).
    assert abs(res.x[1] + 0.5) < 1e-5


def test_supplied_start_is_used():
    x0 = np.full((10, 2), 0.5)
    x0[:, 1] = np.linspace(-2, 2, 10)  # partly outside: clipped to the box
    first = []

    def f(X):
        if not first:
            first.append(X.copy())
        return np.sum(X ** 2, axis=1)

    pso_minimize(f, [[-1, 1], [-1, 1]], n_particles=10, x0=x0, max_iter=3, rng=0)
    np.testing.assert_array_equal(first[0], np.clip(x0, -1, 1))
    with pytest.raises(EstimationError, match="`x0`"):
        pso_minimize(f, [[-1, 1], [-1, 1]], n_particles=10, x0=x0[:5], rng=0)


def test_non_finite_fitness_is_rejection():
    def f(X):
        out = np.sum((X - 0.5) ** 2, axis=1)
        out[X[:, 0] < 0] = np.nan  # half the box infeasible
        return out

    res = pso_minimize(f, [[-1, 1]] * 2, rng=0)
    assert np.all(np.isfinite(res.history_f))
    assert np.max(np.abs(res.x - 0.5)) < 1e-10
    with pytest.raises(EstimationError, match="every initial particle"):
        pso_minimize(lambda X: np.full(X.shape[0], np.inf), [[-1, 1]], rng=0)


def test_status_codes_and_errors():
    res = pso_minimize(lambda X: np.sum(X ** 2, axis=1), [[-1, 1]] * 2, rng=0, max_iter=5)
    assert res.status == 3 and res.nit == 5 and res.message == PSO_STATUS[3]
    with pytest.raises(EstimationError, match="`bounds`"):
        pso_minimize(lambda X: X[:, 0], [[1, -1]], rng=0)
    with pytest.raises(EstimationError, match="`r_mode`"):
        pso_minimize(lambda X: X[:, 0], [[-1, 1]], rng=0, r_mode="swarm")
    with pytest.raises(EstimationError, match="`fitness` must return shape"):
        pso_minimize(lambda X: X, [[-1, 1]] * 2, rng=0)


def test_rotation_invariant_mode_beats_per_dimension_on_rotated_valley():
    # Why r_mode="particle" is the default: the Euler fitness is a quadratic whose valley is
    # not aligned with the ratio axes. On a rotated 5-D ellipsoid (Hessian condition 1e4) the
    # per-particle scalar r1, r2 reach rounding (observed 0) while per-dimension draws stall
    # (observed 8e-5 .. 3e-3 in 2000 iterations).
    Q = np.linalg.qr(np.random.default_rng(5).normal(size=(5, 5)))[0]
    scale = np.logspace(0, 2, 5)
    f = lambda X: np.sum((((X - 0.3) @ Q.T) * scale) ** 2, axis=1)
    box = [[-2, 2]] * 5
    part = [np.max(np.abs(pso_minimize(f, box, rng=s).x - 0.3)) for s in range(3)]
    dim = [np.max(np.abs(pso_minimize(f, box, rng=s, r_mode="dimension").x - 0.3))
           for s in range(3)]
    assert max(part) < 1e-8
    assert min(dim) > 1e-6


def _textbook_pso(fitness, bounds, n, max_iter, r_mode, rng, ftol=1e-12, patience=100,
                  xtol=1e-12, w_start=0.8, w_end=0.4, c1=1.5, c2=1.5, v_max_frac=0.2):
    """The loop as it read before issue 23 (Eqs. 17-18 with temporaries and np.clip)."""
    b = np.asarray(bounds, float)
    lb, ub = b[:, 0], b[:, 1]
    width = ub - lb
    gen = np.random.default_rng(rng)
    X = lb + gen.random((n, lb.size)) * width
    V = np.zeros_like(X)
    v_max = v_max_frac * width
    f = fitness(X)
    P, fP = X.copy(), f.copy()
    g = int(np.argmin(fP))
    hist = [fP[g]]
    r_shape = (n, 1) if r_mode == "particle" else (n, lb.size)
    for k in range(1, max_iter + 1):
        w = w_start + (w_end - w_start) * (k - 1) / max(1, max_iter - 1)
        r1, r2 = gen.random(r_shape), gen.random(r_shape)
        V = w * V + c1 * r1 * (P - X) + c2 * r2 * (P[g] - X)
        np.clip(V, -v_max, v_max, out=V)
        X = X + V
        low, high = X < lb, X > ub
        X = np.clip(X, lb, ub)
        V[low | high] = 0.0
        f = fitness(X)
        better = f < fP
        P[better], fP[better] = X[better], f[better]
        g = int(np.argmin(fP))
        hist.append(fP[g])
        if ftol > 0 and k >= patience and hist[k - patience] - hist[k] <= ftol * abs(
                hist[k - patience]):
            return P[g], np.array(hist), 1
        if xtol > 0 and np.max((X.max(axis=0) - X.min(axis=0)) / width) <= xtol:
            return P[g], np.array(hist), 2
    return P[g], np.array(hist), 3


@pytest.mark.parametrize("r_mode", ["particle", "dimension"])
@pytest.mark.parametrize("stop", ["ftol", "xtol", "max_iter"])
def test_in_place_loop_is_the_textbook_loop_bit_for_bit(r_mode, stop):
    # issue 23 rewrote the loop in place; the swarm must be the same (same seed -> same answer,
    # bit for bit): a minimum near a wall (particles hit it), each stopping rule in turn
    def fit(X):
        return np.sum((X - np.array([0.95, -0.3, 0.2])) ** 2 * np.array([1.0, 30.0, 3.0]), axis=1)
    box = [[-1.0, 1.0]] * 3
    kw = {"ftol": {"ftol": 1e-8, "xtol": 0.0}, "xtol": {"ftol": 0.0, "xtol": 1e-6},
          "max_iter": {"ftol": 0.0, "xtol": 0.0}}[stop]
    res = pso_minimize(fit, box, n_particles=20, max_iter=1000, r_mode=r_mode, rng=7, **kw)
    x, hist, status = _textbook_pso(fit, box, 20, 1000, r_mode, 7, **kw)
    assert res.status == status == {"ftol": 1, "xtol": 2, "max_iter": 3}[stop]
    np.testing.assert_array_equal(res.x, x)
    np.testing.assert_array_equal(res.history_f, hist)
