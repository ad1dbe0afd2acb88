"""Centre of mass from the Kepler fit + PSO (paper Sec. 2.4.2, Eqs. 13-16)."""

import _synthetic as S
import numpy as np
import pytest

from flybyinv.invert import invert_com_offset
from flybyinv.invert.offset.kepler_fit import KeplerFit

BOX = np.array([[-120.0, 120.0], [-250.0, 250.0], [-170.0, 170.0]])


def test_swarm_fitness_equals_reference(scipy_far):
    o = scipy_far
    fit = KeplerFit(o.t, o.r_o, o.v_o, o.q, o.omega, S.GM)
    X = np.random.default_rng(0).uniform(BOX[:, 0], BOX[:, 1], size=(5, 3))
    ref = [fit.cost_naive(x) for x in X]  # kepler_propagate per particle (cold Newton)
    # J ~ (R rho wobble)^2 n ~ 1e7 m^2; both sum the same residuals to rounding 1e-12
    np.testing.assert_allclose(fit(X), ref, rtol=1e-9)
    assert fit(S.COM[None])[0] < 1e-9  # at the truth: position rounding (1e-7 m) squared x n


def test_recovers_offset_far_from_earth_scipy(scipy_far):
    # 40000 s at 40 s between 6.2e8 and 3.8e8 m: the centre of mass is exactly Keplerian here
    est = invert_com_offset(scipy_far, bounds=BOX, truth=S.COM, rng=0)
    assert est.success
    # brief: 1e-4 m; observed 1e-7 .. 1e-6 m (PSO ftol stop; position rounding 1e-7 m)
    assert np.max(np.abs(est.errors)) < 1e-4
    assert est.history_x.shape == (est.nit + 1, 3)
    assert np.all(np.diff(est.history_f) <= 0)


def test_recovers_offset_package_pipeline(flyby_obs, flyby_body):
    # Coupled orbit/attitude (degree-4 gravity): the quadrupole force is ~3e-15 m/s^2 beyond
    # 3e8 m, so the Kepler assumption holds to ~1e-6 m over the paper's 40000 s window.
    obs = flyby_obs.window(0.0, 40000.0).subsample(8)  # every 40 s (1001 samples)
    est = invert_com_offset(obs, bounds=flyby_body, truth=flyby_body, rng=3)
    assert est.success
    assert np.max(np.abs(est.errors)) < 1e-4  # observed 4e-7 m
    np.testing.assert_allclose(est.meta["bounds_m"],
                               np.stack([flyby_body.points.min(0), flyby_body.points.max(0)], 1))


def test_inertia_is_recorded_not_used(scipy_far):
    a = invert_com_offset(scipy_far, bounds=BOX, rng=5, max_iter=30)
    b = invert_com_offset(scipy_far, bounds=BOX, rng=5, max_iter=30, inertia=np.ones(5))
    np.testing.assert_array_equal(a.x, b.x)  # Eqs. 13-16 do not involve I
    assert b.meta["inertia_ratios_fixed"] == [1.0] * 5


@pytest.mark.slow
def test_paper_scale_reproduction(flyby_obs, flyby_body):
    """The paper's Sec. 3.1 run: 40000 s at 5 s (8001 samples), 50 particles, <= 2000 iter."""
    obs = flyby_obs.window(0.0, 40000.0)
    from flybyinv.invert import invert_inertia
    est_i = invert_inertia(obs, truth=flyby_body, rng=11)
    est_t = invert_inertia(obs, truth=flyby_body, rng=11, start="truth-centred")
    est_c = invert_com_offset(obs, bounds=flyby_body, truth=flyby_body, inertia=est_i, rng=11)
    assert est_i.success and est_t.success and est_c.success
    assert np.max(np.abs(est_i.errors)) < 1e-5  # paper Table 3: < 1e-5; observed 7e-8
    assert np.max(np.abs(est_t.errors)) < 1e-5
    assert np.max(np.abs(est_c.errors)) < 1e-5  # paper: < 5e-6 m; observed 4e-7 m


def _surrogate(o, box=BOX):
    from flybyinv.invert.offset.kepler_fit import PolynomialKeplerFit
    fit = KeplerFit(o.t, o.r_o, o.v_o, o.q, o.omega, S.GM)
    return fit, PolynomialKeplerFit(fit, box)


