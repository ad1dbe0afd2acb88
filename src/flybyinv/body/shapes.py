"""Shapes that hold an asteroid: a triaxial ellipsoid and a closed triangle mesh.

Every shape lives in the body frame B (docs/design.md §5): the shape's own axes with origin at its
*reference point* (the point an observer tracks, the paper's "geometric centre"). Lengths in m.

The common interface (:class:`Shape`): ``contains(points)``, ``bounds``, ``volume`` (exact),
``longest_extent``, ``mesh`` (a ``trimesh.Trimesh`` for figures), ``name``, ``meta``,
``scaled(factor)``, ``exact_mass_properties(total_mass)`` (uniform density) and
``inside_grid(xs, ys, zs)`` used by :func:`flybyinv.body.cloud.fill_shape`.
"""

from __future__ import annotations

import math

import numpy as np

from .._values import frozen_array
from ..core.body import build_yz_bins, grid_inside_mesh, points_inside_mesh, triangle_array
from ..errors import ShapeError
from .mass_model import MassProperties
from .mesh_check import check_mesh, signed_volume


def _positive(name: str, value) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"`{name}` must be finite and > 0, got {value!r}")
    return v


class Shape:
    """Base class of the shapes that hold a body (units m, frame B, origin = reference point)."""

    name: str = "shape"

    def __init__(self, name: str, meta: dict | None = None):
        self.name = str(name)
        self.meta = dict(meta or {})

    # -- to be provided by subclasses -----------------------------------------------------------
    def contains(self, points) -> np.ndarray:
        """Whether each point (n, 3) in B (m) lies inside the shape; bool (n,)."""
        raise NotImplementedError

    @property
    def bounds(self) -> np.ndarray:
        """Axis-aligned bounding box in B, ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]`` (m)."""
        raise NotImplementedError

    @property
    def volume(self) -> float:
        """Exact enclosed volume (m^3)."""
        raise NotImplementedError

    @property
    def longest_extent(self) -> float:
        """Largest distance between two points of the shape (its diameter), m."""
        raise NotImplementedError

    @property
    def mesh(self):
        """A ``trimesh.Trimesh`` of the surface in B (m), for figures."""
        raise NotImplementedError

    def scaled(self, factor: float) -> Shape:
        """The shape scaled by ``factor`` about its reference point."""
        raise NotImplementedError

    def exact_mass_properties(self, total_mass: float) -> MassProperties:
        """Exact uniform-density mass properties (the reference a point cloud converges to)."""
        raise NotImplementedError

    # -- shared ---------------------------------------------------------------------------------
    @property
    def extents(self) -> np.ndarray:
        """Bounding-box edge lengths along the B axes (m)."""
        b = self.bounds
        return b[1] - b[0]

    @property
    def bbox_centre(self) -> np.ndarray:
        """Centre of the bounding box in B (m)."""
        b = self.bounds
        return 0.5 * (b[0] + b[1])

    @property
    def equivalent_diameter(self) -> float:
        """Diameter of the sphere of the same volume, ``(6 V / pi)^(1/3)`` (m)."""
        return (6.0 * self.volume / math.pi) ** (1.0 / 3.0)

    def inside_grid(self, xs, ys, zs) -> np.ndarray:
        """Inside test of every node of the grid ``xs x ys x zs``; bool (nx, ny, nz).

        The default evaluates :meth:`contains` slab by slab; meshes override it with a scanline.
        """
        xs, ys, zs = (np.asarray(a, np.float64) for a in (xs, ys, zs))
        out = np.empty((xs.size, ys.size, zs.size), dtype=bool)
        yy, zz = np.meshgrid(ys, zs, indexing="ij")
        slab = np.column_stack([np.zeros(yy.size), yy.ravel(), zz.ravel()])
        for i, x in enumerate(xs):
            slab[:, 0] = x
            out[i] = self.contains(slab).reshape(yy.shape)
        return out

    def __repr__(self) -> str:
        e = self.extents
        return (f"{type(self).__name__}({self.name!r}, extents={e[0]:.1f} x {e[1]:.1f} x "
                f"{e[2]:.1f} m, volume={self.volume:.4g} m^3)")


