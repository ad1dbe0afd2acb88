"""Observable and noise kernels on plain float64 arrays (SI, docs/design.md §9 conventions).

Everything here is vectorised numpy over samples: the work per sample is a handful of flops, so
numpy's loops are already memory bound and a numba kernel would only add compile time. Rotation
matrices come from :func:`flybyinv.core.rotation.quats_to_matrices`, the same kernel the dynamics
use, so ``R`` is bit-identical to the one that placed the mass points.

Conventions: ``q = [w, x, y, z]`` scalar first, unit norm, ``v_N = R(q) v_B``; ``omega`` is the
angular velocity of B relative to N expressed in B; ``c`` is the centre-of-mass offset from the
reference point, in B (m) — the paper's ``rho_c`` (its Eq. 13: ``r_c = r_o + R rho_c``).
"""

from __future__ import annotations

import numpy as np

from ..rotation import quats_to_matrices


def reference_point_state(r_c, v_c, q, omega, c):
    """Position and velocity of the reference point from the centre-of-mass state.

    ``r_o = r_c - R c`` (paper Eq. 13 rearranged) and ``v_o = v_c - R (omega × c)``
    (time derivative of it, with ``dR/dt c = R (omega × c)`` for omega in B).

    Parameters
    ----------
    r_c, v_c : ndarray, shape (n, 3)
        Centre-of-mass position (m) and velocity (m/s) in N.
    q : ndarray, shape (n, 4)
        Unit attitude quaternions, scalar first, B -> N.
    omega : ndarray, shape (n, 3)
        Angular velocity of B relative to N, in B (rad/s).
    c : ndarray, shape (3,)
        Centre-of-mass offset from the reference point, in B (m).

    Returns
    -------
    r_o, v_o : ndarray, shape (n, 3)
        Reference-point position (m) and velocity (m/s) in N.
    """
    R = quats_to_matrices(np.ascontiguousarray(q, dtype=np.float64))
    c = np.asarray(c, dtype=np.float64)
    Rc = np.einsum("nij,j->ni", R, c)
    Rwc = np.einsum("nij,nj->ni", R, np.cross(omega, c))
    return r_c - Rc, v_c - Rwc


def quat_multiply_many(p, q):
    """Row-wise Hamilton product ``p ⊗ q`` of scalar-first quaternions, shapes (n, 4)."""
    pw, px, py, pz = p[:, 0], p[:, 1], p[:, 2], p[:, 3]
    qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    out[:, 0] = pw * qw - px * qx - py * qy - pz * qz
    out[:, 1] = pw * qx + px * qw + py * qz - pz * qy
    out[:, 2] = pw * qy - px * qz + py * qw + pz * qx
    out[:, 3] = pw * qz + px * qy - py * qx + pz * qw
    return out


def rotvecs_to_quats(v):
    """Quaternions of rotation vectors ``v`` (rad), shape (n, 3) -> (n, 4), scalar first.

    Row-wise equivalent of :func:`flybyinv.core.rotation.rotvec_to_quat` (same small-angle
    series below 1e-8 rad).
    """
    angle = np.sqrt(np.einsum("ij,ij->i", v, v))
    half = 0.5 * angle
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    s = np.where(small, 0.5 - angle * angle / 48.0, np.sin(half) / safe)
    out = np.empty((v.shape[0], 4))
    out[:, 0] = np.cos(half)
    out[:, 1:] = s[:, None] * v
    return out


def quats_to_rotvecs(q):
    """Rotation vectors (rad) of unit quaternions, shape (n, 4) -> (n, 3); angle in [0, pi].

    Inverse of :func:`rotvecs_to_quats` up to the sign of ``q`` (``q`` and ``-q`` give the same
    rotation vector).
    """
    q = np.where(q[:, :1] < 0.0, -q, q)
    vn = np.sqrt(np.einsum("ij,ij->i", q[:, 1:], q[:, 1:]))
    angle = 2.0 * np.arctan2(vn, q[:, 0])
    small = vn < 1e-12
    # small angle: angle / |v| -> 2 / w (w ~ 1 there, since w >= 0 and |v| tiny)
    scale = np.where(small, 2.0 / np.maximum(q[:, 0], 0.5), angle / np.where(small, 1.0, vn))
    return scale[:, None] * q[:, 1:]


def perturb_attitude(q, rotvec):
    """Body-frame attitude perturbation ``q_obs = q ⊗ dq(rotvec)``, renormalised to unit norm.

    Since ``R(q ⊗ dq) = R(q) R(dq)``, the small rotation ``dq`` acts on body-frame vectors
    before ``q`` takes them to N: ``rotvec`` is the attitude error expressed in B.

    Parameters
    ----------
    q : ndarray, shape (n, 4)
        True unit quaternions, scalar first, B -> N.
    rotvec : ndarray, shape (n, 3)
        Error rotation vectors in B (rad).

    Returns
    -------
    ndarray, shape (n, 4)
        Perturbed unit quaternions (norm 1 to rounding), same hemisphere as ``q`` for small
        errors.
    """
    out = quat_multiply_many(q, rotvecs_to_quats(rotvec))
    out /= np.sqrt(np.einsum("ij,ij->i", out, out))[:, None]
    return out


def relative_sigma(x, level):
    """Per-component sigma ``level × |x|`` at each sample, shape (n, 3) from ``x`` (n, 3)."""
    norm = np.sqrt(np.einsum("ij,ij->i", x, x))
    return np.repeat((level * norm)[:, None], 3, axis=1)
