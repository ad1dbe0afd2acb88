"""
The real 2029 encounter, tracked from Goldstone
===============================================

The Apophis encounter of 2029-04-13 with Earth J2, the Moon and the Sun, tracked from
Goldstone: the passes, the tumbling spin's change, and a centre-of-mass inversion that uses
only the passes (the user guide's "The real 2029 encounter"). The figure shows the geocentric
distance with the tracked passes shaded.

    python examples/apophis_2029_tracking.py
"""

import tempfile

import matplotlib.pyplot as plt

from flybyinv.invert import invert_com_offset
from flybyinv.observe.merge import merge_tracks
from flybyinv.scenarios import load_scenario, simulate

scenario = load_scenario("apophis-2029-goldstone")        # J2 + Moon + Sun, Pravec 2014 tumbler
scenario = scenario.replace(body={"n_points": 2000})      # a small cloud: seconds, not minutes
with tempfile.TemporaryDirectory() as out:
    sim = simulate(scenario, out, progress=False)
body, traj = sim.body, sim.trajectory
print(f"closest approach {traj.distance.min() / 1e3:.3f} km with "
      f"{', '.join(traj.meta['perturbations']['terms'])} ({traj.meta['perturbations']['ephemeris']})")
for name, obs in sim.tracks.items():
    passes = ", ".join(f"{a:.0f}-{b:.0f} s" for a, b in obs.meta["segments"])
    print(f"track {name}: {len(obs)} samples in passes {passes}")
change = traj.spin_change((0.0, 3600.0), (traj.t[-1] - 3600.0, traj.t[-1]), body)
print(f"spin change over the pass: P_phi x{change['p_phi_ratio']:.3f}, "
      f"P_psi x{change['p_psi_ratio']:.3f}, E/E0 {change['before']['energy_ratio']:.4f} -> "
      f"{change['after']['energy_ratio']:.4f}, L pole moved {change['pole_shift_deg']:.1f} deg")
# the radar track records position and velocity, the imaging track the attitude the offset
# model r_o = r_c - R(q) c needs: merged on their shared samples (flybyinv invert A B does this)
obs = merge_tracks(list(sim.tracks.values()))
print(obs)                                    # observables, noise law, force model of the data
est = invert_com_offset(obs, bounds=body, method="joint", truth=body)  # flies the data's model
sigma = est.covariance.diagonal() ** 0.5
print(f"joint offset fit on the passes ({est.force_model}) (m): error "
      + ", ".join(f"{e:+.2f} +- {s:.2f}" for e, s in zip(est.errors, sigma))
      + f"; status: {est.status}")

fig, ax = plt.subplots(figsize=(6.4, 3.2))
ax.plot(traj.t / 3600, traj.distance / 1e3, color="k", lw=1.0)
for track in sim.tracks.values():
    for a, b in track.meta["segments"]:
        ax.axvspan(a / 3600, b / 3600, color="tab:blue", alpha=0.2)
ax.set_xlabel("time from 2029-04-13 13:30 TDB (h)")
ax.set_ylabel("geocentric distance (km)")
ax.set_title("Goldstone passes (shaded) around perigee")
fig.tight_layout()
plt.show()