class Ellipsoid(Shape):
    """Triaxial ellipsoid ``(x/a)^2 + (y/b)^2 + (z/c)^2 <= 1`` centred on the reference point.

    Parameters
    ----------
    a, b, c : float
        Semi-axes along B x, y, z (m), finite and > 0. (The paper's Sec. 3.1 test body is
        ``Ellipsoid(120, 250, 170)``, Table 2.)
    name : str, optional
    """

    def __init__(self, a: float, b: float, c: float, name: str | None = None):
        self.semi_axes = frozen_array("semi_axes", [_positive("a", a), _positive("b", b),
                                                    _positive("c", c)], (3,))
        a, b, c = self.semi_axes
        super().__init__(name or f"ellipsoid({a:g}x{b:g}x{c:g} m)",
                         {"kind": "ellipsoid", "semi_axes_m": self.semi_axes.tolist()})
        self._mesh = None

    def contains(self, points) -> np.ndarray:
        p = np.asarray(points, np.float64).reshape(-1, 3)
        return np.sum((p / self.semi_axes) ** 2, axis=1) <= 1.0

    @property
    def bounds(self) -> np.ndarray:
        return np.array([-self.semi_axes, self.semi_axes])

    @property
    def volume(self) -> float:
        a, b, c = self.semi_axes
        return 4.0 / 3.0 * math.pi * a * b * c

    @property
    def longest_extent(self) -> float:
        return 2.0 * float(self.semi_axes.max())

    @property
    def mesh(self):
        if self._mesh is None:
            import trimesh
            sphere = trimesh.creation.icosphere(subdivisions=4)
            self._mesh = trimesh.Trimesh(sphere.vertices * self.semi_axes, sphere.faces,
                                         process=False)
        return self._mesh

    def scaled(self, factor: float) -> Ellipsoid:
        f = _positive("factor", factor)
        return Ellipsoid(*(f * self.semi_axes))

    def exact_inertia(self, total_mass: float) -> np.ndarray:
        """Closed-form inertia tensor of the uniform ellipsoid, ``diag(M(b^2+c^2)/5, ...)``."""
        M = _positive("total_mass", total_mass)
        a2, b2, c2 = self.semi_axes ** 2
        return np.diag([M * (b2 + c2) / 5.0, M * (a2 + c2) / 5.0, M * (a2 + b2) / 5.0])

    def exact_mass_properties(self, total_mass: float) -> MassProperties:
        """Closed form, including the degree-3 (zero) and degree-4 inertia integrals."""
        from .polyhedron import ellipsoid_integrals

        M = _positive("total_mass", total_mass)
        T = ellipsoid_integrals(self.semi_axes, M)
        return MassProperties(M, self.volume, frozen_array("com_offset", np.zeros(3), (3,)),
                              frozen_array("inertia_tensor", self.exact_inertia(M), (3, 3)),
                              frozen_array("inertia_integrals", T, (T.size,)), "closed form",
                              {"density_kg_m3": M / self.volume})


