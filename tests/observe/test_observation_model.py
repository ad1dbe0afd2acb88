"""The one typed record of how observations were made (issue 16 item 1): written and read back
whole, unobserved quantities absent, line-of-sight covariance kept and whitened in one place,
tracks merged, the force model carried to the estimators and the bound."""

import numpy as np
import pytest

from flybyinv import GM_EARTH
from flybyinv.core.kepler import kepler_propagate
from flybyinv.dynamics import DOP853, InitialState, Perturbations, Trajectory, propagate
from flybyinv.errors import EstimationError, ObservationFileError
from flybyinv.observe import NoiseModel, observe, read_observations, write_observations
from flybyinv.observe.merge import merge_tracks
from flybyinv.observe.model import FRAME_EME2000, ObservationModel
from flybyinv.observe.noise import MixedNoise, TrackNoise
from flybyinv.observe.noise_spec import noise_from_record, noise_from_spec
from flybyinv.observe.tracking import Track, TrackingPlan, observe_plan
from flybyinv.observe.whitening import covariances, whiten, whiteners

EPOCH = "2029-04-13T13:30:00"
R0 = np.array([-165344.684, -60869.150, -78313.512]) * 1e3
V0 = np.array([4.428878, 2.949831, 3.153686]) * 1e3
FULL = Perturbations(earth_j2=True, moon=True, sun=True, epoch=EPOCH)


@pytest.fixture(scope="module")
def kepler_2029():
    """Two-body 2029 arc, 60 s samples over 2 h, a slow spin; EME2000 frame, TDB epoch."""
    t = np.arange(0.0, 7200.0 + 1, 60.0)
    r, v = kepler_propagate(R0, V0, t, GM_EARTH)
    n = t.size
    return Trajectory(t, r, v, np.tile([1.0, 0, 0, 0], (n, 1)), np.tile([0, 0, 5.7e-5], (n, 1)),
                      meta={"epoch_tdb": EPOCH, "frame": FRAME_EME2000, "gm": GM_EARTH})


@pytest.fixture(scope="module")
def perturbed():
    """A short perturbed flyby (Earth J2, Moon, Sun) of a small point body."""
    from flybyinv.body import Ellipsoid, build_body
    body = build_body(Ellipsoid(200.0, 150.0, 120.0), n_points=2000)
    ini = InitialState(R0, V0, [0.9, 0.1, -0.3, 0.2], [1e-5, 2e-5, 6.3e-5])
    tr = propagate(body, ini, 2000.0, integrator=DOP853(rtol=1e-11), output_step=20.0,
                   perturbations=FULL)
    return body, tr


@pytest.mark.parametrize("suffix", [".ecsv", ".csv"])
def test_model_round_trips_through_files(perturbed, tmp_path, suffix):
    _, tr = perturbed
    obs = observe(tr, [1.0, -2.0, 0.5], noise=NoiseModel.paper_baseline().scaled(10), rng=3)
    m = obs.model
    assert m.perturbations is not None and m.force_model == "earth_j2+moon+sun"
    assert m.epoch == "2029-04-13T13:30:00.000" and m.noise.position == pytest.approx(1e-6)
    path = tmp_path / f"obs{suffix}"
    write_observations(obs, path)
    back = read_observations(path)
    assert back.model.to_meta() == m.to_meta()          # the whole record, force model included
    assert back.model.same_force_model(FULL)
    np.testing.assert_array_equal(back.r_o, obs.r_o)


