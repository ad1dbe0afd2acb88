"""The joint centre-of-mass fit on the perturbed orbit (issue 8 item 3): STM, noise-free truth
recovery with the full force model, Kepler's failure on the real encounter, bias when a term is
omitted."""

import dataclasses
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from flybyinv.dynamics import DOP853, InitialState, Perturbations, propagate
from flybyinv.errors import EstimationError
from flybyinv.invert import invert_com_offset
from flybyinv.invert.common.adequacy import ModelErrorWarning
from flybyinv.invert.orbit_perturbed import PerturbedOrbit, perturbations_from
from flybyinv.observe import NoiseModel, observe

_spec = importlib.util.spec_from_file_location(  # the dynamics tests' asymmetric cloud
    "_dynamics_conftest", Path(__file__).parents[2] / "dynamics" / "conftest.py")
_mod = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_mod)
ellipsoid_cloud = _mod.ellipsoid_cloud

R0 = np.array([-165344.684, -60869.150, -78313.512]) * 1e3     # issue 8: 2029-04-13 13:30 TDB
V0 = np.array([4.428878, 2.949831, 3.153686]) * 1e3
FULL = Perturbations(earth_j2=True, moon=True, sun=True, epoch="2029-04-13T13:30:00")
T_END, CADENCE = 50_000.0, 20.0                                  # through perigee (+29 773 s)


@pytest.fixture(scope="module")
def real_flyby():
    body = ellipsoid_cloud(spacing=20.0)
    ini = InitialState(R0, V0, [0.9, 0.1, -0.3, 0.2], [1e-5, 2e-5, 6.3e-5])
    tr = propagate(body, ini, T_END, integrator=DOP853(rtol=1e-13), output_step=5.0,
                   perturbations=FULL)
    meta = {"gm": 3.986004418e14, "perturbations": tr.meta["perturbations"],
            "epoch_tdb": tr.meta["epoch_tdb"]}
    clean = observe(tr, body.com_offset, cadence=CADENCE, window=(0, T_END),
                    noise=NoiseModel.none(), rng=0, meta=meta)
    noisy = observe(tr, body.com_offset, cadence=CADENCE, window=(0, T_END),
                    noise=NoiseModel.paper_baseline(), rng=1, meta=meta)
    return body, clean, noisy


def test_state_transition_matrix_matches_differences():
    # Variational equations vs central differences of the integrated orbit (steps 100 m,
    # 1e-2 m/s: truncation ~(h/r)^2 ~ 1e-11, integrator noise rtol |r| / 2h ~ 1e-7): agree to
    # 1e-6 of each column's largest entry.
    t = np.linspace(0.0, 40_000.0, 41)
    orb = PerturbedOrbit(t, 3.986004418e14, FULL, rtol=1e-13)
    _, _, Phi = orb.states(R0, V0, stm=True)
    h = np.r_[100.0, 100.0, 100.0, 1e-2, 1e-2, 1e-2]
    for i in range(6):
        d = np.zeros(6)
        d[i] = h[i]
        rp, vp = orb.states(R0 + d[:3], V0 + d[3:])
        rm, vm = orb.states(R0 - d[:3], V0 - d[3:])
        col = np.hstack([rp - rm, vp - vm]) / (2 * h[i])
        scale = np.abs(Phi[:, :, i]).max()
        assert np.abs(Phi[:, :, i] - col).max() <= 1e-6 * scale, i


def test_noise_free_full_model_recovers_offset(real_flyby):
    # Truth and inversion share the force model (from obs.meta by default): the offset comes
    # back to 1e-3 m (the target; measured ~1e-5 m, the coupled-force and integrator
    # floor). The Kepler arc (perturbations=None) on the same data is off by kilometres.
    body, clean, _ = real_flyby
    est = invert_com_offset(clean, bounds=body, method="joint", truth=body.com_offset)
    assert est.meta["dynamics"] == "perturbed: earth_j2+moon+sun"
    assert np.linalg.norm(est.errors) <= 1e-3
    kep = invert_com_offset(clean, bounds=body, method="joint", truth=body.com_offset,
                            perturbations=None)
    assert kep.meta["dynamics"] == "kepler"
    assert np.linalg.norm(kep.errors) > 100.0


