"""Two closed test meshes that are not built-ins, written as OBJ files in metres: a contact binary
with a neck (``peanut_mesh``) and a lumpy triaxial body whose centroid is off the reference point
(``potato_mesh``). The interior tests (``tests/interior/``) and the interior-truth study
(:mod:`flybyinv.studies.interior_truth`) fly the same two shapes.
"""

from __future__ import annotations

import numpy as np


def _icosphere(subdivisions: int):
    import trimesh

    return trimesh.creation.icosphere(subdivisions=subdivisions)


def peanut_mesh(path) -> str:
    """A contact-binary-like closed mesh (not a built-in): an icosphere pushed out radially with
    a waist at x = 0 (the neck), unequal lobes and a small twist; ~410 m long; OBJ in m."""
    sphere = _icosphere(subdivisions=3)
    u = np.asarray(sphere.vertices)
    r = (1.0 - 0.45 * np.exp(-(u[:, 0] / 0.3) ** 2)) * (1.0 + 0.12 * u[:, 0]) \
        * (1.0 + 0.08 * u[:, 1] * u[:, 2])
    v = u * r[:, None] * np.array([205.0, 120.0, 100.0])
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in v]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in sphere.faces]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def potato_mesh(path) -> str:
    """A lumpy triaxial body (not a built-in): an icosphere stretched to 200 x 150 x 120 m
    semi-axes with low-order bumps, so its centroid is off the reference point; OBJ in m."""
    sphere = _icosphere(subdivisions=3)
    u = np.asarray(sphere.vertices)
    r = 1.0 + 0.10 * u[:, 0] + 0.06 * u[:, 1] * u[:, 2] - 0.05 * u[:, 1] ** 2
    v = u * r[:, None] * np.array([200.0, 150.0, 120.0])
    lines = [f"v {x:.9f} {y:.9f} {z:.9f}" for x, y, z in v]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in sphere.faces]
    path.write_text("\n".join(lines) + "\n")
    return str(path)
