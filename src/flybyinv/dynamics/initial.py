"""Initial states: the packed ``[r_c, v_c, q, omega]`` and the paper's flyby geometry."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import GM_EARTH
from .._values import frozen_array


@dataclass(frozen=True, slots=True)
class InitialState:
    """State at the scenario epoch (docs/design.md §3 conventions).

    ``r_c`` (3,) m and ``v_c`` (3,) m/s: centre of mass in N; ``q`` (4,): attitude, scalar first,
    B→N (normalised on construction); ``omega`` (3,) rad/s: angular velocity in B.
    """

    r_c: np.ndarray
    v_c: np.ndarray
    q: np.ndarray
    omega: np.ndarray

    def __post_init__(self):
        q = np.asarray(self.q, dtype=np.float64)
        nq = np.linalg.norm(q) if q.shape == (4,) else 0.0
        if not (math.isfinite(nq) and nq > 0):
            raise ValueError("`q` must be a non-zero finite quaternion [w, x, y, z]")
        set_ = object.__setattr__
        set_(self, "r_c", frozen_array("r_c", self.r_c, (3,)))
        set_(self, "v_c", frozen_array("v_c", self.v_c, (3,)))
        set_(self, "q", frozen_array("q", q / nq, (4,)))
        set_(self, "omega", frozen_array("omega", self.omega, (3,)))

    def packed(self) -> np.ndarray:
        return np.concatenate([self.r_c, self.v_c, self.q, self.omega])


def flyby_initial_orbit(distance: float, speed: float, perigee: float, gm: float = GM_EARTH,
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Inbound hyperbolic state in the paper's frame with a prescribed perigee radius.

    The paper (Table 2) gives only the initial distance and speed. With X toward the body's initial
    position and Z along the orbit normal (Sec. 2.3), the velocity lies in the XY plane at angle
    ``alpha`` from the inward radial direction, chosen so that the hyperbola's perigee radius is
    ``perigee`` (m): energy ``E = v^2/2 - GM/r``, ``|a| = GM/(2E)``, ``e = 1 + r_p/|a|``,
    ``h = sqrt(GM |a| (e^2 - 1))``, ``sin(alpha) = h / (r v)``.

    Returns ``(r_c, v_c)`` in m and m/s.
    """
    energy = 0.5 * speed * speed - gm / distance
    if energy <= 0:
        raise ValueError("`speed` is below escape speed at `distance`: the orbit is not a flyby")
    a_abs = gm / (2.0 * energy)
    e = 1.0 + perigee / a_abs
    h = math.sqrt(gm * a_abs * (e * e - 1.0))
    sin_alpha = h / (distance * speed)
    if not 0 < sin_alpha < 1:
        raise ValueError("`perigee` is not reachable from this distance and speed")
    alpha = math.asin(sin_alpha)
    r_c = np.array([distance, 0.0, 0.0])
    v_c = speed * np.array([-math.cos(alpha), math.sin(alpha), 0.0])
    return r_c, v_c


def time_of_perigee(r_c: np.ndarray, v_c: np.ndarray, gm: float = GM_EARTH) -> float:
    """Time (s) from the state ``(r_c, v_c)`` to the next perigee of its Kepler hyperbola."""
    r = np.linalg.norm(r_c)
    v2 = float(v_c @ v_c)
    a = 1.0 / (2.0 / r - v2 / gm)  # negative on a hyperbola
    if a >= 0:
        raise ValueError("orbit is not hyperbolic")
    e_vec = ((v2 - gm / r) * r_c - (r_c @ v_c) * v_c) / gm
    e = np.linalg.norm(e_vec)
    cosh_F = (1.0 - r / a) / e
    F = math.acosh(cosh_F) * (-1.0 if r_c @ v_c < 0 else 1.0)
    M = e * math.sinh(F) - F
    n = math.sqrt(gm / -a ** 3)
    return -M / n
