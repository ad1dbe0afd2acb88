"""Row-wise quaternion kernels of core/observe against the scalar core/rotation kernels."""

import numpy as np

from flybyinv.core.observe.observables import (
    perturb_attitude,
    quat_multiply_many,
    quats_to_rotvecs,
    rotvecs_to_quats,
)
from flybyinv.core.rotation import quat_multiply, quat_to_matrix, rotvec_to_quat

EPS = np.finfo(float).eps


def _unit_quats(rng, n):
    q = rng.standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1)[:, None]


def test_quat_multiply_many_matches_scalar_kernel():
    rng = np.random.default_rng(0)
    p, q = _unit_quats(rng, 50), _unit_quats(rng, 50)
    expected = np.array([quat_multiply(a, b) for a, b in zip(p, q)])
    # same operations in the same order: identical to the bit
    np.testing.assert_array_equal(quat_multiply_many(p, q), expected)


def test_rotvecs_to_quats_matches_scalar_kernel_and_inverts():
    rng = np.random.default_rng(1)
    axis = rng.standard_normal((200, 3))
    axis /= np.linalg.norm(axis, axis=1)[:, None]
    v = axis * np.logspace(-12, np.log10(3.0), 200)[:, None]  # angles 1e-12 .. 3 rad (< pi)
    q = rotvecs_to_quats(v)
    expected = np.array([rotvec_to_quat(x) for x in v])
    # sin/cos of the same argument; libm vs numba may differ by an ulp
    np.testing.assert_allclose(q, expected, rtol=0, atol=4 * EPS)
    # round trip; angles < pi so the inverse is unique. arctan2 and the division lose a few
    # ulp: relative 1e-12 is ~4500 eps, generous, with 1e-15 rad absolute for tiny angles
    np.testing.assert_allclose(quats_to_rotvecs(q), v, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(quats_to_rotvecs(-q), v, rtol=1e-12, atol=1e-15)  # q ~ -q


def test_perturb_attitude_is_body_frame_and_unit():
    rng = np.random.default_rng(2)
    q = _unit_quats(rng, 20)
    e = rng.standard_normal((20, 3)) * 1e-3
    q_obs = perturb_attitude(q, e)
    # unit norm to rounding (a few eps)
    np.testing.assert_allclose(np.linalg.norm(q_obs, axis=1), 1.0, rtol=0, atol=4 * EPS)
    for k in range(20):
        # R(q ⊗ dq) = R(q) R(dq): the error rotates body-frame vectors (entries O(1), few eps)
        np.testing.assert_allclose(quat_to_matrix(q_obs[k]),
                                   quat_to_matrix(q[k]) @ quat_to_matrix(rotvec_to_quat(e[k])),
                                   rtol=0, atol=1e-15)
