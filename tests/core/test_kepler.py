"""Universal-variable Kepler propagation against a tightly integrated two-body orbit."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flybyinv import GM_EARTH
from flybyinv.core.kepler import kepler_propagate


@pytest.mark.parametrize("v0", [np.array([-5000.0, 900.0, 100.0]),      # hyperbolic flyby
                                np.array([0.0, 7500.0, 500.0])])          # elliptic orbit
def test_kepler_matches_numerical_two_body(v0):
    r0 = np.array([4.2e7, 1.0e6, -2.0e5]) if v0[0] == 0 else np.array([5.25e8, 0.0, 0.0])
    if v0[0] == 0:
        v0 = np.array([0.0, 3000.0, 200.0])
    t = np.linspace(0.0, 1e5, 21)
    r, v = kepler_propagate(r0, v0, t, GM_EARTH)
    sol = solve_ivp(lambda _, y: np.r_[y[3:], -GM_EARTH * y[:3] / np.linalg.norm(y[:3]) ** 3],
                    (0, 1e5), np.r_[r0, v0], method="DOP853", rtol=2.3e-14, atol=1e-12, t_eval=t)
    # 1e-13 relative: DOP853 at rtol 2.3e-14 over ~1e2 steps accumulates a few 1e-14.
    assert np.abs(sol.y[:3].T - r).max() <= 1e-13 * np.linalg.norm(r0)
    assert np.abs(sol.y[3:].T - v).max() <= 1e-12 * np.linalg.norm(v0)


def test_kepler_round_trip():
    # Forward 1e5 s and back returns to the start within 1 mm (5e8 m scale: 2e-12 relative).
    r0, v0 = np.array([5.25e8, 0.0, 0.0]), np.array([-5000.0, 400.0, 0.0])
    r1, v1 = kepler_propagate(r0, v0, np.array([1e5]), GM_EARTH)
    r2, _ = kepler_propagate(r1[0], v1[0], np.array([-1e5]), GM_EARTH)
    assert np.abs(r2[0] - r0).max() < 1e-3
