"""
A short noise-free flyby from orbital elements
==============================================

A flyby hyperbola from its elements (perigee radius ``q`` and eccentricity ``e``) in three frames,
then flown for 20 hours through perigee with a body given only by its principal moments. The
figure shows the geocentric distance and the small change of the spin rate that the tidal torque
makes at perigee.

Run:  python examples/orbit_from_elements.py
"""

import math

import matplotlib.pyplot as plt
import numpy as np

from flybyinv.body import body_from_inertia
from flybyinv.dynamics import (
    EARTH_RADIUS,
    InitialState,
    attitude_from_euler,
    hyperbola_state,
    orbit_elements,
    propagate,
    spin_vector,
    time_from_perigee,
)

q, e = 38_011.5e3, 4.2539                  # perigee radius (m), eccentricity (> 1)
start = 100 * EARTH_RADIUS                 # start distance (m)
print(f"start {start / 1e3:.0f} km: {time_from_perigee(q, e, start) / 3600:.2f} h to perigee")

for frame, angles in (("start", {}), ("perigee", {}),
                      ("eme2000", {"inclination": math.radians(40.0), "raan": math.radians(204.4),
                                   "arg_perigee": math.radians(-143.0)})):
    r, v = hyperbola_state(q, e, distance=start, frame=frame, **angles)
    print(f"{frame:8s} r = {np.round(r / 1e3, 1)} km   v = {np.round(v, 2)} m/s")

# fly it: 10 h before perigee to 10 h after, spin 30.6 h at 140 deg to the orbit normal
C = 4.6e10 * 1.2e4
body = body_from_inertia(principal_moments=[0.61 * C, 0.965 * C, C])
r0, v0 = hyperbola_state(q, e, time_to_perigee=36_000.0)
q0 = attitude_from_euler("ZXZ", [0.0, 140.0, 0.0], degrees=True)
traj = propagate(body, InitialState(r0, v0, q0, spin_vector(30.6 * 3600)), 72_000.0,
                 output_step=60.0)
k = int(np.argmin(np.linalg.norm(traj.r_c, axis=1)))
print(f"closest sample: t = {traj.t[k]:.0f} s, |r| = {np.linalg.norm(traj.r_c[k]) / 1e3:.1f} km")
el = orbit_elements(traj.r_c[-1], traj.v_c[-1])
print(f"after the flyby: q = {el['q'] / 1e3:.3f} km, e = {el['e']:.6f}")
dw = np.linalg.norm(traj.omega[-1]) / np.linalg.norm(traj.omega[0]) - 1
print(f"relative change of the spin rate across perigee: {dw:+.3e}")

fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(6.4, 4.8))
hours = (traj.t - traj.t[k]) / 3600
ax1.plot(hours, np.linalg.norm(traj.r_c, axis=1) / 1e3)
ax1.set_ylabel("distance (km)")
ax2.plot(hours, np.linalg.norm(traj.omega, axis=1) / np.linalg.norm(traj.omega[0]) - 1)
ax2.set_ylabel("|omega| / |omega_0| - 1")
ax2.set_xlabel("time from the closest sample (h)")
ax2.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3), useOffset=False)
fig.suptitle("A flyby at q = 38 011.5 km, e = 4.2539")
fig.tight_layout()
plt.show()
