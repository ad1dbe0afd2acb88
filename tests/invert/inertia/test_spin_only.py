"""Spin-only data and fit (issue 12 items 4-5) and AIME's K_lm convention."""

import math

import numpy as np
import pytest

from flybyinv.errors import EstimationError, ObservationFileError
from flybyinv.invert.common import moments3 as M3
from flybyinv.invert.common.aime import aime_from_estimate, aime_moments, uniform_ellipsoid_k2
from flybyinv.invert.inertia.spin_only import gamma_of, invert_spin_only, reference_attitude
from flybyinv.observe.spin_only import SpinObservations, observe_spin, perturb_spin


def test_reference_ellipsoid_k22_k20():
    # AIME's published values for its reference ellipsoid (long axis on x): 0.052, -0.202;
    # given to 3 decimals, so tolerance 5e-4
    k22, k20 = uniform_ellipsoid_k2((1839.0, 1140.0, 565.0))
    assert k22 == pytest.approx(0.052, abs=5e-4)
    assert k20 == pytest.approx(-0.202, abs=5e-4)
    # the other axis order flips K22 only
    assert uniform_ellipsoid_k2((1140.0, 1839.0, 565.0))[0] == pytest.approx(-k22, rel=1e-12)


def test_aime_moments_from_point_masses_match_closed_form():
    # uniform ellipsoid integrals: T200 = M A^2/5 etc.; the linear forms reproduce the closed form
    A, B, C = 1839.0, 1140.0, 565.0
    t2 = np.array([A * A, 0, 0, B * B, 0, C * C]) / 5
    out = aime_moments(t2, np.zeros(10), 1000.0)
    assert out["K2"][0] == pytest.approx(uniform_ellipsoid_k2((A, B, C))[0], rel=1e-12)
    assert out["K2"][2] == pytest.approx(uniform_ellipsoid_k2((A, B, C))[1], rel=1e-12)
    # the seven K3m are harmonic: zero on the torque null space of moments3
    N = M3.null_space()
    for j in range(3):
        assert np.allclose(aime_moments(t2, N[:, j], 1000.0)["K3"], 0.0, atol=1e-15)


def test_aime_jacobian_matches_finite_differences():
    rng = np.random.default_rng(3)
    r = np.array([2.3, 2.9, 0.01, -0.02, 0.03])
    m = rng.normal(0, 50, 10)
    base = aime_from_estimate(r, m, 1000.0)
    x = np.r_[r, m]
    for i in range(15):
        h = 1e-6 * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        fd = (aime_from_estimate(xp[:5], xp[5:], 1000.0)["K"]
              - aime_from_estimate(xm[:5], xm[5:], 1000.0)["K"]) / (2 * h)
        # central differences of a rational function: 1e-7 absolute is ~1e3 x rounding
        assert np.allclose(base["jacobian"][:, i], fd, atol=1e-7)


def test_pole_tilt_and_rate_noise_statistics():
    rng = np.random.default_rng(0)
    w = np.tile([1e-4, 2e-4, -2e-4], (20000, 1))
    out = perturb_spin(w, 0.01, 1e-3, rng)
    s, so = w / np.linalg.norm(w, axis=1)[:, None], out / np.linalg.norm(out, axis=1)[:, None]
    tilt = np.arccos(np.clip(np.sum(s * so, axis=1), -1, 1))
    # E[theta^2] = sigma^2 for theta ~ N(0, sigma); 20000 draws: rms within 2 % (5 sigma ~ 2.5 %)
    assert math.sqrt(np.mean(tilt ** 2)) == pytest.approx(0.01, rel=0.025)
    lr = np.log(np.linalg.norm(w, axis=1) / np.linalg.norm(out, axis=1))
    assert np.std(lr) == pytest.approx(1e-3, rel=0.025)
    assert abs(np.mean(lr)) < 5 * 1e-3 / math.sqrt(20000)


def test_reference_attitude_round_trip():
    s = np.array([1.0, 2.0, -2.0]) / 3
    for g in (0.1, math.pi / 8, 3.0, 5.5):
        q = reference_attitude(s, np.array([1.0, 0, 0]), g)
        assert gamma_of(q, np.array([1.0, 0, 0])) == pytest.approx(g, abs=1e-12)



