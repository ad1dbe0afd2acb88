"""Filling a shape with mass points on a regular cubic grid, the mass-point cloud of paper Sec. 2.3.

The grid is a cubic lattice of spacing ``h`` placed symmetrically about the centre of the shape's
bounding box; every lattice node inside the shape becomes a mass point standing for its cubic cell
of volume ``h^3``. For a centred ellipsoid the cloud is therefore exactly symmetric and its centre
of mass lies at the centre to rounding. Meshes are filled by a compiled scanline (one ray per grid
column, :mod:`flybyinv.core.body.mesh_inside`).

A point cloud is a sum of point masses: it leaves out each cell's own inertia (``m h^2 / 6`` about
every axis) and its boundary cells only approximate the surface, so its inertia converges to the
exact solid's as ``h`` decreases (errors of order ``h / size``; see tests/body).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._values import frozen_array
from ..errors import DensityError
from .shapes import Shape

N_POINTS_RANGE = (10, 10_000_000)
"""Accepted range of ``n_points`` (the paper's clouds hold 10^3 to 10^6 points)."""
MIN_POINTS = 8
"""Fewest points a cloud may hold (a body needs a tensor of inertia, not a handful of points)."""
MAX_GRID_NODES = 400_000_000
"""Largest lattice (bounding-box nodes) filled, to stay within memory."""


@dataclass(frozen=True)
class PointCloud:
    """Mass-point positions filling a shape.

    Attributes
    ----------
    points : ndarray (n, 3)
        Cell centres inside the shape, in B relative to the reference point (m); read-only.
    spacing : float
        Lattice spacing ``h`` (m).
    cell_volume : float
        ``h^3`` (m^3), the volume each point stands for.
    grid_shape : tuple of int
        Lattice nodes along x, y, z over the bounding box.
    origin : ndarray (3,)
        Position of lattice node (0, 0, 0) in B (m).
    shape_name : str
    n_requested : int or None
        ``n_points`` asked for, when the spacing was derived from it.
    """

    points: np.ndarray
    spacing: float
    cell_volume: float
    grid_shape: tuple
    origin: np.ndarray
    shape_name: str
    n_requested: int | None = None

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def volume(self) -> float:
        """Volume represented by the cloud, ``n h^3`` (m^3)."""
        return self.n_points * self.cell_volume


def spacing_for(shape: Shape, n_points: int) -> float:
    """Lattice spacing putting about ``n_points`` nodes inside ``shape``: ``(V / n)^(1/3)`` (m)."""
    if isinstance(n_points, bool) or not float(n_points).is_integer():
        raise ValueError(f"`n_points` must be an integer, got {n_points!r}")
    n = int(n_points)
    lo, hi = N_POINTS_RANGE
    if not lo <= n <= hi:
        raise ValueError(f"`n_points` must lie in [{lo}, {hi:.0e}] (the paper uses 1e3 to 1e6), "
                         f"got {n}")
    return (shape.volume / n) ** (1.0 / 3.0)


def lattice_axes(shape: Shape, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Node coordinates along x, y, z (m, ascending), symmetric about the bounding-box centre.

    Along each axis ``n = floor(L / h) + 3`` nodes at ``centre + (i - (n - 1) / 2) h``: every
    lattice node within the box is included, plus one node beyond each face.
    """
    lo, hi = shape.bounds
    centre = 0.5 * (lo + hi)
    axes = []
    for k in range(3):
        n = math.floor((hi[k] - lo[k]) / spacing) + 3
        axes.append(centre[k] + (np.arange(n) - 0.5 * (n - 1)) * spacing)
    return tuple(axes)


def fill_shape(shape: Shape, *, n_points: int | None = None,
               spacing: float | None = None) -> PointCloud:
    """Fill ``shape`` with lattice points, by target count or by explicit spacing.

    Parameters
    ----------
    shape : Shape
    n_points : int, optional
        Target number of points in [10, 1e7]; the spacing ``(V / n)^(1/3)`` makes the actual count
        close (surface effects of order ``n^(-1/3)`` relative). Default 20 000 if ``spacing`` is
        not given either.
    spacing : float, optional
        Lattice spacing (m), finite and > 0. Give ``n_points`` or ``spacing``, not both.

    Returns
    -------
    PointCloud

    Raises
    ------
    ValueError
        Both or invalid ``n_points`` / ``spacing``; a lattice too large for memory.
    DensityError
        Fewer than :data:`MIN_POINTS` nodes fall inside the shape (grid too coarse).
    """
    if n_points is not None and spacing is not None:
        raise ValueError("give `n_points` or `spacing`, not both")
    if spacing is None:
        n_req = 20_000 if n_points is None else int(n_points)
        h = spacing_for(shape, n_req)
    else:
        n_req = None
        h = float(spacing)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"`spacing` must be finite and > 0 (m), got {spacing!r}")
    xs, ys, zs = lattice_axes(shape, h)
    n_nodes = xs.size * ys.size * zs.size
    if n_nodes > MAX_GRID_NODES:
        raise ValueError(f"`spacing` {h:.4g} m gives a lattice of {n_nodes:.3g} nodes over the "
                         f"bounding box of {shape.name} (limit {MAX_GRID_NODES:.0e}); choose a "
                         f"coarser spacing or fewer points")
    inside = shape.inside_grid(xs, ys, zs)
    i, j, k = np.nonzero(inside)
    if i.size < MIN_POINTS:
        raise DensityError(f"grid of spacing {h:.4g} m holds only {i.size} point(s) inside "
                           f"{shape.name} (need at least {MIN_POINTS}); use a finer resolution "
                           f"(smaller `spacing` or larger `n_points`)")
    points = np.column_stack([xs[i], ys[j], zs[k]])
    origin = np.array([xs[0], ys[0], zs[0]])
    return PointCloud(frozen_array("points", points, (-1, 3)), h, h**3,
                      (xs.size, ys.size, zs.size), frozen_array("origin", origin, (3,)),
                      shape.name, n_req)
