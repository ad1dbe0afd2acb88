"""The ``body`` stage: what the asteroid is (design.md).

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
from .mass_model import RATIO_NAMES, MassModel, inertia_from_ratios, normalised_ratios
from .mesh_check import check_mesh, signed_volume, volume_centroid
from .mesh_io import REFERENCES, UNITS, load_shape, mesh_from_arrays, read_mesh_file
from .shapes import Ellipsoid, MassProperties, MeshShape, Shape, scale_to_extent, scale_to_volume

__all__ = [
    "APOPHIS_MASS", "DENSITY_MODELS", "RATIO_NAMES", "REFERENCES", "UNITS",
    "Bilobed", "DensityModel", "Ellipsoid", "MassModel", "MassProperties", "MeshShape",
    "PointCloud", "RadialGradient", "RubblePile", "Shape", "Uniform", "UserDensity",
    "apophis_like", "build_body", "check_mesh", "density_from_name", "evaluate_density",
    "fill_shape", "inertia_from_ratios", "lattice_axes", "load_shape", "mesh_from_arrays",
    "normalised_ratios", "read_mesh_file", "scale_to_extent", "scale_to_volume",
    "signed_volume", "spacing_for", "volume_centroid",
]
