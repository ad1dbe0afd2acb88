"""Observations of a tumbling ellipsoid whose mass distribution steps at t_c (issue 20 tests).

Package pipeline (``propagate_with_change``: degree-4 mass moments, coupled orbit, DOP853
rtol 1e-13; ``observe_with_change``): the tilted ellipsoid of ``_synthetic`` (M = 4.6e10 kg,
semi-axes (120, 250, 170) m), perigee 3.8e7 m at ``T_PERIGEE`` s, attitude and angular velocity
every ``cadence`` s over ``[0, span]``.
"""

from __future__ import annotations

import functools

import _synthetic as S
import numpy as np

T_BEFORE = 4.0 * 3600.0
"""Arc start before perigee (s)."""
SPAN = 8.0 * 3600.0
T_PERIGEE = T_BEFORE


@functools.lru_cache(maxsize=2)
def body():
    from scipy.spatial.transform import Rotation

    from flybyinv.body import Ellipsoid, MassModel, build_body
    base = build_body(Ellipsoid(*S.SEMI_AXES), n_points=500, total_mass=S.MASS)
    P = Rotation.from_rotvec(S.FRAME_TILT).as_matrix()
    return MassModel(base.points_about_com @ P.T + S.COM, base.masses, name="tilted ellipsoid",
                     exact=_rotated_exact(base, P))


def _rotated_exact(base, P):
    """The exact (closed-form) ellipsoid moments rotated by ``P`` and moved to ``S.COM``."""
    from flybyinv.body.mass_model import MassProperties
    from flybyinv.core.multiindex import inertia_integrals
    # rotated integrals from the cloud's (degree 3 vanishes by symmetry; degree 2 exact from
    # the rotated tensor; degree 4 from the cloud, ~1e-3 relative, enters at (L/r)^2 ~ 1e-11)
    T = inertia_integrals(base.points_about_com @ P.T, base.masses)
    I = P @ np.array(base.inertia_tensor) @ P.T
    J = 0.5 * np.trace(I) * np.eye(3) - I
    T[4:10] = [J[0, 0], J[0, 1], J[0, 2], J[1, 1], J[1, 2], J[2, 2]]
    T[1:4] = 0.0
    T[10:20] = 0.0
    return MassProperties(total_mass=base.total_mass, volume=float("nan"),
                          com_offset=np.array(S.COM), inertia_tensor=I, inertia_integrals=T,
                          source="closed form (rotated)")


@functools.lru_cache(maxsize=8)
def trajectory(change_key=None, cadence=120.0):
    """``(trajectory, change)`` for ``change_key = (t_c, dN tuple, dc tuple)`` or None (rigid)."""
    from flybyinv.dynamics import DOP853, InitialState, propagate
    from flybyinv.dynamics.mass_change import MassChange, propagate_with_change
    from flybyinv.dynamics.mass_change import tensor_from_components as tensor
    b = body()
    r0, v0 = S.perigee_state(T_BEFORE)
    init = InitialState(r_c=r0, v_c=v0, q=[0.9, 0.1, -0.3, 0.2], omega=S.OMEGA0)
    kw = {"integrator": DOP853(rtol=1e-13), "gm": S.GM, "output_step": cadence}
    if change_key is None:
        return propagate(b, init, SPAN, **kw), None
    t_c, dN, dc = change_key
    ch = MassChange(t_c, tensor(dN) * float(b.inertia_tensor[0, 0]), np.array(dc))
    return propagate_with_change(b, init, SPAN, ch, **kw), ch


def observations(change_key=None, *, cadence=120.0, noise=None, seed=0):
    from flybyinv.observe import NoiseModel
    from flybyinv.observe.changing import observe_with_change
    from flybyinv.observe.sampling import observe
    tr, ch = trajectory(change_key, cadence)
    noise = NoiseModel.none() if noise is None else noise
    kw = {"noise": noise, "rng": seed, "meta": {"gm": S.GM}}
    if ch is None:
        return observe(tr, body().com_offset, **kw)
    return observe_with_change(tr, body(), ch, **kw)


def truth_orbit():
    r0, v0 = S.perigee_state(T_BEFORE)
    return {"r0": r0, "v0": v0, "t0": 0.0}
