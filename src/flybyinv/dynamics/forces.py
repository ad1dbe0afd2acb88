"""Gravitational force and torque on a body at given states, the equations of motion's own model
(paper Eqs. 1–2 for the direct sum, Eqs. 4 and 6 for the mass moments), for studies that compare
models state by state without propagating."""

from __future__ import annotations

import numpy as np

from .. import GM_EARTH
from ..body.mass_model import MassModel
from .models import DirectSumGravity, MassMomentGravity


def gravity_force_torque(body: MassModel, r, q, *,
                         gravity: MassMomentGravity | DirectSumGravity | None = None,
                         gm: float = GM_EARTH) -> tuple[np.ndarray, np.ndarray]:
    """Force on ``body`` (N, in the inertial frame N) and torque about its centre of mass (N m,
    in B) from a point-mass Earth at the origin, with the body's centre of mass at ``r`` (m, N)
    and attitude ``q`` (scalar first, B->N).

    ``r`` (3,) or (n, 3) and ``q`` (4,) or (n, 4), one state per row (a single ``r`` or ``q`` is
    repeated); returns ``(F, tau)``, each (3,) for one state or (n, 3). ``gravity`` as in
    :func:`~flybyinv.dynamics.propagate` (default: degree-4 mass moments). To evaluate the model
    at another point than the centre of mass (the paper's torque at the tracked reference point),
    pass that point as ``r``."""
    from ..core.dynamics.eom import force_torque
    from .propagate import model_arrays

    r_arr = np.asarray(r, dtype=np.float64)
    q_arr = np.asarray(q, dtype=np.float64)
    if r_arr.shape[-1:] != (3,) or r_arr.ndim not in (1, 2) or not np.all(np.isfinite(r_arr)):
        raise ValueError(f"`r` must be finite positions of shape (3,) or (n, 3), got shape "
                         f"{r_arr.shape}")
    if q_arr.shape[-1:] != (4,) or q_arr.ndim not in (1, 2) or not np.all(np.isfinite(q_arr)):
        raise ValueError(f"`q` must be finite quaternions of shape (4,) or (n, 4), got shape "
                         f"{q_arr.shape}")
    single = r_arr.ndim == 1 and q_arr.ndim == 1
    rs, qs = np.atleast_2d(r_arr), np.atleast_2d(q_arr)
    n = max(len(rs), len(qs))
    if len(rs) not in (1, n) or len(qs) not in (1, n):
        raise ValueError(f"`r` ({len(rs)} rows) and `q` ({len(qs)} rows) must have the same "
                         "number of states (or one of them a single state)")
    rs, qs = np.broadcast_to(rs, (n, 3)), np.broadcast_to(qs, (n, 4))
    arrays = model_arrays(body, MassMomentGravity() if gravity is None else gravity, "coupled",
                          float(gm))
    F, tau = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        F[k], tau[k] = force_torque(np.ascontiguousarray(rs[k]), np.ascontiguousarray(qs[k]),
                                    *arrays)
    return (F[0], tau[0]) if single else (F, tau)