class MeshShape(Shape):
    """A body bounded by a closed, consistently oriented triangle mesh.

    Parameters
    ----------
    vertices : array_like (n, 3)
        Vertex positions in B relative to the reference point (m).
    faces : array_like (m, 3)
        Zero-based vertex indices. Validated by :func:`flybyinv.body.mesh_check.check_mesh`;
        a consistently inside-out mesh is reversed and ``meta["flipped_inside_out"]`` set.
    name : str
    source : str, optional
        File the mesh came from (used in error messages); defaults to ``name``.
    meta : dict, optional
        Provenance (units, reference point, repairs), see :func:`flybyinv.body.load_shape`.

    Raises
    ------
    ShapeError
        The mesh is open, non-manifold, inconsistently oriented, encloses no volume or passes
        through itself.
    """

    def __init__(self, vertices, faces, name: str = "mesh", source: str | None = None,
                 meta: dict | None = None, *, _intersections_checked: bool = False):
        source = str(source or name)
        v, f, flipped = check_mesh(vertices, faces, source,
                                   intersections=not _intersections_checked)
        meta = dict(meta or {})
        meta.setdefault("kind", "mesh")
        meta["source"] = source
        meta["n_vertices"], meta["n_faces"] = int(v.shape[0]), int(f.shape[0])
        meta["flipped_inside_out"] = bool(flipped or meta.get("flipped_inside_out", False))
        super().__init__(name, meta)
        self.source = source
        self.vertices = frozen_array("vertices", v, (-1, 3))
        f.setflags(write=False)
        self.faces = f
        self._volume = signed_volume(v, f)
        self._bounds = np.array([v.min(axis=0), v.max(axis=0)])
        self._longest = _diameter(v)
        self._triangles = None
        self._bins = None
        self._mesh = None

    # -- geometry -------------------------------------------------------------------------------
    @property
    def bounds(self) -> np.ndarray:
        return self._bounds.copy()

    @property
    def volume(self) -> float:
        return self._volume

    @property
    def longest_extent(self) -> float:
        return self._longest

    @property
    def triangles(self) -> np.ndarray:
        """Corner coordinates of every face (m, 3, 3), m, B."""
        if self._triangles is None:
            self._triangles = triangle_array(self.vertices, self.faces)
        return self._triangles

    @property
    def mesh(self):
        if self._mesh is None:
            import trimesh
            self._mesh = trimesh.Trimesh(np.array(self.vertices), np.array(self.faces),
                                         process=False)
        return self._mesh

    def _yz_bins(self):
        if self._bins is None:
            nf = self.faces.shape[0]
            ly, lz = np.maximum(self.extents[1:], 1e-300)
            nby = int(np.clip(round(math.sqrt(nf * ly / lz)), 1, 4096))
            nbz = int(np.clip(round(nf / nby), 1, 4096))
            self._bins = (*build_yz_bins(self.triangles, nby, nbz), nby, nbz)
        return self._bins

    def contains(self, points) -> np.ndarray:
        """Ray-casting inside test (winding number along +x, see :mod:`flybyinv.core.body`)."""
        p = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 3))
        inside, _ = points_inside_mesh(self.triangles, *self._yz_bins(), p)
        return inside

    def inside_grid(self, xs, ys, zs) -> np.ndarray:
        """Scanline fill of the grid ``xs x ys x zs`` (each ascending); bool (nx, ny, nz)."""
        xs, ys, zs = (np.ascontiguousarray(a, dtype=np.float64) for a in (xs, ys, zs))
        inside, status = grid_inside_mesh(self.triangles, *self._yz_bins(), xs, ys, zs)
        n_failed = int(np.count_nonzero(status == 2))
        if n_failed:  # pragma: no cover - needs a ray within round-off of a vertex, 4 times over
            raise ShapeError(f"{self.source}: inside test inconsistent on {n_failed} grid rays")
        return inside

    # -- derived shapes and references -------------------------------------------------------
    def scaled(self, factor: float) -> MeshShape:
        f = _positive("factor", factor)
        meta = dict(self.meta)
        meta["scale"] = float(meta.get("scale", 1.0)) * f
        if "reference_in_file_m" in meta:
            meta["reference_in_file_m"] = (np.asarray(meta["reference_in_file_m"]) * f).tolist()
        # a uniform scaling keeps a checked mesh free of self-intersections
        return MeshShape(self.vertices * f, self.faces, self.name, self.source, meta,
                         _intersections_checked=True)

    def exact_mass_properties(self, total_mass: float) -> MassProperties:
        """Exact uniform-density properties by polyhedron integration, moments to degree 4
        (:func:`flybyinv.body.polyhedron_mass_properties`); cached per mass."""
        from .polyhedron import polyhedron_mass_properties

        M = _positive("total_mass", total_mass)
        cache = self.__dict__.setdefault("_exact_cache", {})
        if M not in cache:
            cache[M] = polyhedron_mass_properties(self.vertices, self.faces, total_mass=M)
        return cache[M]


def _diameter(vertices: np.ndarray) -> float:
    """Largest vertex-to-vertex distance (over the convex hull's vertices)."""
    from scipy.spatial import ConvexHull, QhullError
    from scipy.spatial.distance import pdist
    try:
        hull_pts = vertices[ConvexHull(vertices).vertices]
    except QhullError:  # degenerate hull: fall back to all vertices
        hull_pts = vertices
    if hull_pts.shape[0] > 4000:  # bound memory of pdist (n^2 / 2 doubles); then approximate
        hull_pts = hull_pts[:: math.ceil(hull_pts.shape[0] / 4000)]
    return float(pdist(hull_pts).max())


def scale_to_extent(shape: Shape, metres: float) -> Shape:
    """``shape`` scaled about its reference point so that ``longest_extent == metres``."""
    return shape.scaled(_positive("metres", metres) / shape.longest_extent)


def scale_to_volume(shape: Shape, m3: float) -> Shape:
    """``shape`` scaled about its reference point so that ``volume == m3`` (m^3)."""
    return shape.scaled((_positive("m3", m3) / shape.volume) ** (1.0 / 3.0))
