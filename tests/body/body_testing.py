"""Helpers of the body-stage tests: paths of ../shared/data and tiny meshes (not a test module)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
RADAR = DATA / "apophis_radar_v233s7.obj"
CONVEX = DATA / "apophis_1014.obj"
M_APOPHIS = 4.6e10  # kg, paper Table 2

# unit cube [-1, 1]^3 with outward-oriented triangles (12 faces)
CUBE_VERTICES = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0)
                          for z in (-1.0, 1.0)])
CUBE_FACES = np.array([
    [0, 1, 3], [0, 3, 2],  # x = -1
    [4, 6, 7], [4, 7, 5],  # x = +1
    [0, 4, 5], [0, 5, 1],  # y = -1
    [2, 3, 7], [2, 7, 6],  # y = +1
    [0, 2, 6], [0, 6, 4],  # z = -1
    [1, 5, 7], [1, 7, 3],  # z = +1
])


def write_obj(path: Path, vertices, faces) -> Path:
    """Write a vertex/facet OBJ (one-based indices)."""
    lines = ["# test mesh"] + [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path
