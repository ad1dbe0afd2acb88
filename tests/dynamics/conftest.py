"""Fixtures for dynamics tests: a small asymmetric cloud built here, independent of body/."""

import numpy as np
import pytest

from flybyinv.body.mass_model import MassModel
from flybyinv.dynamics import InitialState, flyby_initial_orbit

PAPER_DISTANCE = 5.2504e8   # Table 2 initial distance (m)
PAPER_SPEED = 5029.0        # Table 2 initial speed (m/s)
PAPER_SPIN = 5.82e-5        # Table 2 spin rate (rad/s)
PERIGEE = 3.8e7             # 38,000 km geocentric (Sec. 2.1)


def ellipsoid_cloud(a=120.0, b=250.0, c=170.0, spacing=14.0, tilt=0.1, bulge=0.15):
    """Grid cloud of a tri-axial ellipsoid, rotated by ``tilt`` about z and given a
    degree-3 asymmetry (heavier +x side) so every moment degree is present."""
    g = np.arange(-max(a, b, c), max(a, b, c) + spacing, spacing) + spacing / 2
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    P = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    P = P[(P[:, 0] / a) ** 2 + (P[:, 1] / b) ** 2 + (P[:, 2] / c) ** 2 <= 1]
    m = 1.0 + bulge * P[:, 0] / a
    Rz = np.array([[np.cos(tilt), -np.sin(tilt), 0], [np.sin(tilt), np.cos(tilt), 0], [0, 0, 1]])
    Rx = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    P = P @ (Rz @ Rx).T + np.array([3.0, -2.0, 1.0])
    return MassModel(P, 4.6e10 * m / m.sum(), name="test-ellipsoid")


@pytest.fixture(scope="session")
def body():
    return ellipsoid_cloud()


@pytest.fixture(scope="session")
def flyby_initial():
    r0, v0 = flyby_initial_orbit(PAPER_DISTANCE, PAPER_SPEED, PERIGEE)
    axis = np.array([0.3, 0.2, 0.93])
    q0 = np.array([0.9, 0.1, -0.3, 0.2])
    return InitialState(r0, v0, q0 / np.linalg.norm(q0), PAPER_SPIN * axis / np.linalg.norm(axis))
