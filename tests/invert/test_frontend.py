"""Front-end validation and dispatch of flybyinv.invert (one test per rule)."""

import json

import _synthetic as S
import numpy as np
import pytest

import flybyinv.invert as inv
from flybyinv.errors import EstimationError
from flybyinv.invert import (
    InertiaEstimate,
    InversionResult,
    invert,
    invert_com_offset,
    invert_inertia,
)

BOX = np.array([[-120.0, 120.0], [-250.0, 250.0], [-170.0, 170.0]])


def _replace(obs, **fields):
    return S.SyntheticObs(**{**vars(obs), **fields})


def test_unknown_method_lists_allowed(scipy_perigee):
    with pytest.raises(EstimationError, match=r"`method` must be one of \['batch', 'integral', "
                                              r"'linear', 'paper-pso'\]"):
        invert_inertia(scipy_perigee, method="magic")
    with pytest.raises(EstimationError, match="`method` must be one of"):
        invert_com_offset(scipy_perigee, bounds=BOX, method="linear")


def test_unknown_option_named(scipy_perigee):
    with pytest.raises(EstimationError, match="unknown option `particles`"):
        invert_inertia(scipy_perigee, particles=10)


def test_window_outside_data(scipy_perigee):
    with pytest.raises(EstimationError, match="`window`.*outside the data"):
        invert_inertia(scipy_perigee, window=(-100.0, 500.0))
    with pytest.raises(EstimationError, match="t_end > t_start"):
        invert_inertia(scipy_perigee, window=(500.0, 100.0))


def test_window_too_short_for_stencil(scipy_perigee):
    with pytest.raises(EstimationError, match="`window` holds 5 samples.*at least 6"):
        invert_inertia(scipy_perigee, window=(0.0, 20.0))  # 5 samples, 5-point stencil
    with pytest.raises(EstimationError, match="order=6"):
        invert_inertia(scipy_perigee, window=(0.0, 30.0), order=6)
    with pytest.raises(EstimationError, match="`order` must be one of"):
        invert_inertia(scipy_perigee, order=5)


@pytest.mark.parametrize("field", ["t", "r_o", "v_o", "q", "omega"])
def test_non_finite_observation_named(scipy_perigee, field):
    bad = np.array(getattr(scipy_perigee, field), dtype=float)
    bad.flat[7] = np.nan
    with pytest.raises(EstimationError, match=f"`obs.{field}` contains 1 non-finite"):
        invert_inertia(_replace(scipy_perigee, **{field: bad}))


def test_missing_field_and_shape(scipy_perigee):
    class NoOmega:
        t, r_o, v_o, q = (scipy_perigee.t, scipy_perigee.r_o, scipy_perigee.v_o,
                          scipy_perigee.q)
    with pytest.raises(EstimationError, match="no field `omega`"):
        invert_inertia(NoOmega())
    with pytest.raises(EstimationError, match=r"`obs.q` must have shape \(1601, 4\)"):
        invert_inertia(_replace(scipy_perigee, q=scipy_perigee.q[:, :3]))


def test_non_uniform_sampling(scipy_perigee):
    t = scipy_perigee.t.copy()
    t[100:] += 0.5
    with pytest.raises(EstimationError, match="`t` must be uniformly sampled"):
        invert_inertia(_replace(scipy_perigee, t=t))
    # the Kepler fit does not need uniform sampling
    invert_com_offset(_replace(scipy_perigee, t=t), bounds=BOX, max_iter=2, rng=0)


def test_gm_resolution(scipy_perigee):
    est = invert_inertia(scipy_perigee, max_iter=2, rng=0)   # duck-typed: no observation model
    assert est.meta["gm_source"] == "default" and est.meta["gm"] == S.GM
    from flybyinv.observe import Observations
    from flybyinv.observe.model import ObservationModel
    real = Observations(t=scipy_perigee.t, r_o=scipy_perigee.r_o, v_o=scipy_perigee.v_o,
                        q=scipy_perigee.q, omega=scipy_perigee.omega,
                        model=ObservationModel(gm=3.9e14))
    est = invert_inertia(real, max_iter=2, rng=0)
    assert est.meta["gm_source"] == "observation model" and est.meta["gm"] == 3.9e14
    with pytest.raises(EstimationError, match="`gm` must be finite and > 0"):
        invert_inertia(scipy_perigee, gm=-1.0)


def test_rng_seed_recorded_and_reproducible(scipy_perigee):
    a = invert_inertia(scipy_perigee, max_iter=40, rng=9)
    b = invert_inertia(scipy_perigee, max_iter=40, rng=9)
    np.testing.assert_array_equal(a.history_x, b.history_x)
    assert a.seed == 9
    assert invert_inertia(scipy_perigee, max_iter=2, rng=np.random.default_rng(1)).seed is None
    assert isinstance(invert_inertia(scipy_perigee, max_iter=2).seed, int)  # drawn, recorded
    with pytest.raises(EstimationError, match="`rng`"):
        invert_inertia(scipy_perigee, rng="seed")


def test_truth_forms(scipy_perigee, flyby_body):
    I = S.ellipsoid_inertia()
    r = invert_inertia(scipy_perigee, truth=I, max_iter=2, rng=0).truth
    np.testing.assert_allclose(r, np.array([I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])
                               / I[0, 0], rtol=1e-15)
    t = invert_inertia(scipy_perigee, truth=flyby_body, max_iter=2, rng=0).truth
    np.testing.assert_array_equal(t, flyby_body.normalised_ratios)
    with pytest.raises(EstimationError, match="`truth` must be"):
        invert_inertia(scipy_perigee, truth=np.ones(4))
    with pytest.raises(EstimationError, match="requires `truth=`"):
        invert_inertia(scipy_perigee, start="truth-centred")
    with pytest.raises(EstimationError, match="`truth` must be a MassModel or a finite"):
        invert_com_offset(scipy_perigee, bounds=BOX, truth=[1.0, 2.0])


