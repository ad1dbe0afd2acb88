"""The joint orbit + offset fit on instrument measurements (issue 17, item 4): noise-free
recovery from radar + astrometry alone on the 2029 geometry, any mix with state observations,
and the attitude rule (samples on the same times, a mismatch an error naming what is missing)."""

import warnings

import measured_truth as T
import numpy as np
import pytest

from flybyinv.errors import EstimationError
from flybyinv.invert.offset.joint_measured import JointMeasuredOptions, joint_measured
from flybyinv.observe import NoiseModel, observe

BOX = np.array([[-250.0, 250.0]] * 3)
measured = T.radar_and_astrometry


def apriori(truth, data):
    return T.apriori(data)


@pytest.fixture(scope="module")
def truth():
    return T.trajectory(2 * 86400.0, 60.0)


def test_noise_free_radar_and_astrometry_recover_the_truth(truth):
    # Kepler truth (closed form: no integrator floor), attitude from the truth. From an a-priori
    # orbit 1 km and 5 cm/s off, the fit returns the offset and the initial state to <= 1e-6 of
    # their formal sigmas (the stated noise law), measured ~2e-8.
    data = measured(truth, draw_noise=False)
    assert {d.kind for d in data} == {"radar_delay", "radar_doppler", "optical_astrometry"}
    x0, state = apriori(truth, data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = joint_measured(data, attitude=truth, bounds=BOX, x0=x0, truth=T.C,
                             options=JointMeasuredOptions(perturbations=None))
    sigma = np.sqrt(np.diag(est.meta["covariance_full"]))
    assert np.all(np.abs(est.errors) <= 1e-6 * sigma[6:9])
    assert np.all(np.abs(np.array(est.meta["initial_state"]) - state) <= 1e-6 * sigma[:6])
    assert est.meta["noise_free"] and est.meta["kinds"] == sorted(d.kind for d in data)


def test_any_mix_with_state_observations_is_weighted_by_each_covariance(truth):
    # Positions/velocities (relative 1e-7) alone, then with the radar and astrometry: the
    # measurements add information, so every offset sigma shrinks; the estimate stays on the
    # truth (noise-free) and the a-priori state may come from the state observations.
    data = measured(truth, draw_noise=False)
    t0 = min(float(d.t.min()) for d in data)
    obs = observe(truth, T.C, cadence=600.0, window=(t0 - 1.0, truth.t[-1]),
                  noise=NoiseModel(position=1e-7, velocity=1e-7, attitude=1e-4,
                                   angular_velocity=1e-7), rng=0)
    clean = observe(truth, T.C, cadence=600.0, window=(t0 - 1.0, truth.t[-1]), rng=0)
    clean = clean.with_model(clean.model.__class__(**{**clean.model.__dict__,
                                                      "noise": obs.model.noise}))
    clean = type(clean)(**{f: getattr(clean, f) for f in ("t", "r_o", "v_o", "q", "omega",
                                                          "meta", "model")},
                        sigma_r=obs.sigma_r, sigma_v=obs.sigma_v, sigma_att=obs.sigma_att,
                        sigma_omega=obs.sigma_omega)
    meas = [d.window(float(clean.t[0]), float(clean.t[-1])) for d in data]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        alone = joint_measured([clean], attitude=truth, bounds=BOX, truth=T.C,
                               options=JointMeasuredOptions(perturbations=None))
        both = joint_measured([clean, *meas], attitude=truth, bounds=BOX, truth=T.C,
                              options=JointMeasuredOptions(perturbations=None))
    s_alone = np.sqrt(np.diag(alone.covariance))
    s_both = np.sqrt(np.diag(both.covariance))
    assert np.all(s_both < s_alone)
    assert np.all(np.abs(both.errors) <= 1e-6 * s_both)


def test_attitude_missing_at_a_sample_is_an_error_naming_it(truth):
    data = measured(truth, draw_noise=False)
    x0, _ = apriori(truth, data)
    radar = next(d for d in data if d.kind == "radar_delay")
    cut = truth.t < float(radar.t[-1]) - 1.0         # attitude samples end before the last one
    short = type(truth)(truth.t[cut], truth.r_c[cut], truth.v_c[cut], truth.q[cut],
                        truth.omega[cut], meta=truth.meta)
    with pytest.raises(EstimationError, match=r"radar_delay \(mono\+bi\): no attitude sample "
                                              r"at t = [\d.]+ s \(\d+ of \d+ samples lack one"):
        joint_measured(data, attitude=short, bounds=BOX, x0=x0,
                       options=JointMeasuredOptions(perturbations=None))
    with pytest.raises(EstimationError, match="measurements alone need an a-priori orbit"):
        joint_measured(data, attitude=truth, bounds=BOX,
                       options=JointMeasuredOptions(perturbations=None))
    with pytest.raises(EstimationError, match="pass `attitude=`"):
        joint_measured(data, bounds=BOX, x0=x0, options=JointMeasuredOptions(perturbations=None))
