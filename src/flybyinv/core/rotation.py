"""Quaternion kernels. Convention (docs/design.md §6): ``q = [w, x, y, z]``, scalar first, unit norm,
rotating body-frame vectors into the inertial frame, ``v_N = R(q) v_B``; kinematics
``q_dot = 0.5 q ⊗ [0, omega]`` with ``omega`` in B (paper Eq. 5)."""

from __future__ import annotations

import numpy as np

from ._jit import jit


@jit
def quat_to_matrix(q):
    """Rotation matrix R(q), shape (3, 3), taking B components to N components."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[2, 1] = 2.0 * (y * z + w * x)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


@jit
def quat_multiply(p, q):
    """Hamilton product ``p ⊗ q`` of two scalar-first quaternions."""
    out = np.empty(4)
    out[0] = p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3]
    out[1] = p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2]
    out[2] = p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1]
    out[3] = p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]
    return out


@jit
def quat_derivative(q, omega):
    """``q_dot = 0.5 q ⊗ [0, omega]`` (paper Eq. 5, omega in B, rad/s)."""
    out = np.empty(4)
    wx, wy, wz = omega[0], omega[1], omega[2]
    out[0] = 0.5 * (-q[1] * wx - q[2] * wy - q[3] * wz)
    out[1] = 0.5 * (q[0] * wx + q[2] * wz - q[3] * wy)
    out[2] = 0.5 * (q[0] * wy - q[1] * wz + q[3] * wx)
    out[3] = 0.5 * (q[0] * wz + q[1] * wy - q[2] * wx)
    return out


@jit
def quats_to_matrices(q):
    """Vectorised :func:`quat_to_matrix`: q shape (n, 4) -> R shape (n, 3, 3)."""
    n = q.shape[0]
    out = np.empty((n, 3, 3))
    for k in range(n):
        out[k] = quat_to_matrix(q[k])
    return out


@jit
def rotvec_to_quat(v):
    """Quaternion of the rotation by angle |v| about v/|v| (rotation vector v, rad)."""
    out = np.empty(4)
    angle = np.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    half = 0.5 * angle
    if angle < 1e-8:
        s = 0.5 - angle * angle / 48.0  # sin(a/2)/a to O(a^4)
    else:
        s = np.sin(half) / angle
    out[0] = np.cos(half)
    out[1] = s * v[0]
    out[2] = s * v[1]
    out[3] = s * v[2]
    return out
