"""Kernels of the ``body`` stage: inside tests of closed triangle meshes (scanline ray casting).

Plain float64/int64 arrays in, plain arrays out; :mod:`flybyinv.body` wraps them.
"""

from .mesh_inside import build_yz_bins, grid_inside_mesh, points_inside_mesh, triangle_array

__all__ = ["build_yz_bins", "grid_inside_mesh", "points_inside_mesh", "triangle_array"]