def test_compiled_surrogate_equals_its_numpy_form(scipy_far):
    # chebyshev_cubic_cost against chebvander/einsum/BLAS on the same factor R: the two sum
    # Y = R T(s) in different orders, nothing else, so |dY_r| <= 64 eps (|R| |T|)_r and
    # |dJ| <= 2 sum_r |Y_r| |dY_r| (+ its square): a wrong index or recurrence is far outside
    from flybyinv.invert.offset.kepler_fit import _basis
    _fit, quad = _surrogate(S.with_noise(scipy_far, 2))
    rng = np.random.default_rng(1)
    X = np.vstack([rng.uniform(BOX[:, 0], BOX[:, 1], size=(200, 3)), BOX[:, 0], BOX[:, 1],
                   S.COM + rng.normal(0, 1e-3, (20, 3))])
    T = _basis((X - quad.centre) / quad.half)
    Y = T @ quad.r_factor.T
    dY = 64 * np.finfo(float).eps * (np.abs(T) @ np.abs(quad.r_factor).T)
    bound = np.sum(2 * np.abs(Y) * dY + dY ** 2, axis=1)
    assert np.all(np.abs(quad(X) - quad.reference(X)) <= bound)
    assert np.all(np.abs(quad(X) - quad.reference(X)) <= 1e-12 * quad.reference(X) + 1e-12)


def test_surrogate_factor_is_the_interpolants(scipy_far):
    # the factor of R_F B^-T (no solve with 3n right-hand sides) against the definition: the
    # QR of the coefficients B^-1 F; same |R T|^2 to rounding (observed 1e-13 relative)
    from flybyinv.invert.offset.kepler_fit import GRID, _basis
    fit, quad = _surrogate(S.with_noise(scipy_far, 2))
    F = np.stack([fit.residuals(quad.centre + quad.half * g).ravel() for g in GRID])
    R_def = np.linalg.qr(np.linalg.solve(_basis(GRID), F).T, mode="r")
    X = np.random.default_rng(2).uniform(BOX[:, 0], BOX[:, 1], size=(100, 3))
    Y = _basis((X - quad.centre) / quad.half) @ R_def.T
    np.testing.assert_allclose(quad(X), np.einsum("ij,ij->i", Y, Y), rtol=1e-11)


def test_attitude_noise_alone_keeps_the_surrogate(scipy_far):
    # sigma_r = 0, attitude noise on (the paper's Fig. 12a attitude case): 1e-7 J at the
    # minimum is below the exact J's own rounding, so the check used to fail on rounding alone
    # and rerun the swarm on the exact objective; with the rounding term it keeps the
    # surrogate, and the answer is the exact objective's to far below the scatter
    from flybyinv.observe import NoiseModel
    obs = S.with_noise(scipy_far, 3, NoiseModel(position=0.0, velocity=0.0, attitude=1e-4,
                                                angular_velocity=0.0))
    fast = invert_com_offset(obs, bounds=BOX, truth=S.COM, rng=4, max_iter=500)
    slow = invert_com_offset(obs, bounds=BOX, truth=S.COM, rng=4, max_iter=500,
                             objective="exact")
    assert fast.meta["objective"].startswith("cubic surrogate")
    assert fast.meta["surrogate_check_worst"] <= 1.0
    scatter = np.max(np.abs(slow.errors))
    assert np.max(np.abs(fast.x - slow.x)) < 0.01 * scatter, (fast.x - slow.x, scatter)


def test_surrogate_of_a_window_shorter_than_its_64_coefficients(scipy_far):
    # 15 samples = 45 residual components < 64 coefficients: the factor has 45 rows, padded
    # with zero rows; the surrogate is still the interpolant (the compiled loop never reads
    # past the factor)
    from flybyinv.invert.offset.kepler_fit import GRID, PolynomialKeplerFit, _basis
    o = S.with_noise(scipy_far, 2)
    sl = slice(0, 15)
    fit = KeplerFit(o.t[sl], o.r_o[sl], o.v_o[sl], o.q[sl], o.omega[sl], S.GM)
    quad = PolynomialKeplerFit(fit, BOX)
    assert quad.r_factor.shape == (64, 64)
    F = np.stack([fit.residuals(quad.centre + quad.half * g).ravel() for g in GRID])
    coef = np.linalg.solve(_basis(GRID), F)
    X = np.random.default_rng(3).uniform(BOX[:, 0], BOX[:, 1], size=(50, 3))
    direct = np.sum((_basis((X - quad.centre) / quad.half) @ coef) ** 2, axis=1)
    np.testing.assert_allclose(quad(X), direct, rtol=1e-10)
