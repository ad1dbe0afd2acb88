"""Euler-residual kernels (paper Eq. 12 with I omega_dot, Eq. 7) on plain arrays."""

import numpy as np

from flybyinv.core.invert.euler import euler_design_matrix, euler_fitness_naive

GM = 3.986004418e14


def _data(n, seed=0):
    rng = np.random.default_rng(seed)
    w = rng.normal(size=(n, 3)) * 6e-5
    r = rng.normal(size=(n, 3)) * 4e7
    return w, r


def _inertia(ratios):
    yy, zz, xy, xz, yz = ratios
    return np.array([[1, xy, xz], [xy, yy, yz], [xz, yz, zz]], dtype=float)


def _torque(I, r, gm=GM):
    rn = np.linalg.norm(r, axis=1)
    return 3 * gm / rn[:, None] ** 5 * np.cross(r, r @ I.T)


def test_design_matrix_reproduces_residual():
    w, r = _data(50)
    wd = np.random.default_rng(1).normal(size=(50, 3)) * 1e-9
    A = euler_design_matrix(w, wd, r, GM)
    p = np.array([1.3, 0.7, 1.1, 0.05, -0.02, 0.03])  # [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]
    I = np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
    direct = wd @ I.T + np.cross(w, w @ I.T) - _torque(I, r)
    # the same sums in a different order: agreement to a few ulp of the largest term
    np.testing.assert_allclose(A @ p, direct, rtol=0, atol=1e-13 * np.abs(direct).max())


def test_residual_vanishes_at_the_true_tensor():
    w, r = _data(30, 2)
    truth = np.array([0.48, 0.84, 0.02, 0.006, -0.018])
    I = _inertia(truth)
    wd = (_torque(I, r) - np.cross(w, w @ I.T)) @ np.linalg.inv(I).T  # Euler, Eq. 7
    f = euler_fitness_naive(truth[None], w, wd, r, GM)
    scale = euler_fitness_naive(truth[None] * 1.01, w, wd, r, GM)
    assert f[0] < 1e-24 * scale[0]  # zero to rounding (relative 1e-12 in each residual)


def test_naive_fitness_equals_sum_of_squares_of_design_matrix():
    w, r = _data(200, 3)
    wd = np.random.default_rng(4).normal(size=(200, 3)) * 1e-9
    A = euler_design_matrix(w, wd, r, GM).reshape(-1, 6)
    X = np.random.default_rng(5).uniform([0.4, 0.4, -0.3, -0.3, -0.3],
                                         [2.5, 2.5, 0.3, 0.3, 0.3], size=(7, 5))
    P = np.hstack([np.ones((7, 1)), X])  # Ixx = 1
    ref = np.sum((P @ A.T) ** 2, axis=1)
    np.testing.assert_allclose(euler_fitness_naive(X, w, wd, r, GM), ref, rtol=1e-12)
