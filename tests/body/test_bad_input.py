"""Bad shapes, files, densities and resolutions: each a clear error naming the cause."""

from __future__ import annotations

import numpy as np
import pytest
from body_testing import CUBE_FACES, CUBE_VERTICES, write_obj

from flybyinv.body import Ellipsoid, RadialGradient, UserDensity, build_body, fill_shape, load_shape
from flybyinv.errors import DensityError, ShapeError


def test_open_mesh(tmp_path):
    path = write_obj(tmp_path / "apophis.obj", CUBE_VERTICES, CUBE_FACES[1:])  # one face deleted
    with pytest.raises(ShapeError, match=r"apophis\.obj: mesh is not closed \(3 boundary edges\)"):
        load_shape(path)


def test_inconsistently_oriented_mesh(tmp_path):
    faces = CUBE_FACES.copy()
    faces[5] = faces[5, ::-1]  # flip one face
    path = write_obj(tmp_path / "flipped.obj", CUBE_VERTICES, faces)
    with pytest.raises(ShapeError, match=r"flipped\.obj: mesh is not consistently oriented "
                                         r"\(3 edges"):
        load_shape(path)


def test_non_manifold_mesh(tmp_path):
    # a face added twice more (once reversed): its edges are shared by four faces
    faces = np.vstack([CUBE_FACES, CUBE_FACES[:1, ::-1], CUBE_FACES[:1]])
    path = write_obj(tmp_path / "fin.obj", CUBE_VERTICES, faces)
    with pytest.raises(ShapeError, match=r"fin\.obj: mesh is not manifold"):
        load_shape(path)


def test_zero_volume_mesh(tmp_path):
    # a tetrahedron squashed flat: closed and consistently oriented, but encloses nothing
    v = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 0]])
    f = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]])
    path = write_obj(tmp_path / "flat.obj", v, f)
    with pytest.raises(ShapeError, match=r"flat\.obj: mesh encloses zero volume"):
        load_shape(path)


def test_degenerate_face(tmp_path):
    faces = CUBE_FACES.copy()
    faces[0] = [0, 0, 3]
    with pytest.raises(ShapeError, match=r"deg\.obj: mesh has 1 degenerate faces"):
        load_shape(write_obj(tmp_path / "deg.obj", CUBE_VERTICES, faces))


@pytest.mark.parametrize("content, message", [
    (b"", r"empty\.obj: file is empty"),
    (b"\x89PNG\r\n\x1a\n\x00\x00\xff\xfe", r"empty\.obj: cannot be read as a text shape file"),
    (b"hello world\n", r"empty\.obj: unrecognised shape format"),
    (b"v 0 0 0\nv 1 0 0\n", r"empty\.obj: no faces found"),
    (b"v 0 0 0\nv 1 0 x\nf 1 2 3\n", r"empty\.obj, line 2: cannot read"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", r"empty\.obj, line 4: face indices must be one"),
    (b"4 4\n0 0 0\n1 0 0\n", r"empty\.obj: header announces 4 vertices and 4 facets"),
])
def test_unreadable_files(tmp_path, content, message):
    path = tmp_path / "empty.obj"
    path.write_bytes(content)
    with pytest.raises(ShapeError, match=message):
        load_shape(path)


def test_missing_file_and_bad_binary(tmp_path):
    with pytest.raises(ShapeError, match=r"nothere\.obj: no such file"):
        load_shape(tmp_path / "nothere.obj")
    bad = tmp_path / "broken.ply"
    bad.write_bytes(b"not a ply file at all")
    with pytest.raises(ShapeError, match=r"broken\.ply: "):
        load_shape(bad)


def test_out_of_range_indices(tmp_path):
    path = tmp_path / "idx.txt"
    path.write_text("4 4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 2 3\n1 2 4\n1 3 4\n2 3 9\n")
    with pytest.raises(ShapeError, match=r"idx\.txt: face indices out of range"):
        load_shape(path)


ELLIPSOID = Ellipsoid(120.0, 250.0, 170.0)


def test_negative_density():
    # density = x: negative on half the body
    with pytest.raises(DensityError, match=r"density model 'slope' gave \d+ negative and 0 "
                                           r"non-finite"):
        build_body(ELLIPSOID, UserDensity(lambda p: p[:, 0], label="slope"), n_points=1000)
    with pytest.raises(DensityError, match=r"density model 'radial' gave \d+ negative"):
        build_body(ELLIPSOID, RadialGradient(surface_ratio=-0.5), n_points=1000)


def test_nan_and_zero_density():
    def nan_core(p):
        rho = np.ones(len(p))
        rho[np.linalg.norm(p, axis=1) < 50.0] = np.nan
        return rho
    with pytest.raises(DensityError, match=r"gave 0 negative and \d+ non-finite"):
        build_body(ELLIPSOID, UserDensity(nan_core), n_points=1000)
    with pytest.raises(DensityError, match=r"'user' is zero at all \d+ points"):
        build_body(ELLIPSOID, UserDensity(lambda p: np.zeros(len(p))), n_points=1000)
    with pytest.raises(DensityError, match=r"returned shape \(3,\)"):
        build_body(ELLIPSOID, UserDensity(lambda p: np.ones(3)), n_points=1000)


def test_grid_too_coarse():
    with pytest.raises(DensityError, match=r"holds only \d point\(s\) inside .* finer "
                                           r"resolution"):
        fill_shape(ELLIPSOID, spacing=400.0)


@pytest.mark.parametrize("n", [5, 20_000_000, 2.5])
def test_n_points_out_of_range(n):
    with pytest.raises(ValueError, match="`n_points` must"):
        fill_shape(ELLIPSOID, n_points=n)


def test_bad_spacing_and_both_given():
    with pytest.raises(ValueError, match="`spacing` must be finite and > 0"):
        fill_shape(ELLIPSOID, spacing=-1.0)
    with pytest.raises(ValueError, match="not both"):
        fill_shape(ELLIPSOID, n_points=1000, spacing=10.0)
    with pytest.raises(ValueError, match="lattice of .* nodes"):
        fill_shape(ELLIPSOID, spacing=0.05)


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), float("inf"), [1.0, 2.0]])
def test_bad_total_mass(mass):
    with pytest.raises(ValueError, match="`total_mass` must be finite and > 0"):
        build_body(ELLIPSOID, total_mass=mass)
