"""Quaternion kernels of core/rotation.py against scipy's Rotation (scalar-first, B->N)."""

import numpy as np
from scipy.spatial.transform import Rotation

from flybyinv.core.rotation import (
    quat_derivative,
    quat_multiply,
    quat_to_matrix,
    quats_to_matrices,
    rotvec_to_quat,
)

ROTS = Rotation.random(20, random_state=19)
Q = ROTS.as_quat(scalar_first=True)


def test_matrix_of_a_quaternion_is_scipys():
    np.testing.assert_allclose(quats_to_matrices(np.ascontiguousarray(Q)), ROTS.as_matrix(),
                               atol=2e-15)
    for q, R in zip(Q[:3], ROTS.as_matrix()[:3]):
        np.testing.assert_allclose(quat_to_matrix(q), R, atol=2e-15)
    # B->N: the body x axis of a 90 deg turn about z points along +y_N
    q90 = Rotation.from_rotvec([0, 0, np.pi / 2]).as_quat(scalar_first=True)
    np.testing.assert_allclose(quat_to_matrix(q90) @ [1.0, 0, 0], [0, 1.0, 0], atol=1e-15)


def test_hamilton_product_composes_like_scipy():
    for a, b in zip(ROTS[:10], ROTS[10:]):
        pq = quat_multiply(a.as_quat(scalar_first=True), b.as_quat(scalar_first=True))
        expect = (a * b).as_quat(scalar_first=True)
        assert np.allclose(pq, expect, atol=2e-15) or np.allclose(pq, -expect, atol=2e-15)


def test_rotation_vector_to_quaternion_including_tiny_angles():
    for v in ([0.3, -1.2, 2.0], [1e-9, -2e-9, 5e-10], [0.0, 0.0, 0.0], [np.pi, 0, 0]):
        v = np.array(v)
        np.testing.assert_allclose(rotvec_to_quat(v),
                                   Rotation.from_rotvec(v).as_quat(scalar_first=True),
                                   atol=1e-15)


def test_quaternion_derivative_is_body_frame_kinematics():
    # q(t + h) = q(t) ⊗ exp(omega h / 2) for constant omega in B: the derivative at h = 0
    q, omega, h = Q[0], np.array([1e-3, -2e-3, 5e-4]), 1e-3
    plus = (ROTS[0] * Rotation.from_rotvec(omega * h)).as_quat(scalar_first=True)
    minus = (ROTS[0] * Rotation.from_rotvec(-omega * h)).as_quat(scalar_first=True)
    sgn = np.sign(plus @ q), np.sign(minus @ q)
    numeric = (sgn[0] * plus - sgn[1] * minus) / (2 * h)
    np.testing.assert_allclose(quat_derivative(q, omega), numeric, rtol=1e-6, atol=1e-12)
