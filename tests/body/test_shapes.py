"""Shapes: ellipsoid closed forms, mesh reading (all formats), reference points, scaling,
the built-in Apophis-like shape and the two Apophis models in ../shared/data."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from body_testing import CUBE_FACES, CUBE_VERTICES, M_APOPHIS, write_obj

from flybyinv.body import (
    Ellipsoid,
    MeshShape,
    apophis_like,
    build_body,
    load_shape,
    mesh_from_arrays,
    scale_to_extent,
    scale_to_volume,
)

# -- ellipsoid -------------------------------------------------------------------------------------


def test_ellipsoid_closed_forms():
    e = Ellipsoid(120.0, 250.0, 170.0)
    # exact formulas, compared to rounding
    assert e.volume == pytest.approx(4.0 / 3.0 * math.pi * 120 * 250 * 170, rel=1e-15)
    assert e.longest_extent == 500.0
    np.testing.assert_array_equal(e.bounds, [[-120, -250, -170], [120, 250, 170]])
    inertia = e.exact_inertia(M_APOPHIS)
    np.testing.assert_allclose(np.diag(inertia), M_APOPHIS / 5 * np.array(
        [250**2 + 170**2, 120**2 + 170**2, 120**2 + 250**2]), rtol=1e-15)
    assert np.all(inertia == np.diag(np.diag(inertia)))
    props = e.exact_mass_properties(M_APOPHIS)
    np.testing.assert_array_equal(props.com_offset, 0.0)
    assert e.contains([[0, 0, 0], [119.9, 0, 0], [0, 0, 170.1]]).tolist() == [True, True, False]


def test_ellipsoid_rejects_bad_axes():
    with pytest.raises(ValueError, match="`b` must be finite and > 0"):
        Ellipsoid(1.0, -2.0, 3.0)
    with pytest.raises(ValueError, match="`c`"):
        Ellipsoid(1.0, 2.0, float("nan"))


def test_scaling_helpers():
    e = Ellipsoid(1.0, 2.0, 3.0)
    assert scale_to_extent(e, 450.0).longest_extent == pytest.approx(450.0, rel=1e-15)
    assert scale_to_volume(e, 1e6).volume == pytest.approx(1e6, rel=1e-14)
    with pytest.raises(ValueError, match="`metres`"):
        scale_to_extent(e, 0.0)
    cube = mesh_from_arrays(CUBE_VERTICES, CUBE_FACES, name="cube")
    big = cube.scaled(3.0)
    assert big.volume == pytest.approx(27.0 * cube.volume, rel=1e-14)
    assert big.meta["scale"] == 3.0


# -- mesh reading ----------------------------------------------------------------------------------


def test_cube_from_arrays_exact_properties():
    cube = mesh_from_arrays(CUBE_VERTICES + 5.0, CUBE_FACES, reference="origin", name="cube")
    assert cube.volume == pytest.approx(8.0, rel=1e-14)
    assert cube.longest_extent == pytest.approx(2.0 * math.sqrt(3.0), rel=1e-14)
    props = cube.exact_mass_properties(6.0)
    np.testing.assert_allclose(props.com_offset, 5.0, rtol=1e-13)
    # cube of side 2 and mass 6: I = M (2^2 + 2^2) / 12 = 4 about each axis through the COM
    np.testing.assert_allclose(props.inertia_tensor, 4.0 * np.eye(3), atol=1e-12)


@pytest.mark.parametrize("fmt", ["vertex-facet", "nv-nf", "ply", "stl"])
def test_formats_read_the_same_mesh(tmp_path, fmt):
    v, f = CUBE_VERTICES * 0.001 + [0.01, 0.0, 0.0], CUBE_FACES  # a 2 m cube, in km
    if fmt == "vertex-facet":
        path = write_obj(tmp_path / "cube.tab", v, f)
    elif fmt == "nv-nf":
        path = tmp_path / "cube.txt"
        path.write_text(f"{len(v)} {len(f)}\n" + "".join(f"{x} {y} {z}\n" for x, y, z in v)
                        + "".join(f"{a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
    else:
        path = tmp_path / f"cube.{fmt}"
        trimesh.Trimesh(v, f, process=False).export(str(path))
    shape = load_shape(path, units="km", reference="origin")
    # binary PLY/STL store float32 (relative 6e-8 per coordinate, here ~3e-7 on the volume)
    assert shape.volume == pytest.approx(8.0, rel=1e-6)
    np.testing.assert_allclose(shape.bbox_centre, [10.0, 0.0, 0.0], atol=1e-4)
    assert shape.meta["format"] == fmt
    if fmt == "stl":  # STL repeats vertices per triangle; they are merged exactly
        assert shape.meta["merged_vertices"] == 3 * 12 - 8


def test_obj_polygons_slashes_and_relative_indices(tmp_path):
    path = tmp_path / "quads.obj"
    quads = [[1, 2, 4, 3], [5, 7, 8, 6], [1, 5, 6, 2], [3, 4, 8, 7], [1, 3, 7, 5], [2, 6, 8, 4]]
    text = ["o cube", "mtllib none.mtl"]
    text += [f"v {x} {y} {z}" for x, y, z in CUBE_VERTICES] + ["vn 0 0 1", "vt 0 0"]
    for q in quads[:-1]:
        text.append("f " + " ".join(f"{i}/1/1" for i in q))
    text.append("f " + " ".join(str(i - 9) for i in quads[-1]))  # negative (relative) indices
    path.write_text("\n".join(text) + "\n")
    shape = load_shape(path, reference="origin")
    assert shape.faces.shape == (12, 3)
    assert shape.volume == pytest.approx(8.0, rel=1e-14)


def test_inside_out_mesh_is_flipped_and_recorded():
    shape = mesh_from_arrays(CUBE_VERTICES, CUBE_FACES[:, ::-1], name="inside-out")
    assert shape.meta["flipped_inside_out"] is True
    assert shape.volume == pytest.approx(8.0, rel=1e-14)


@pytest.mark.parametrize("reference, expected", [
    ("origin", [0.0, 0.0, 0.0]), ("bbox-centre", [3.0, 2.0, 1.0]),
    ("vertex-mean", [3.0, 2.0, 1.0]), ("centroid", [3.0, 2.0, 1.0]),
    ([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])])
def test_reference_point(reference, expected):
    shape = mesh_from_arrays(CUBE_VERTICES + [3.0, 2.0, 1.0], CUBE_FACES, reference=reference)
    np.testing.assert_allclose(shape.meta["reference_in_file_m"], expected, atol=1e-14)
    np.testing.assert_allclose(shape.bbox_centre, np.array([3.0, 2.0, 1.0]) - expected,
                               atol=1e-14)


def test_bad_units_and_reference():
    with pytest.raises(ValueError, match="`units` must be one of"):
        mesh_from_arrays(CUBE_VERTICES, CUBE_FACES, units="furlong")
    with pytest.raises(ValueError, match="`reference` must be one of"):
        mesh_from_arrays(CUBE_VERTICES, CUBE_FACES, reference="middle")


# -- built-in shape --------------------------------------------------------------------------------


def test_builtin_apophis_like_shape():
    shape = apophis_like()
    assert isinstance(shape, MeshShape)
    assert shape.mesh.is_watertight and shape.mesh.is_winding_consistent
    assert not shape.meta["flipped_inside_out"]
    assert abs(shape.longest_extent - 450.0) <= 10.0       # brief: 450 +- 10 m
    # proportions of the radar model (410 x 349 x 318 m), see builtin.py for why not 450 x 170
    assert 340.0 <= shape.extents[1] <= 400.0 and 300.0 <= shape.extents[2] <= 360.0
    props = shape.exact_mass_properties(M_APOPHIS)
    # dynamically Apophis-like: Table 3 homogeneous ratios are 1.298 / 1.363 (within 15 %)
    assert 1.2 < props.normalised_ratios[0] < 1.5 and 1.3 < props.normalised_ratios[1] < 1.6
    off = props.normalised_ratios[2:]
    # off-diagonal ratios of order 1e-3..1e-2 (paper Table 3), far above rounding
    assert np.all(np.abs(off) > 1e-4) and np.all(np.abs(off) < 5e-2)
    # principal axes are not the B axes: the minimum-inertia axis leans off x by > 1e-4 rad
    _, vecs = np.linalg.eigh(props.inertia_tensor)
    assert math.acos(min(1.0, abs(vecs[0, 0]))) > 1e-4
    assert apophis_like() is shape                         # immutable and cached


def test_builtin_shape_cloud_matches_its_polyhedron():
    shape = apophis_like()
    body = build_body(shape, n_points=60_000, moments="cloud")
    exact = shape.exact_mass_properties(M_APOPHIS)
    # grid discretisation at h ~ 4.5 m: ratios within 3e-3 (measured ~1e-3), COM within 0.3 m
    np.testing.assert_allclose(body.normalised_ratios[:2], exact.normalised_ratios[:2], rtol=3e-3)
    np.testing.assert_allclose(body.normalised_ratios[2:], exact.normalised_ratios[2:], atol=1e-3)
    np.testing.assert_allclose(body.com_offset, exact.com_offset, atol=0.3)


# -- the Apophis models in ../shared/data ----------------------------------------------------------


def test_radar_model_reference_point_reproduces_paper(radar_shape):
    """The vertex-mean reference gives the paper's Table 3 homogeneous COM offset."""
    assert radar_shape.meta["reference"] == "vertex-mean"
    assert radar_shape.faces.shape == (3996, 3) and radar_shape.vertices.shape == (2000, 3)
    c = radar_shape.exact_mass_properties(M_APOPHIS).com_offset
    paper = np.array([-19.899574, -0.856667, 8.565025])
    # the paper's value comes from its point cloud; the exact polyhedron centroid is 0.45 m away
    assert np.linalg.norm(c - paper) < 0.6
    ratios = radar_shape.exact_mass_properties(M_APOPHIS).normalised_ratios
    # docs/design.md §12 (data): exact polyhedron integration gives 1.297, 1.369 (paper: 1.2984, 1.3632)
    np.testing.assert_allclose(ratios[:2], [1.297, 1.369], atol=6e-4)


def test_convex_model_loads_and_scales(data_dir):
    shape = scale_to_extent(load_shape(data_dir / "apophis_1014.obj"), 450.0)
    assert shape.longest_extent == pytest.approx(450.0, rel=1e-12)
    assert shape.faces.shape == (2024, 3)
    assert shape.volume > 0 and not shape.meta["flipped_inside_out"]
    body = build_body(shape, n_points=20_000, moments="cloud")
    exact = shape.exact_mass_properties(M_APOPHIS)
    # 20 000 points: ratios within 5e-3 relative (grid error ~ h/size ~ 1e-3 level)
    np.testing.assert_allclose(body.normalised_ratios[:2], exact.normalised_ratios[:2], rtol=5e-3)
