"""The equations of motion's force/torque kernel (core/dynamics/eom.py) against its numpy
formula: degree 2 is Newton's point mass plus MacCullagh's torque, rotated B->N by R(q)."""

import numpy as np
from scipy.spatial.transform import Rotation

from flybyinv import GM_EARTH
from flybyinv.core.dynamics.eom import GRAVITY_MASS_MOMENTS, TRANSLATION_COUPLED, force_torque
from flybyinv.core.multiindex import inertia_integrals, inertia_tensor_from_integrals


def _arrays(d, m, degree):
    T = inertia_integrals(np.ascontiguousarray(d), m)
    I = inertia_tensor_from_integrals(T)
    params = np.concatenate([[GM_EARTH, m.sum(), GRAVITY_MASS_MOMENTS, degree,
                              TRANSLATION_COUPLED], I.ravel(), np.linalg.inv(I).ravel(), [0.0]])
    return I, (params, T, np.zeros((3, 0)), np.zeros(0), np.zeros(3))


def test_degree_two_force_and_torque_match_the_numpy_formula():
    rng = np.random.default_rng(7)
    d = rng.normal(size=(300, 3)) * [100.0, 200.0, 150.0]
    m = rng.uniform(1.0, 2.0, 300) * 1e8
    d -= (m @ d) / m.sum()                      # about the centre of mass
    I, arrays = _arrays(d, m, 2)
    r_n = np.array([2.5e7, -1.8e7, 0.9e7])
    rot = Rotation.from_rotvec([0.4, -0.9, 1.3])
    F, tau = force_torque(r_n, rot.as_quat(scalar_first=True), *arrays)
    R = rot.as_matrix()
    r_b = R.T @ r_n
    tau_expected = 3 * GM_EARTH / np.linalg.norm(r_b) ** 5 * np.cross(r_b, I @ r_b)
    np.testing.assert_allclose(tau, tau_expected, rtol=1e-10, atol=1e-14 * np.abs(
        tau_expected).max())
    # force: point mass to O((size/r)^2) ~ 1e-10 relative; the quadrupole is what remains
    F_point = -GM_EARTH * m.sum() * r_n / np.linalg.norm(r_n) ** 3
    rel = np.linalg.norm(F - F_point) / np.linalg.norm(F_point)
    assert 1e-14 < rel < 1e-8
