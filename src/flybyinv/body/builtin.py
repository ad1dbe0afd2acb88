"""A built-in Apophis-like bilobed shape, so the program runs without any shape-model file.

Two overlapping ellipsoidal lobes of unequal size -- the larger one on -x, the smaller one on +x,
rolled by 15 deg about its long axis, offset by a few metres in y and z and turned by 5-6 deg --
stand in for the contact-binary-like shape of (99942) Apophis: 450 m x 370 m x 330 m, with
uniform-density ratios Iyy/Ixx = 1.37, Izz/Ixx = 1.48 and off-diagonal ratios of about 1e-2, so its
principal axes are not the B axes.

Why not "450 m x 170 m" (the size quoted in the paper's Sec. 2.1)? Because the paper's own
Table 3 (Iyy/Ixx = 1.298, Izz/Ixx = 1.363) and the radar model it used (Brozovic et al. 2018,
v233s7: 410 m x 349 m x 318 m, exact uniform ratios 1.297 and 1.369) describe a far less elongated
body; a 450 m x 170 m body has Iyy/Ixx ~ 6, which would make the built-in cases dynamically unlike
Apophis. We keep the 450 m long axis and take the other proportions from the radar model.

The surface is a closed triangle mesh: the vertices of an icosphere are projected radially onto
the boundary of the union of the lobes from a point inside both. The union of two convex sets that
share an interior point is star-shaped about that point, so the projection is one-to-one and keeps
the icosphere's closed, outward-oriented connectivity. The result is fully deterministic and goes
through the same validation and :class:`MeshShape` code as a file.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .mesh_io import mesh_from_arrays
from .shapes import MeshShape, scale_to_extent


def _rotation(z_deg: float, y_deg: float, x_deg: float) -> np.ndarray:
    """R = Rz Ry Rx, taking lobe-axis components to B components."""
    cz, sz = math.cos(math.radians(z_deg)), math.sin(math.radians(z_deg))
    cy, sy = math.cos(math.radians(y_deg)), math.sin(math.radians(y_deg))
    cx, sx = math.cos(math.radians(x_deg)), math.sin(math.radians(x_deg))
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ ry @ rx


# (centre (m), semi-axes (m), rotation (deg about z, y, x)) of the two lobes before scaling.
LOBES = (
    (np.array([-45.0, 0.0, 0.0]), np.array([175.0, 185.0, 165.0]), (0.0, 0.0, 0.0)),
    (np.array([95.0, 4.0, -3.0]), np.array([135.0, 150.0, 132.0]), (6.0, 5.0, 15.0)),
)
STAR_CENTRE = np.array([25.0, 0.0, 0.0])
"""Point inside both lobes from which the icosphere is projected (m)."""


def _exit_distance(p, u, centre, axes, rot):
    """Distance t >= 0 along unit rays ``p + t u`` (u: (n, 3)) to an ellipsoid's surface."""
    pl = (rot.T @ (p - centre)) / axes
    ul = (u @ rot) / axes  # rows: R^T u_i, divided by the semi-axes
    a = np.einsum("ij,ij->i", ul, ul)
    b = 2.0 * ul @ pl
    c = pl @ pl - 1.0
    return (-b + np.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)


@functools.lru_cache(maxsize=8)
def apophis_like(longest_extent: float = 450.0, subdivisions: int = 4) -> MeshShape:
    """The built-in Apophis-like bilobed shape (a :class:`MeshShape`, m, B).

    Parameters
    ----------
    longest_extent : float
        Target diameter of the shape (m); the default gives about 450 m x 170 m x 150 m.
    subdivisions : int
        Icosphere subdivision level: 4 gives 2562 vertices and 5120 faces.

    Returns
    -------
    MeshShape
        Reference point (origin of B) at the bounding-box centre; B axes are the lobes' common
        frame (long axis x, the larger lobe on -x). Shapes are immutable, so the result is cached.
    """
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=int(subdivisions))
    u = np.asarray(sphere.vertices, dtype=np.float64)
    u /= np.linalg.norm(u, axis=1)[:, None]
    t = np.max([_exit_distance(STAR_CENTRE, u, c, ax, _rotation(*deg)) for c, ax, deg in LOBES],
               axis=0)
    verts = STAR_CENTRE + t[:, None] * u
    shape = mesh_from_arrays(verts, np.asarray(sphere.faces), units="m", reference="bbox-centre",
                             name="apophis-like", source="built-in apophis-like shape",
                             meta={"kind": "built-in", "lobes": [
                                 {"centre_m": c.tolist(), "semi_axes_m": ax.tolist(),
                                  "rotation_zyx_deg": list(deg)} for c, ax, deg in LOBES],
                                 "subdivisions": int(subdivisions)})
    return scale_to_extent(shape, float(longest_extent))