def test_legacy_file_without_the_record_is_read_from_its_loose_keys(tmp_path):
    text = ("# flybyinv_schema: 1\n# flybyinv_table: \"observations\"\n"
            "# gm: 3.9e14\n# noise: {\"kind\": \"relative\", \"position\": 1e-07}\n"
            "# observables: [\"position\", \"velocity\"]\n"
            "t[s],r_o_x[m],r_o_y[m],r_o_z[m],v_o_x[m/s],v_o_y[m/s],v_o_z[m/s],"
            "sigma_r_x[m],sigma_r_y[m],sigma_r_z[m],sigma_v_x[m/s],sigma_v_y[m/s],"
            "sigma_v_z[m/s]\n"
            "0.0,4e7,0.0,0.0,0.0,3e3,0.0,4,4,4,3e-4,3e-4,3e-4\n"
            "10.0,4e7,3e4,0.0,0.0,3e3,0.0,4,4,4,3e-4,3e-4,3e-4\n")
    path = tmp_path / "old.csv"
    path.write_text(text)
    obs = read_observations(path)
    assert obs.model.gm == 3.9e14 and obs.model.noise.position == 1e-7
    assert obs.observables == ("position", "velocity") and obs.q is None
    assert "gm" not in obs.meta and "noise" not in obs.meta   # one record, no stale copies


def test_a_track_records_only_its_observables(kepler_2029, tmp_path):
    plan = TrackingPlan((Track("radar", ("position", "velocity"), 60.0,
                               noise=NoiseModel(position=1e-7, velocity=1e-7)),))
    radar = observe_plan(kepler_2029, np.zeros(3), plan, rng=1)["radar"]
    assert radar.observables == ("position", "velocity")
    assert radar.q is None and radar.omega is None and radar.sigma_att is None
    path = tmp_path / "radar.ecsv"
    write_observations(radar, path)
    header = path.read_text().split("\n# meta")[0]
    assert "q_w" not in header and "omega_x" not in header and "sigma_att" not in header
    back = read_observations(path)
    assert back.q is None and back.observables == ("position", "velocity")
    # an estimator that needs the attitude says so instead of fitting columns that are not data
    from flybyinv.invert import invert_inertia
    with pytest.raises(EstimationError, match="needs attitude, angular_velocity"):
        invert_inertia(back, method="batch")


def test_line_of_sight_covariance_is_kept_and_whitened(kepler_2029, tmp_path):
    noise = TrackNoise(range_m=10.0, sky_angle_arcsec=0.5, range_rate_mm_s=2.0)
    plan = TrackingPlan((Track("radar", ("position", "velocity"), 60.0, noise=noise),))
    obs = observe_plan(kepler_2029, np.zeros(3), plan, rng=7)["radar"]
    truth = observe(kepler_2029, np.zeros(3))
    los = obs.r_o - 0.0  # geocentric track without stations: line of sight from Earth's centre
    los = np.asarray(truth.r_o) / np.linalg.norm(truth.r_o, axis=1)[:, None]
    rho = np.linalg.norm(truth.r_o, axis=1)
    C = covariances(obs.sigma_r, obs.corr_r)
    along = np.einsum("ki,kij,kj->k", los, C, los)
    # the record is the full covariance: 10 m along the line of sight, 0.5" across (1e-9)
    np.testing.assert_allclose(np.sqrt(along), 10.0, rtol=1e-9)
    across = rho * 0.5 / 206264.80624709636
    np.testing.assert_allclose(np.trace(C, axis1=1, axis2=2), 100.0 + 2 * across ** 2,
                               rtol=1e-9)
    W = whiteners(obs.sigma_r, obs.corr_r)
    np.testing.assert_allclose(W @ C @ np.swapaxes(W, 1, 2), np.broadcast_to(np.eye(3), C.shape),
                               atol=1e-9)
    e = whiten(W, np.asarray(obs.r_o) - np.asarray(truth.r_o))
    # 121 x 3 whitened errors of unit variance: their variance within 4 sampling sigmas
    assert abs(np.var(e) - 1.0) < 4 * np.sqrt(2 / e.size)
    diag = np.asarray(obs.r_o - truth.r_o) / obs.sigma_r   # what dividing by sigmas would give
    assert abs(np.mean(diag[:, 0] * diag[:, 1])) > 0.1     # ... correlated axes
    path = tmp_path / "los.ecsv"
    write_observations(obs, path)
    back = read_observations(path)
    np.testing.assert_array_equal(back.corr_r, obs.corr_r)
    assert isinstance(back.model.noise, TrackNoise) and back.model.noise.range_m == 10.0


