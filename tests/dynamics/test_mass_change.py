"""A body that changes at t_c (issue 20): the forward model's closed-form checks."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flybyinv.body import Ellipsoid, build_body
from flybyinv.core.multiindex import inertia_integrals, inertia_tensor_from_integrals
from flybyinv.dynamics import DOP853, RK4, InitialState, flyby_initial_orbit, propagate
from flybyinv.dynamics.mass_change import MassChange, propagate_with_change
from flybyinv.observe.changing import observe_with_change

GM = 3.986004418e14


@pytest.fixture(scope="module")
def body():
    return build_body(Ellipsoid(220.0, 150.0, 140.0), n_points=500, total_mass=5.3e10)


def _initial():
    r0, v0 = flyby_initial_orbit(1.0e8, 6000.0, 3.8e7, GM)
    return InitialState(r_c=r0, v_c=v0, q=[0.9, 0.1, -0.3, 0.2],
                        omega=5.8e-5 * np.array([0.3, 0.2, 0.93]))


def test_zero_change_is_the_rigid_trajectory(body):
    # RK4 with t_c on its grid: the restart at t_c repeats the same arithmetic, so the split
    # run equals the rigid one to rounding (the quaternion is renormalised once at t_c: 1 ulp)
    init, integ = _initial(), RK4(dt=5.0)
    rigid = propagate(body, init, 4000.0, integrator=integ, output_step=50.0, gm=GM)
    split = propagate_with_change(body, init, 4000.0, MassChange(2000.0, np.zeros((3, 3))),
                                  integrator=integ, output_step=50.0, gm=GM)
    np.testing.assert_array_equal(split.t, rigid.t)
    for name in ("r_c", "v_c", "q", "omega"):
        a, b = getattr(split, name), getattr(rigid, name)
        assert np.abs(a - b).max() <= 1e-15 * np.abs(b).max() * 4, name


def test_angular_momentum_is_conserved_across_the_step(body):
    dI = 1e-3 * np.array(body.inertia_tensor)[0, 0] * np.array(
        [[1.0, 0.3, -0.2], [0.3, -0.5, 0.1], [-0.2, 0.1, 0.7]])
    ch = MassChange(1500.0, dI, [0.02, -0.01, 0.005])
    tr = propagate_with_change(body, _initial(), 3000.0, ch, integrator=DOP853(rtol=1e-12),
                               output_step=100.0, gm=GM)
    w_minus, w_plus = (np.array(w) for w in tr.meta["omega_before_after"])
    k = int(np.flatnonzero(np.asarray(tr.t) == 1500.0)[0])
    np.testing.assert_array_equal(tr.omega[k], w_plus)        # the sample at t_c is after
    R = Rotation.from_quat(np.roll(tr.q[k], -1)).as_matrix()  # scipy: scalar last
    L_minus = R @ np.array(tr.meta["inertia_tensor_before"]) @ w_minus
    L_plus = R @ np.array(tr.meta["inertia_tensor_after"]) @ w_plus
    # round-off of one 3x3 solve: a few ulp of |L|
    assert np.linalg.norm(L_plus - L_minus) <= 1e-14 * np.linalg.norm(L_minus)
    assert np.linalg.norm(w_plus - w_minus) > 1e-4 * np.linalg.norm(w_minus)  # it did jump


def test_slide_matches_the_signed_point_cloud(body):
    # the slide's exact integrals equal the cloud of the body's solid plus -m at a, +m at b
    cloud = body.cloud_model()
    a, d, m = np.array([200.0, 30.0, 40.0]), np.array([-30.0, 60.0, -10.0]), 2.0e6
    ch = MassChange.slide(cloud, 0.0, m, a, d)
    pts = np.vstack([cloud.points, a, a + d])
    ms = np.r_[cloud.masses, -m, m]
    c1 = ms @ pts / ms.sum()
    T1 = inertia_integrals(pts - c1, ms)
    np.testing.assert_allclose(ch.delta_com, c1 - np.array(cloud.com_offset), rtol=1e-9)
    after = ch.body_after(cloud)
    for deg, sl in ((2, slice(4, 10)), (3, slice(10, 20)), (4, slice(20, 35))):
        # the sums' terms are ~ M L^deg (L = 220 m): rounding 1e-15 of that scale
        ref = cloud.total_mass * 220.0 ** deg
        assert np.abs(np.array(after.inertia_integrals)[sl] - T1[sl]).max() < 1e-15 * ref, deg
    np.testing.assert_allclose(after.inertia_tensor, inertia_tensor_from_integrals(T1),
                               rtol=0, atol=1e-12 * np.abs(T1[4:10]).max())


def test_reference_point_jumps_by_minus_R_dc(body):
    ch = MassChange(1000.0, np.zeros((3, 3)), [0.5, -0.2, 0.1])
    tr = propagate_with_change(body, _initial(), 2000.0, ch, integrator=RK4(dt=5.0),
                               output_step=100.0, gm=GM)
    obs = observe_with_change(tr, body, ch)
    R = Rotation.from_quat(np.roll(np.asarray(tr.q), -1, axis=1)).as_matrix()
    c = np.where((np.asarray(tr.t) >= 1000.0)[:, None], body.com_offset + ch.delta_com,
                 body.com_offset)
    expect = np.asarray(tr.r_c) - np.einsum("kij,kj->ki", R, c)
    assert np.abs(obs.r_o - expect).max() < 1e-7  # m: rounding of 4e7 m positions
    v_exp = np.asarray(tr.v_c) - np.einsum("kij,kj->ki", R, np.cross(tr.omega, c))
    assert np.abs(obs.v_o - v_exp).max() < 1e-11  # m/s


def test_bad_change_names_the_field(body):
    with pytest.raises(ValueError, match="delta_inertia"):
        MassChange(0.0, np.ones((3, 2)))
    with pytest.raises(ValueError, match="t_c"):
        propagate_with_change(body, _initial(), 100.0, MassChange(200.0, np.zeros((3, 3))),
                              gm=GM)
