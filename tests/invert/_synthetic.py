"""Independent synthetic observations for the inversion tests (scipy only, not dynamics/).

Centre of mass on a point-mass (Kepler) orbit, attitude from Euler's equation with the MacCullagh
torque ``tau = 3 GM/|r|^5 (r_B × I r_B)`` (docs/design.md §7), both integrated together with
``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-13). Observables (docs/design.md §8):
``r_o = r_c - R c``, ``v_o = v_c - R (omega × c)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from flybyinv.core.kepler import kepler_propagate
from flybyinv.core.rotation import quats_to_matrices

GM = 3.986004418e14
MASS = 4.6e10
SEMI_AXES = (120.0, 250.0, 170.0)
PERIGEE = 3.8e7
V_INF = 5.9e3
OMEGA0 = 5.82e-5 * np.array([0.3, 0.2, 0.93]) / np.linalg.norm([0.3, 0.2, 0.93])
FRAME_TILT = np.array([0.05, -0.03, 0.04])  # rotation vector (rad) of the principal frame in B
COM = np.array([20.0, -4.0, 6.0])  # m, in B


@dataclass(frozen=True)
class SyntheticObs:
    """Duck-typed stand-in for flybyinv.observe.Observations."""

    t: np.ndarray
    r_o: np.ndarray
    v_o: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    sigma_r: np.ndarray
    sigma_v: np.ndarray
    sigma_att: np.ndarray
    sigma_omega: np.ndarray
    r_c: np.ndarray
    v_c: np.ndarray
    meta: dict = field(default_factory=dict)


def ellipsoid_inertia(semi_axes=SEMI_AXES, mass=MASS, tilt=FRAME_TILT) -> np.ndarray:
    """Uniform ellipsoid tensor (kg m^2) in B, principal frame rotated by ``tilt``."""
    a, b, c = semi_axes
    I0 = mass / 5.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    P = Rotation.from_rotvec(tilt).as_matrix()
    return P @ I0 @ P.T


def perigee_state(t_before: float, gm=GM, perigee=PERIGEE, v_inf=V_INF):
    """Centre-of-mass state (m, m/s) ``t_before`` seconds before perigee, hyperbolic orbit."""
    vp = np.sqrt(v_inf ** 2 + 2 * gm / perigee)
    r, v = kepler_propagate(np.array([perigee, 0.0, 0.0]), np.array([0.0, vp, 0.0]),
                            np.array([-float(t_before)]), gm)
    return r[0], v[0]


def _rhs(_, y, I, I_inv, gm):
    r, v, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
    rn = np.linalg.norm(r)
    acc = -gm * r / rn ** 3
    w_, x, y_, z = q / np.linalg.norm(q)
    R = np.array([[1 - 2 * (y_ * y_ + z * z), 2 * (x * y_ - w_ * z), 2 * (x * z + w_ * y_)],
                  [2 * (x * y_ + w_ * z), 1 - 2 * (x * x + z * z), 2 * (y_ * z - w_ * x)],
                  [2 * (x * z - w_ * y_), 2 * (y_ * z + w_ * x), 1 - 2 * (x * x + y_ * y_)]])
    rb = R.T @ r
    tau = 3.0 * gm / rn ** 5 * np.cross(rb, I @ rb)
    wdot = I_inv @ (tau - np.cross(w, I @ w))
    qw, qx, qy, qz = q
    qdot = 0.5 * np.array([-qx * w[0] - qy * w[1] - qz * w[2],
                           qw * w[0] + qy * w[2] - qz * w[1],
                           qw * w[1] - qx * w[2] + qz * w[0],
                           qw * w[2] + qx * w[1] - qy * w[0]])
    return np.concatenate([v, acc, qdot, wdot])


def simulate(t, *, inertia=None, com=COM, r0=None, v0=None, omega0=OMEGA0,
             q0=(0.9, 0.1, -0.3, 0.2), gm=GM, t_before=None) -> SyntheticObs:
    """Noise-free observations at times ``t`` (s, from 0) of the tilted ellipsoid by default.

    The orbit starts at ``(r0, v0)`` or ``t_before`` seconds before perigee.
    """
    I = ellipsoid_inertia() if inertia is None else np.asarray(inertia, dtype=float)
    if r0 is None:
        r0, v0 = perigee_state(t_before)
    q0 = np.asarray(q0, dtype=float) / np.linalg.norm(q0)
    y0 = np.concatenate([r0, v0, q0, omega0])
    atol = np.r_[[1e-7] * 3, [1e-10] * 3, [1e-15] * 4, [1e-19] * 3]
    sol = solve_ivp(_rhs, (t[0], t[-1]), y0, method="DOP853", t_eval=t, rtol=1e-13, atol=atol,
                    args=(I, np.linalg.inv(I), gm))
    assert sol.success, sol.message
    y = sol.y.T
    q = y[:, 6:10] / np.linalg.norm(y[:, 6:10], axis=1)[:, None]
    r_c, v_c, w = y[:, 0:3], y[:, 3:6], y[:, 10:13]
    R = quats_to_matrices(np.ascontiguousarray(q))
    c = np.asarray(com, dtype=float)
    r_o = r_c - R @ c
    v_o = v_c - np.einsum("kij,kj->ki", R, np.cross(w, c))
    z = np.zeros_like(r_c)
    return SyntheticObs(t=np.asarray(t, float), r_o=r_o, v_o=v_o, q=q, omega=w, sigma_r=z,
                        sigma_v=z, sigma_att=z, sigma_omega=z, r_c=r_c, v_c=v_c,
                        meta={"gm": gm, "inertia": I, "com_offset": c})


def with_noise(obs, seed, noise=None):
    """``obs`` (a SyntheticObs) with the paper's baseline noise (or ``noise``), seeded."""
    from flybyinv.observe import NoiseModel
    from flybyinv.observe.noise import apply_noise

    noise = NoiseModel.paper_baseline() if noise is None else noise
    (r, v, q, w), (sr, sv, sa, sw) = apply_noise(noise, obs.r_o, obs.v_o, obs.q, obs.omega,
                                                np.random.default_rng(seed))
    return SyntheticObs(t=obs.t, r_o=r, v_o=v, q=q, omega=w, sigma_r=sr, sigma_v=sv,
                        sigma_att=sa, sigma_omega=sw, r_c=obs.r_c, v_c=obs.v_c, meta=obs.meta)