@pytest.fixture(scope="module")
def short_arc():
    from flybyinv.body.build import build_body
    from flybyinv.body.density import density_from_name
    from flybyinv.body.shapes import Ellipsoid
    from flybyinv.dynamics.initial import InitialState
    from flybyinv.dynamics.models import RK4, gravity_from_name
    from flybyinv.dynamics.propagate import propagate

    body = build_body(Ellipsoid(1839.0, 1140.0, 565.0), density_from_name("uniform"),
                      n_points=2000, total_mass=1e12)
    gm = 3.986004418e14
    rp = 5 * 6378137.0
    # 3 h before perigee on the AIME hyperbola: start from perigee and go back is not offered, so
    # start at the perigee state and fly 6 h out (torque is largest there)
    vp = math.sqrt(6000.0 ** 2 + 2 * gm / rp)
    q0 = reference_attitude(np.array([1.0, 2.0, -2.0]) / 3, np.array([1.0, 0, 0]), math.pi / 8)
    init = InitialState(np.array([rp, 0, 0]), np.array([0, vp, 0]), q0,
                        np.array([0, 0, 2 * math.pi / 9 / 3600]))
    traj = propagate(body, init, 21600.0, gravity=gravity_from_name("mass-moments", 2),
                     translation="kepler", integrator=RK4(5.0), output_step=120.0, gm=gm)
    start = np.diag(body.inertia_tensor)[1:] / body.inertia_tensor[0, 0]
    return traj, start, gm


def test_spin_only_noise_free_recovers_truth(short_arc):
    traj, start, gm = short_arc
    obs = observe_spin(traj, cadence=120.0, sigma_theta=0.0, sigma_p_rel=0.0, gm=gm)
    wrong = start * np.array([1.01, 0.99])
    est = invert_spin_only(obs, start_ratios=wrong, moments3=False, gamma_grid=8, max_step=20.0)
    # RK4 at 20 s vs the truth's 5 s: relative model error ~1e-9; ratios to 1e-6
    assert est.status == 1
    assert np.allclose(est.ratios, start, rtol=1e-6)
    # gamma0 up to the half-turn symmetry of a uniform ellipsoid
    d = (est.gamma0 - math.pi / 8 + math.pi / 2) % math.pi - math.pi / 2
    assert abs(d) < 1e-5


def test_spin_only_noisy_fit_is_consistent(short_arc):
    traj, start, gm = short_arc
    obs = observe_spin(traj, cadence=120.0, sigma_theta=0.01, sigma_p_rel=1e-7, rng=5, gm=gm)
    est = invert_spin_only(obs, start_ratios=start, moments3=False, gamma_start=math.pi / 8,
                           max_step=20.0)
    # whitened chi2/dof near 1 (dof ~ 540: 5 sigma is +-0.3), errors within 5 formal sigma
    assert abs(est.fit["chi2_reduced"] - 1.0) < 0.3
    assert np.all(np.abs(est.ratios - start) < 5 * est.sigma_ratios)


def test_bad_input_is_named(short_arc):
    traj, start, gm = short_arc
    with pytest.raises(ObservationFileError, match="sigma_theta"):
        observe_spin(traj, cadence=120.0, sigma_theta=-1.0, sigma_p_rel=0.0)
    with pytest.raises(ObservationFileError, match="cadence"):
        observe_spin(traj, cadence=100.0, sigma_theta=0.0, sigma_p_rel=0.0)
    obs = observe_spin(traj, cadence=120.0, sigma_theta=0.0, sigma_p_rel=0.0, gm=gm)
    with pytest.raises(EstimationError, match="start_ratios"):
        invert_spin_only(obs, start_ratios=[1.0])
    with pytest.raises(EstimationError, match="gamma_grid"):
        invert_spin_only(obs, start_ratios=start, gamma_grid=0)
    bad = SpinObservations(obs.t, np.zeros_like(obs.omega_n), 0.0, 0.0, obs.ephemeris, gm)
    with pytest.raises(EstimationError, match="zero spin"):
        invert_spin_only(bad, start_ratios=start)


def test_wrong_noise_model_is_flagged(short_arc):
    import dataclasses

    from flybyinv.invert.common.adequacy import ModelErrorWarning

    traj, start, gm = short_arc
    obs = observe_spin(traj, cadence=120.0, sigma_theta=0.01, sigma_p_rel=1e-7, rng=2, gm=gm)
    # claimed pole noise 10x too small: chi2/dof ~ 100, far past the 1e-3 threshold
    lied = dataclasses.replace(obs, sigma_theta=0.001)
    with pytest.warns(ModelErrorWarning, match="spin-only"):
        est = invert_spin_only(lied, start_ratios=start, moments3=False,
                               gamma_start=math.pi / 8, max_step=20.0)
    assert est.status == -5 and not est.success
