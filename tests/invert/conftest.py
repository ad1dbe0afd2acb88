"""Shared data for the inversion tests.

Two independent sources of noise-free observations of the same kind of body (uniform ellipsoid
with semi-axes (120, 250, 170) m, M = 4.6e10 kg, principal frame tilted by ~0.07 rad so the
products of inertia are non-zero, centre of mass 20 m from the reference point, perigee 3.8e7 m):

* ``scipy_*``: ``_synthetic.simulate`` — Kepler orbit + Euler/MacCullagh attitude with
  ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-13), closed-form ellipsoid inertia;
* ``flyby_*``: the package pipeline — ``body.build_body`` point cloud, ``dynamics.propagate``
  (coupled orbit/attitude, degree-4 mass-moment gravity, DOP853 rtol 1e-13),
  ``observe.observe``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

import _synthetic as S


@pytest.fixture(scope="session")
def scipy_perigee():
    """8000 s at 5 s centred on perigee (1601 samples), scipy fixture."""
    return S.simulate(np.arange(0.0, 8000.0 + 1.0, 5.0), t_before=4000.0)


@pytest.fixture(scope="session")
def scipy_far():
    """40000 s at 40 s (1001 samples) from 6.2e8 m to 3.8e8 m inbound, scipy fixture."""
    return S.simulate(np.arange(0.0, 40000.0 + 1.0, 40.0), t_before=100300.0)


@pytest.fixture(scope="session")
def flyby_body():
    """Tilted uniform ellipsoid, 5000 mass points, centre of mass at ``S.COM`` in B."""
    from scipy.spatial.transform import Rotation

    from flybyinv.body import Ellipsoid, MassModel, build_body
    base = build_body(Ellipsoid(*S.SEMI_AXES), n_points=5000, total_mass=S.MASS)
    P = Rotation.from_rotvec(S.FRAME_TILT).as_matrix()
    return MassModel(base.points_about_com @ P.T + S.COM, base.masses, name="tilted ellipsoid")


@pytest.fixture(scope="session")
def flyby_obs(flyby_body):
    """The paper's Table 2 start (5.2504e8 m, 5029 m/s, perigee 3.8e7 m) for 140000 s at 5 s,
    through perigee (at ~100300 s); package pipeline, noise-free."""
    from flybyinv.dynamics import DOP853, InitialState, flyby_initial_orbit, propagate
    from flybyinv.observe import observe
    r0, v0 = flyby_initial_orbit(5.2504e8, 5029.0, S.PERIGEE, S.GM)
    init = InitialState(r_c=r0, v_c=v0, q=[0.9, 0.1, -0.3, 0.2], omega=S.OMEGA0)
    traj = propagate(flyby_body, init, 140000.0, integrator=DOP853(rtol=1e-13), gm=S.GM)
    return observe(traj, flyby_body, rng=0)


@pytest.fixture(scope="session")
def t_perigee():
    from flybyinv.dynamics import flyby_initial_orbit, time_of_perigee
    return time_of_perigee(*flyby_initial_orbit(5.2504e8, 5029.0, S.PERIGEE, S.GM), S.GM)


@pytest.fixture(scope="session")
def rubble():
    """The paper's rubble-pile Apophis (5000 points), 1.2e5 s from the paper's start (perigee
    at ~100,298 s); truth: degree-4 mass moments, coupled orbit, RK4 5 s. Shared by the
    issue-4 estimator tests (simulated once per session). Returns ``(sim, perigee_time)``."""
    from flybyinv.dynamics import time_of_perigee
    from flybyinv.scenarios import load_scenario, simulate
    sc = load_scenario("paper-apophis-rubble-pile").replace(
        body={"n_points": 5000}, propagation={"duration": 1.2e5},
        observation={"window": [0.0, 1.2e5]})
    sim = simulate(sc)
    tp = time_of_perigee(np.array(sim.trajectory.r_c[0]), np.array(sim.trajectory.v_c[0]), S.GM)
    return sim, 5.0 * round(tp / 5.0)