def test_bounds_rules(scipy_far):
    with pytest.raises(EstimationError, match="`bounds` must be a finite"):
        invert_com_offset(scipy_far, bounds=[[1, -1]] * 3)
    with pytest.raises(TypeError):
        invert_com_offset(scipy_far)  # keyword-only and required


def test_errors_absolute_where_truth_is_zero(scipy_perigee):
    truth = np.array([0.5, 0.8, 0.0, 0.01, -0.02])  # a symmetric body's zero product
    est = invert_inertia(scipy_perigee, truth=truth, max_iter=2, rng=0)
    assert est.errors[2] == est.x[2]  # absolute error (ratio_errors convention), exact
    np.testing.assert_allclose(est.errors[[0, 1]], (est.x[[0, 1]] - truth[[0, 1]])
                               / truth[[0, 1]], rtol=1e-15)
    assert est.meta["errors_absolute"] == [False, False, True, False, False]
    json.dumps(est.to_dict())


def test_invert_both_and_json(scipy_far, flyby_body):
    res = invert(scipy_far, BOX, truth=flyby_body, rng=4,
                 inertia_options={"max_iter": 30}, com_options={"max_iter": 30})
    assert isinstance(res, InversionResult) and isinstance(res.inertia, InertiaEstimate)
    assert res.com_offset.meta["inertia_ratios_fixed"] == res.inertia.x.tolist()
    assert res.inertia.seed != res.com_offset.seed
    json.dumps(res.to_dict())


def test_registry_plugs_in_new_method(scipy_perigee):
    # a new estimator plugs in with its options class; the front end builds and checks the
    # options, the engine gets the object, and the estimate records it
    calls = {}

    @inv.options_class
    class DummyOptions(inv.EstimatorOptions):
        """Options of the dummy estimator."""

        method = "dummy"
        order: int = inv.option(4, "int", "stencil order")
        scale: float = inv.option(1.0, "float", "a scale", check=inv.options.real(positive=True))

    def engine(win, *, gm, truth, gen, seed, options):
        calls.update(n=win.t.size, order=options.order, scale=options.scale)
        return InertiaEstimate(x=np.ones(5), fitness=0.0, nit=0, nfev=0, wall_time=0.0,
                               method="dummy", seed=seed, status=1, message="ok",
                               history_x=np.ones((1, 5)), history_f=np.zeros(1))

    inv.register_inertia_method("dummy", engine, DummyOptions, uses_stencil=True)
    try:
        est = invert_inertia(scipy_perigee, method="dummy", window=(0.0, 100.0), scale=2.0,
                             rng=3)
        assert calls == {"n": 21, "order": 4, "scale": 2.0} and est.seed == 3
        assert est.options == DummyOptions(scale=2.0)
        assert "scale : float, default 1.0" in DummyOptions.__doc__
        with pytest.raises(EstimationError, match="unknown option `n_particles`"):
            invert_inertia(scipy_perigee, method="dummy", n_particles=3)
        with pytest.raises(EstimationError, match="`scale` must be a finite number > 0"):
            invert_inertia(scipy_perigee, method="dummy", scale=-1.0)
    finally:
        del inv.INERTIA_METHODS["dummy"]


def test_invert_com_first_corrects_the_torque_arm(scipy_perigee):
    # Near perigee the r_o-for-r_c model error is ~1e-5 relative (test_euler_pso); estimating
    # the offset first and feeding it to the Euler fit removes it. The Kepler fit on this
    # near-Earth window is itself exact here (the fixture's orbit is Keplerian).
    truth = S.ellipsoid_inertia()
    res = invert(scipy_perigee, BOX, rng=6, com_first=True, truth=None,
                 inertia_options={"max_iter": 2000})
    np.testing.assert_allclose(res.inertia.meta["com_offset_used"], res.com_offset.x)
    ratios = np.array([truth[1, 1], truth[2, 2], truth[0, 1], truth[0, 2], truth[1, 2]]) \
        / truth[0, 0]
    assert np.max(np.abs(res.inertia.x - ratios) / np.abs(ratios)) < 1e-7  # observed ~1e-11
    with pytest.raises(EstimationError, match="`com_first=True`"):
        invert(scipy_perigee, BOX, com_first=True, inertia_options={"com_offset": np.zeros(3)})


@pytest.mark.parametrize("option, value, match", [
    ("n_particles", 1, "`n_particles` must be an integer >= 2"),
    ("max_iter", 0, "`max_iter` must be an integer >= 1"),
    ("start", "random", "`start` must be"),
    ("diag_bounds", (3.0, 1.0), "`diag_bounds`"),
    ("diag_bounds", "wide", "`diag_bounds`"),
    ("offdiag_bound", -0.5, "`offdiag_bound`"),
    ("diag_bounds", (0.0, 0.4), "hi > 1/2"),
    ("bound_tol", -1e-3, "`bound_tol`"),
    ("com_offset", [1.0, 2.0], "`com_offset`"),
    ("ftol", -1.0, "`ftol`"),
    ("r_mode", "swarm", "`r_mode`"),
])
def test_paper_pso_option_rules(scipy_perigee, option, value, match):
    with pytest.raises(EstimationError, match=match):
        invert_inertia(scipy_perigee, **{option: value})
