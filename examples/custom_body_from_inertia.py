"""
A body from inertia numbers
===========================

A body given only by numbers — principal moments from a paper and a centre-of-mass offset, no
shape model — with its ratios, the equivalent uniform ellipsoid, and a tensor that is no body
being refused. The figure draws the equivalent ellipsoid's outline in the three body planes.

Run:  python examples/custom_body_from_inertia.py
"""

import matplotlib.pyplot as plt
import numpy as np

from flybyinv.body import body_from_inertia

C = 4.6e10 * 1.2e4                                   # largest principal moment (kg m^2)
body = body_from_inertia(principal_moments=[0.61 * C, 0.965 * C, C], total_mass=4.6e10,
                         com_offset=[2.0, -1.0, 0.5])  # reference point -> COM in B (m)

A, B, Cm = body.principal_moments
print(f"A/C = {A / Cm:.6f}, B/C = {B / Cm:.6f}  (moments from: {body.moments_source})")
print("ratios Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx, Iyz/Ixx:", np.round(body.normalised_ratios, 6))
print("equivalent uniform ellipsoid semi-axes (m):",
      np.round(body.meta["equivalent_ellipsoid_m"], 2))
print("degree-3/4 moments from:", body.meta["degree_3_4_moments"])

# A full tensor in B works the same way; a tensor that is no body is refused:
try:
    body_from_inertia(principal_moments=[0.3 * C, 0.6 * C, C])
except ValueError as err:                              # InertiaError is a ValueError
    print("refused:", str(err).split(" (")[0])

a, b, c = body.meta["equivalent_ellipsoid_m"]
u = np.linspace(0.0, 2 * np.pi, 200)
fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.2))
for ax, (h, v), (nh, nv) in zip(axes, ((a, b), (a, c), (b, c)), (("x", "y"), ("x", "z"), ("y", "z")),
                                strict=True):
    ax.plot(h * np.cos(u), v * np.sin(u))
    ax.set_aspect("equal")
    ax.set_xlabel(f"{nh}_B (m)")
    ax.set_ylabel(f"{nv}_B (m)")
fig.suptitle("Equivalent uniform ellipsoid of the given moments")
fig.tight_layout()
plt.show()
