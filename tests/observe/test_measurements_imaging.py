"""Spacecraft landmark imaging (issue 17, item 4): the model against a pinhole projection written
here (its own look-at camera and rotation algebra, scipy's Rotation), the partials against
central differences, which landmarks a simulated image holds, and the files.

Tolerances: projection 1e-9 px (float64 rounding of ~500 px through two rotations); partials
1e-6 relative (differences of 1e-6 rad and 1 m on a smooth function)."""

import measured_truth as T
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from flybyinv.body.builtin import apophis_like
from flybyinv.body.shapes import Ellipsoid
from flybyinv.errors import TrackingError
from flybyinv.observe.measurements import Camera, LandmarkImaging, ReferenceState
from flybyinv.observe.measurements import measurement_model as model_of
from flybyinv.observe.measurements.ecsv import read_imaging, write_imaging
from flybyinv.observe.measurements.simulate import MeasurementTrack, observe_measurements
from flybyinv.observe.measurements.simulate_attitude import (
    camera_pointing,
    select_landmarks,
    spacecraft_positions,
)
from flybyinv.observe.model import ObservationModel
from flybyinv.observe.noise import InstrumentNoise

AXES = (221.934, 153.121, 144.573)
OFFSET = [8000.0, 4000.0, 3000.0]


def _look_at(p):
    """Camera -> N matrix of a camera at p (relative to the target) looking at the target, its x
    axis horizontal (perpendicular to N's z) — written here independently."""
    z = -np.asarray(p, float) / np.linalg.norm(p)
    x = np.array([-z[1], z[0], 0.0])            # e_z × z
    x /= np.linalg.norm(x)
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2],
                  z[0] * x[1] - z[1] * x[0]])
    return np.column_stack([x, y, z])


@pytest.fixture(scope="module")
def images():
    rng = np.random.default_rng(4)
    n = 40
    tr = T.trajectory(3600.0, 60.0)
    lm = rng.normal(size=(12, 3)) * 150.0
    idx = rng.integers(0, 12, n)
    t = np.sort(rng.choice(tr.t, n))
    p_sc = np.asarray(OFFSET) + rng.normal(size=(n, 3)) * 500.0
    q = Rotation.random(n, random_state=5).as_quat(scalar_first=True)
    cam = Camera(focal_length_m=0.15, pixel_pitch_m=14e-6, width_px=1020, height_px=1020)
    value = LandmarkImaging(t=t, landmark=idx, landmarks=lm, u=np.zeros(n), v=np.zeros(n),
                            sc_position=p_sc, camera_q=camera_pointing(p_sc), sigma_px=1.0,
                            camera=cam, model=ObservationModel.from_trajectory_meta(tr.meta))
    return value, ReferenceState(t, np.zeros((n, 3)), np.zeros((n, 3)), q)


def test_pixels_match_a_pinhole_projection_written_here(images):
    value, state = images
    uv = model_of(value).predict(state)
    k = value.camera.focal_length_m / value.camera.pixel_pitch_m
    for j in range(len(value)):
        M = _look_at(value.sc_position[j])
        assert np.allclose(Rotation.from_quat(value.camera_q[j], scalar_first=True).as_matrix(),
                           M, atol=1e-12)
        d = Rotation.from_quat(state.q[j], scalar_first=True).apply(
            np.array(value.landmarks[value.landmark[j]])) - value.sc_position[j]
        x, y, z = M.T @ d
        assert uv[j, 0] == pytest.approx(510.0 + k * x / z, abs=1e-9)
        assert uv[j, 1] == pytest.approx(510.0 + k * y / z, abs=1e-9)


def test_the_reference_point_images_at_the_principal_point(images):
    value, state = images
    centre = LandmarkImaging(t=value.t, landmark=0, landmarks=np.zeros((1, 3)), u=value.u,
                             v=value.v, sc_position=value.sc_position, camera_q=value.camera_q,
                             camera=value.camera, model=value.model)
    assert np.allclose(model_of(centre).predict(state), 510.0, atol=1e-9)


def test_partials_match_central_differences(images):
    value, state = images
    model = model_of(value)
    P = model.partials(state)
    rot = Rotation.from_quat(state.q, scalar_first=True)
    num = np.zeros((len(value), 2, 3))
    h = 1e-6
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        up = model.predict(ReferenceState(state.t, state.r, state.v, (
            rot * Rotation.from_rotvec(d)).as_quat(scalar_first=True)))
        dn = model.predict(ReferenceState(state.t, state.r, state.v, (
            rot * Rotation.from_rotvec(-d)).as_quat(scalar_first=True)))
        num[:, :, i] = (up - dn) / (2 * h)
    assert np.max(np.abs(P["phi"] - num)) <= 1e-6 * np.abs(num).max()
    h = 1.0
    from dataclasses import replace
    for i in range(3):
        d = np.zeros(3)
        d[i] = h
        up = model_of(replace(value, sc_position=value.sc_position + d)).predict(state)
        dn = model_of(replace(value, sc_position=value.sc_position - d)).predict(state)
        num[:, :, i] = (up - dn) / (2 * h)
    assert np.max(np.abs(P["sc_position"] - num)) <= 1e-6 * np.abs(num).max()
    assert not np.any(P["r"]) and not np.any(P["v"])


