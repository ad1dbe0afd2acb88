"""The propagated state of the body's centre of mass and attitude."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._values import frozen_array


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Sampled state ``[r_c, v_c, q, omega]`` (paper Eqs. 3–6, design.md conventions).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time since the scenario epoch (s), strictly increasing.
    r_c, v_c : ndarray, shape (n, 3)
        Centre-of-mass position (m) and velocity (m/s) in the inertial frame N.
    q : ndarray, shape (n, 4)
        Attitude quaternion, scalar first, rotating B into N.
    omega : ndarray, shape (n, 3)
        Angular velocity of B relative to N, in B (rad/s).
    meta : dict
        Gravity model, integrator and its settings, GM (m^3/s^2), scenario name, wall time.
    """

    t: np.ndarray
    r_c: np.ndarray
    v_c: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        t = frozen_array("t", self.t, (-1,))
        n = t.shape[0]
        if n > 1 and not np.all(np.diff(t) > 0):
            raise ValueError("`t` must be strictly increasing")
        set_ = object.__setattr__
        set_(self, "t", t)
        set_(self, "r_c", frozen_array("r_c", self.r_c, (n, 3)))
        set_(self, "v_c", frozen_array("v_c", self.v_c, (n, 3)))
        set_(self, "q", frozen_array("q", self.q, (n, 4)))
        set_(self, "omega", frozen_array("omega", self.omega, (n, 3)))
        set_(self, "meta", dict(self.meta))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def states(self) -> np.ndarray:
        """Packed states (n, 13): ``[r_c, v_c, q, omega]``."""
        return np.hstack([self.r_c, self.v_c, self.q, self.omega])

    @property
    def distance(self) -> np.ndarray:
        """Geocentric distance of the centre of mass |r_c| (m), shape (n,)."""
        return np.linalg.norm(self.r_c, axis=1)
