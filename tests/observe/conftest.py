"""Synthetic trajectories for the observe/ tests (no dependence on dynamics/ propagation).

The attitude is an exact kinematic solution: for constant omega in B,
``q(t) = q0 ⊗ [cos(|w| t / 2), sin(|w| t / 2) w/|w|]`` satisfies ``q_dot = 0.5 q ⊗ [0, omega]``.
The centre of mass moves on a circle of radius ``a`` at angular rate ``n`` in the X-Y plane of N.
"""

import numpy as np
import pytest

from flybyinv.dynamics.trajectory import Trajectory

SPIN_AXIS_B = np.array([0.3, -0.2, 0.93])
SPIN_AXIS_B /= np.linalg.norm(SPIN_AXIS_B)


def _qmul(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q.T
    return np.column_stack([pw * qw - px * qx - py * qy - pz * qz,
                            pw * qx + px * qw + py * qz - pz * qy,
                            pw * qy - px * qz + py * qw + pz * qx,
                            pw * qz + px * qy - py * qx + pz * qw])


def synthetic_trajectory(n=2001, dt=10.0, t0=0.0, spin=2e-3, a=4.0e7, mean_motion=7.5e-5,
                         meta=None):
    """Circular orbit + uniform spin about a tilted body axis; ``n`` samples every ``dt`` s."""
    t = t0 + dt * np.arange(n)
    r_c = a * np.column_stack([np.cos(mean_motion * t), np.sin(mean_motion * t), np.zeros(n)])
    v_c = a * mean_motion * np.column_stack([-np.sin(mean_motion * t), np.cos(mean_motion * t),
                                             np.zeros(n)])
    half = 0.5 * spin * t
    spin_q = np.column_stack([np.cos(half), np.sin(half)[:, None] * SPIN_AXIS_B])
    q0 = np.array([0.9, 0.1, -0.3, 0.2])
    q0 /= np.linalg.norm(q0)
    q = _qmul(q0, spin_q)
    q /= np.linalg.norm(q, axis=1)[:, None]
    omega = np.tile(spin * SPIN_AXIS_B, (n, 1))
    return Trajectory(t=t, r_c=r_c, v_c=v_c, q=q, omega=omega, meta=meta or {})


@pytest.fixture(scope="session")
def make_trajectory():
    return synthetic_trajectory


@pytest.fixture
def traj():
    return synthetic_trajectory()


COM = np.array([30.0, -20.0, 10.0])  # m, in B
COM.setflags(write=False)


@pytest.fixture(scope="session")
def com():
    return COM
