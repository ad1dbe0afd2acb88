"""
A small inversion of an observation file
========================================

Invert a user's observation file (ECSV): inertia ratios with the closed-form ``linear``
estimator, then the centre-of-mass offset with the ``joint`` fit. The figure shows each
estimate's error in units of its own formal sigma (when the truth is known): an honest sigma
puts them within a few units of zero.

Run:  python examples/invert_my_ecsv.py [observations.ecsv]

Without an argument it first writes a file of its own (a noisy flyby of a body from inertia),
so the script runs as is; with one it inverts yours. The file format is the one
``flybyinv simulate`` writes (see ``flybyinv.observe.write_observations``).
"""

import sys
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from flybyinv.body import body_from_inertia
from flybyinv.dynamics import (
    InitialState,
    attitude_from_euler,
    hyperbola_state,
    propagate,
    spin_vector,
)
from flybyinv.invert import invert_com_offset, invert_inertia
from flybyinv.observe import NoiseModel, observe, read_observations, write_observations

truth = None
if len(sys.argv) > 1:
    path = Path(sys.argv[1])
else:                                                  # make a file to invert
    C = 4.6e10 * 1.2e4
    truth = body_from_inertia(principal_moments=[0.61 * C, 0.965 * C, C],
                              com_offset=[12.0, -3.0, 5.0])
    r0, v0 = hyperbola_state(3.80115e7, 4.2539, time_to_perigee=3_000.0)
    q0 = attitude_from_euler("ZXZ", [10.0, 140.0, 0.0], degrees=True)
    traj = propagate(truth, InitialState(r0, v0, q0, spin_vector(30.6 * 3600)), 6_000.0)
    obs = observe(traj, truth.com_offset, cadence=5.0, noise=NoiseModel.paper_baseline(), rng=7)
    path = Path(tempfile.mkdtemp()) / "observations.ecsv"
    write_observations(obs, path)
    print(f"wrote {path}")

obs = read_observations(path)
inertia = invert_inertia(obs, method="linear")
print("ratios Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx, Iyz/Ixx:", np.round(inertia.x, 5))
print(f"inertia status {inertia.status}: {inertia.message}")  # < 1: do not trust the numbers
if inertia.covariance is not None:
    print("1-sigma:", np.array2string(np.sqrt(np.diag(inertia.covariance)), precision=2))
box = np.array([[-200.0, 200.0]] * 3)                  # offset search box in B (m)
offset = invert_com_offset(obs, bounds=box, inertia=inertia, method="joint")
print("centre-of-mass offset (m):", np.round(offset.x, 3), "status:", offset.status)
if offset.covariance is not None:
    print("1-sigma (m):", np.array2string(np.sqrt(np.diag(offset.covariance)), precision=3))
if truth is not None:
    print("truth ratios:", np.round(truth.normalised_ratios, 5), " offset:", truth.com_offset)

if truth is not None and inertia.covariance is not None and offset.covariance is not None:
    z_ratios = (inertia.x - truth.normalised_ratios) / np.sqrt(np.diag(inertia.covariance))
    z_offset = (offset.x - truth.com_offset) / np.sqrt(np.diag(offset.covariance))
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    names = [*inertia.names, *offset.names]
    ax.bar(names, np.r_[z_ratios, z_offset], color=["tab:blue"] * 5 + ["tab:orange"] * 3)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_ylabel("(estimate - truth) / sigma")
    ax.set_title("Errors in units of the formal sigma")
    fig.tight_layout()
    plt.show()