def test_omitting_a_term_biases_by_thousands_of_sigma(real_flyby):
    # Baseline noise (1e-7 relative): the full model's error is inside 4 sigma per component;
    # dropping any one term moves the offset by > 100 sigma (measured over 60 000 s: J2 ~2e3,
    # Sun ~4e3, Moon ~1e4 sigma) and the fit statistics flag a model error.
    body, _, noisy = real_flyby
    base = invert_com_offset(noisy, bounds=body, method="joint", truth=body.com_offset)
    sig = np.sqrt(np.diag(base.covariance))
    assert np.all(np.abs(base.errors) <= 4 * sig)
    assert not base.meta["fit"]["model_error_suspected"]
    for term in FULL.names:
        with pytest.warns(ModelErrorWarning):
            est = invert_com_offset(noisy, bounds=body, method="joint", truth=body.com_offset,
                                    perturbations=dataclasses.replace(FULL, **{term: False}))
        assert np.abs((est.x - base.x) / sig).max() > 100, term
        assert est.meta["fit"]["model_error_suspected"], term


def test_perturbations_option_is_checked(real_flyby):
    body, clean, _ = real_flyby
    with pytest.raises(EstimationError, match="`perturbations` must be"):
        invert_com_offset(clean, bounds=body, method="joint", perturbations="moon")
    record = dict(clean.model.perturbations.to_meta(), ephemeris="static")
    with pytest.raises(ValueError, match="cannot be rebuilt"):
        Perturbations.from_meta(record)
    assert Perturbations.from_meta({"terms": []}) is None
    # a record is read by the observation model only; estimators take the object
    with pytest.raises(EstimationError, match="`perturbations` must be None"):
        perturbations_from(clean.model.perturbations.to_meta())
    assert clean.model.same_force_model(Perturbations.from_meta(
        clean.model.perturbations.to_meta()))


def test_attitude_arc_sensitivities_with_tidal_fields(real_flyby):
    # The batch fit's variational columns with the J2/Moon/Sun tidal torques on, vs central
    # differences (steps as the Kepler-arc test in test_batch.py): attitude, omega and ratio
    # columns within 2e-4 of each column's scale.
    from flybyinv.invert import moments3 as M3
    from flybyinv.invert.attitude import AttitudeArc
    from flybyinv.invert.common.validate import observation_window
    from flybyinv.invert.inertia.batch import BatchProblem

    body, clean, _ = real_flyby
    win = observation_window(clean, (28_000.0, 31_000.0))
    tr_r0 = np.asarray(clean.r_o[clean.t == win.t[0]][0])
    tr_v0 = np.asarray(clean.v_o[clean.t == win.t[0]][0])
    arc = AttitudeArc(win.t, (tr_r0, tr_v0, win.t[0]), 3.986004418e14, perturbations=FULL)
    assert arc.node_H.shape == (arc.node_t.size, 3, 3)
    n = win.t.size
    prob = BatchProblem(arc, win.q, win.omega, np.full((n, 3), 1e-4), np.full((n, 3), 1e-11),
                        win.q[0], 7)
    u = M3.observable_basis().T @ M3.normalised_moments3(body)
    x = np.r_[0.0, 0.0, 0.0, win.omega[0], body.normalised_ratios, u]
    _, J, _, _ = prob.evaluate(x)
    steps = np.r_[[1e-6] * 3, [1e-11] * 3, [1e-7] * 5]
    for j, h in enumerate(steps):
        e = np.zeros(x.size)
        e[j] = h
        fd = (prob.evaluate(x + e)[0] - prob.evaluate(x - e)[0]) / (2 * h)
        assert np.abs(fd - J[:, :, j]).max() < 2e-4 * np.abs(J[:, :, j]).max(), j


@pytest.mark.slow
def test_noise_free_batch_ratios_with_the_full_model(real_flyby):
    # Truth and inversion share J2 + Moon + Sun (orbit and degree-2 tidal torques) and the
    # octupole: the ratios come back to the 1e-8 (measured 6e-11 over 50 000 s at
    # 20 s cadence). The same fit on a Kepler arc with Earth's torque only is off by ~1e-4.
    from flybyinv.invert import invert_inertia

    body, clean, _ = real_flyby
    est = invert_inertia(clean, method="batch", truth=body, com_offset=body.com_offset,
                         moments3=True)
    assert est.meta["dynamics"] == "perturbed: earth_j2+moon+sun"
    assert np.abs(est.errors).max() <= 1e-8
    kep = invert_inertia(clean, method="batch", truth=body, com_offset=body.com_offset,
                         moments3=True, perturbations=None)
    assert kep.meta["dynamics"] == "kepler"
    assert np.abs(kep.errors).max() > 1e-5
