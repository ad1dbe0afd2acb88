"""The ``body`` stage: what the asteroid is (docs/design.md §5).

A shape (triaxial :class:`Ellipsoid`, a closed triangle mesh read by :func:`load_shape`, or the
built-in :func:`apophis_like`), a density model (:class:`Uniform`, :class:`RadialGradient`,
:class:`Bilobed`, :class:`RubblePile`, :class:`UserDensity`), the mass-point cloud that fills the
shape (:func:`fill_shape`) and the resulting :class:`MassModel` (:func:`build_body`).

Frame B: the shape's own axes, origin at its reference point; SI units (m, kg).
"""

from .build import APOPHIS_MASS, build_body
from .builtin import apophis_like
from .cloud import PointCloud, fill_shape, lattice_axes, spacing_for
from .density import (
    DENSITY_MODELS,
    Bilobed,
    DensityModel,
    RadialGradient,
    RubblePile,
    Uniform,
    UserDensity,
    density_from_name,
    evaluate_density,
)
from .from_inertia import body_from_inertia, rotate_integrals
from .mass_model import (
    RATIO_NAMES,
    MassModel,
    MassProperties,
    inertia_from_ratios,
    normalised_ratios,
)
from .mesh_check import check_mesh, signed_volume, volume_centroid
from .mesh_io import REFERENCES, UNITS, load_shape, mesh_from_arrays, read_mesh_file
from .polyhedron import mesh_moments, polyhedron_mass_properties, shift_moments
from .shapes import Ellipsoid, MeshShape, Shape, scale_to_extent, scale_to_volume

__all__ = [
    "APOPHIS_MASS", "DENSITY_MODELS", "RATIO_NAMES", "REFERENCES", "UNITS",
    "Bilobed", "DensityModel", "Ellipsoid", "MassModel", "MassProperties", "MeshShape",
    "PointCloud", "RadialGradient", "RubblePile", "Shape", "Uniform", "UserDensity",
    "apophis_like", "body_from_inertia", "build_body", "check_mesh", "density_from_name",
    "evaluate_density",
    "fill_shape", "inertia_from_ratios", "lattice_axes", "load_shape", "mesh_from_arrays",
    "mesh_moments", "normalised_ratios", "polyhedron_mass_properties",
    "read_mesh_file", "rotate_integrals", "scale_to_extent", "scale_to_volume",
    "shift_moments", "signed_volume", "spacing_for", "volume_centroid",
]