def _simulate(shape, camera=None, landmarks=150, require_lit=True):
    tr = T.trajectory(7200.0, 60.0)
    track = MeasurementTrack("ramses", "imaging", 600.0, (), spacecraft={"offset_m": OFFSET},
                             camera=camera, landmarks=landmarks, require_lit=require_lit,
                             noise=InstrumentNoise(px=1.0))
    out = observe_measurements(tr, T.C, [track], rng=0, draw_noise=False, shape=shape)
    return tr, out["ramses"][0]


def test_images_hold_only_landmarks_in_view_facing_and_lit():
    shape = Ellipsoid(*AXES)
    tr, im = _simulate(shape)
    lm, normals = select_landmarks(shape, 150)
    assert np.allclose(im.landmarks, lm)
    from flybyinv.observe.stations import sun_direction
    sun = sun_direction(im.model.epoch, np.unique(im.t))
    for i, t in enumerate(np.unique(im.t)):
        k = int(np.searchsorted(tr.t, t))
        R = Rotation.from_quat(tr.q[k], scalar_first=True)
        pos, n_n = R.apply(lm), R.apply(normals)
        facing = np.einsum("ij,ij->i", n_n, np.asarray(OFFSET) - pos) > 0
        lit = n_n @ sun[i] > 0
        seen = set(im.landmark[im.t == t])
        assert seen == set(np.flatnonzero(facing & lit))   # the whole body is in the field
    rows = model_of(im).predict(ReferenceState(im.t, np.zeros((len(im), 3)),
                                               np.zeros((len(im), 3)),
                                               tr.q[np.searchsorted(tr.t, im.t)]))
    assert np.allclose(rows, im.values, atol=1e-9)


def test_a_narrow_field_drops_the_landmarks_outside_it():
    _, wide = _simulate(Ellipsoid(*AXES))
    _, narrow = _simulate(Ellipsoid(*AXES), camera={"width_px": 300, "height_px": 200})
    assert 0 < len(narrow) < len(wide)
    assert np.all((narrow.u >= 0) & (narrow.u < 300) & (narrow.v >= 0) & (narrow.v < 200))


def test_landmarks_hidden_by_another_lobe_are_not_observed():
    """On the bilobed built-in shape some landmarks facing the camera and lit are behind the
    other lobe (ray test); the images hold fewer rows than the normals alone allow."""
    shape = apophis_like()
    tr, im = _simulate(shape, landmarks=300)
    lm, normals = select_landmarks(shape, 300)
    from flybyinv.observe.stations import sun_direction
    times = np.unique(im.t)
    sun = sun_direction(im.model.epoch, times)
    by_normals = 0
    for i, t in enumerate(times):
        R = Rotation.from_quat(tr.q[int(np.searchsorted(tr.t, t))], scalar_first=True)
        pos, n_n = R.apply(lm), R.apply(normals)
        by_normals += np.count_nonzero((np.einsum("ij,ij->i", n_n, np.asarray(OFFSET) - pos)
                                        > 0) & (n_n @ sun[i] > 0))
    assert 0 < len(im) < by_normals


def test_spacecraft_table_and_errors():
    p = spacecraft_positions({"table": [[0.0, 1e4, 0, 0], [100.0, 2e4, 0, 0],
                                        [200.0, 3e4, 0, 0]]}, [50.0, 150.0])
    assert np.allclose(p[:, 0], [1.5e4, 2.5e4])
    with pytest.raises(TrackingError, match="offset_m"):
        spacecraft_positions({"offset_m": [0, 0, 0]}, [0.0])
    with pytest.raises(TrackingError, match="covers"):
        spacecraft_positions({"table": [[0.0, 1, 2, 3], [10.0, 1, 2, 3]]}, [20.0])
    with pytest.raises(TrackingError, match="spacecraft"):
        MeasurementTrack("x", "imaging", 60.0, ())
    with pytest.raises(TrackingError, match="shape"):
        observe_measurements(T.trajectory(600.0, 60.0), T.C, [MeasurementTrack(
            "x", "imaging", 60.0, (), spacecraft={"offset_m": OFFSET})])


def test_imaging_ecsv_round_trip(tmp_path):
    _, im = _simulate(Ellipsoid(*AXES), landmarks=60)
    im = im.with_values(im.values + 0.25)
    path = tmp_path / "images.ecsv"
    write_imaging(path, im)
    back = read_imaging(path)
    for name in ("t", "landmark", "u", "v", "sigma_px", "sc_position", "camera_q"):
        assert np.array_equal(getattr(back, name), getattr(im, name)), name
    seen = np.unique(im.landmark)
    assert np.array_equal(back.landmarks[seen], im.landmarks[seen])
    assert back.camera == im.camera and back.model.to_meta() == im.model.to_meta()
    assert back.meta["rows"][0] == 1
