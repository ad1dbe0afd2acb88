"""The public state-by-state force/torque, rotation matrices and two-body states of dynamics/
(issue 19 item 3: what studies call instead of core/ kernels)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flybyinv import GM_EARTH
from flybyinv.dynamics import (
    DirectSumGravity,
    MassMomentGravity,
    gravity_force_torque,
    rotation_matrices,
    two_body_states,
)


def test_degree_zero_is_the_point_mass_force_without_torque(body):
    r = np.array([[4e7, 1e6, -2e6], [-1e7, 3e7, 5e6]])
    q = Rotation.random(2, random_state=1).as_quat(scalar_first=True)
    F, tau = gravity_force_torque(body, r, q, gravity=MassMomentGravity(0))
    expect = -GM_EARTH * body.total_mass * r / np.linalg.norm(r, axis=1)[:, None] ** 3
    np.testing.assert_allclose(F, expect, rtol=1e-13)
    np.testing.assert_array_equal(tau, 0.0)


def test_direct_sum_and_degree_four_agree_and_one_state_keeps_its_shape(body):
    r, q = np.array([3e7, -4e6, 2e6]), Rotation.from_rotvec([0.3, -0.2, 1.0]).as_quat(
        scalar_first=True)
    F4, t4 = gravity_force_torque(body, r, q)
    Fd, td = gravity_force_torque(body, r, q, gravity=DirectSumGravity())
    assert F4.shape == t4.shape == (3,)
    np.testing.assert_allclose(F4, Fd, rtol=1e-12)
    np.testing.assert_allclose(t4, td, rtol=1e-6, atol=1e-12 * np.linalg.norm(td))
    # one attitude repeated for many positions
    F, _ = gravity_force_torque(body, np.stack([r, 2 * r]), q)
    np.testing.assert_allclose(F[1], F4 / 4, rtol=1e-3)


def test_mismatched_states_are_refused(body):
    with pytest.raises(ValueError, match="same number of states"):
        gravity_force_torque(body, np.ones((3, 3)) * 4e7, np.tile([1.0, 0, 0, 0], (2, 1)))
    with pytest.raises(ValueError, match="`q` must be finite"):
        gravity_force_torque(body, [4e7, 0, 0], [1.0, 0, 0])


def test_rotation_matrices_match_scipy():
    rot = Rotation.random(5, random_state=3)
    q = rot.as_quat(scalar_first=True)
    np.testing.assert_allclose(rotation_matrices(q), rot.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(rotation_matrices(q[0]), rot[0].as_matrix(), atol=1e-15)
    with pytest.raises(ValueError, match="shape"):
        rotation_matrices(np.ones((2, 3)))


def test_two_body_states_keep_energy_and_angular_momentum():
    r0, v0 = np.array([5.2e8, 0.0, 0.0]), np.array([-5000.0, 900.0, 0.0])
    r, v = two_body_states(r0, v0, np.linspace(0.0, 2e5, 9))
    np.testing.assert_allclose(r[0], r0)
    energy = 0.5 * np.sum(v * v, axis=1) - GM_EARTH / np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    np.testing.assert_allclose(energy, energy[0], rtol=1e-10)
    np.testing.assert_allclose(h, np.broadcast_to(h[0], h.shape), rtol=1e-10)
    assert np.linalg.norm(r[-1] - r0) > 1e8  # it moved