def test_tracks_merge_into_one_set_of_observations(kepler_2029):
    tracks = (Track("radar", ("position", "velocity"), 60.0,
                    noise=NoiseModel(position=1e-7, velocity=1e-7)),
              Track("imaging", ("attitude", "angular_velocity"), 60.0,
                    noise=NoiseModel(attitude=1e-4, angular_velocity=1e-7)))
    obs = observe_plan(kepler_2029, np.zeros(3), TrackingPlan(tracks), rng=2)
    merged = merge_tracks([obs["radar"], obs["imaging"]])
    assert merged.observables == ("position", "velocity", "attitude", "angular_velocity")
    np.testing.assert_array_equal(merged.r_o, obs["radar"].r_o)
    np.testing.assert_array_equal(merged.q, obs["imaging"].q)
    assert isinstance(merged.model.noise, MixedNoise)
    assert merged.model.noise.law_of("attitude").attitude == 1e-4
    assert noise_from_record(merged.model.noise.to_dict()) == merged.model.noise
    # a track on another grid cannot give the attitude at every position sample
    coarse = observe_plan(kepler_2029, np.zeros(3), TrackingPlan((Track(
        "imaging", ("attitude", "angular_velocity"), 120.0),)), rng=2)["imaging"]
    with pytest.raises(ObservationFileError, match="attitude .* is missing at t = 60"):
        merge_tracks([obs["radar"], coarse])
    other = obs["imaging"].with_model(ObservationModel(
        observables=("attitude", "angular_velocity"), gm=3.9e14, epoch=EPOCH,
        frame=FRAME_EME2000))
    with pytest.raises(ObservationFileError, match="not tracks of one run: `gm`"):
        merge_tracks([obs["radar"], other])


def test_estimates_record_and_check_the_force_model(perturbed):
    from flybyinv.invert import invert_com_offset, invert_inertia
    body, tr = perturbed
    obs = observe(tr, body.com_offset, noise=NoiseModel.paper_baseline(), rng=1)
    est = invert_com_offset(obs, bounds=body, method="joint")
    assert est.force_model == "earth_j2+moon+sun"
    assert est.meta["force_model_source"] == "data" and est.meta["force_model_mismatch"] is None
    # an explicit other model is allowed, recorded, and named
    kepler = invert_com_offset(obs, bounds=body, method="joint", perturbations=None)
    assert kepler.force_model == "kepler" and kepler.meta["force_model_source"] == "option"
    assert "the data were made with earth_j2+moon+sun" in kepler.meta["force_model_mismatch"]
    # an estimator that cannot fly the data's model is not trusted on these data (-7)
    with pytest.warns(Warning, match="force-model mismatch"):
        lin = invert_inertia(obs, method="linear")
    assert lin.status == -7 and "force-model mismatch" in lin.message
    with pytest.raises(EstimationError, match="has no `perturbations` option"):
        invert_inertia(obs, method="linear", perturbations=FULL)


def test_noise_free_data_are_flagged_not_given_a_sigma(perturbed):
    from flybyinv.invert import invert_com_offset
    body, tr = perturbed
    est = invert_com_offset(observe(tr, body.com_offset), bounds=body, method="joint")
    assert est.meta["noise_free_data"] is True
    assert any("noise-free data" in f["message"] for f in est.flags)


def test_one_noise_grammar():
    ten = noise_from_spec("paper-baseline*10")
    assert ten.kind == "relative" and ten.position == pytest.approx(1e-6)
    assert ten.attitude == pytest.approx(NoiseModel.paper_baseline().scaled(10).attitude)
    assert noise_from_spec({"range_m": 5.0}) == TrackNoise(range_m=5.0)
    assert noise_from_spec({"kind": "line-of-sight", "sky_angle_arcsec": 0.1}) == \
        TrackNoise(sky_angle_arcsec=0.1)
    assert noise_from_spec({"position": "50m", "velocity": "1mm/s"}).kind == "absolute"
    for law in (NoiseModel.paper_baseline(), TrackNoise(range_m=1.0)):
        assert noise_from_record(law.to_dict()) == law
