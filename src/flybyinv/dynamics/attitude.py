"""Attitude from the conventions people publish, into flybyinv's scalar-first B->N quaternion.

flybyinv's attitude (docs/design.md §6) is the unit quaternion ``q = [w, x, y, z]`` (scalar first) of the
rotation ``R`` that takes body-frame components to inertial ones, ``v_N = R v_B``: the columns of
``R`` are the body axes written in N. Every conversion here goes through
``scipy.spatial.transform.Rotation``; nothing is hand-written.

Euler angles follow scipy's ``from_euler``: upper-case ``"ZXZ"`` = *intrinsic* rotations (about
the body's axes as they move), lower-case ``"zxz"`` = *extrinsic* (about the fixed N axes); any
of the 12 proper-Euler / Tait-Bryan sequences in either case. The rotation built is B->N.

Worked example: a body whose spin axis +z_B points 140 deg from the orbit normal +z_N, tilted
toward -y_N. ``attitude_from_euler("ZXZ", [0, 140, 0], degrees=True)`` is a rotation of 140 deg
about x: ``q = [cos 70deg, sin 70deg, 0, 0] = [0.3420, 0.9397, 0, 0]``, and
``R(q) [0, 0, 1] = [0, -sin 140deg, cos 140deg] = [0, -0.6428, -0.7660]``.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.spatial.transform import Rotation

EULER_SEQUENCES = tuple(
    "".join(s) for case in (str.upper, str.lower)
    for s in (tuple(case(c) for c in p) for p in itertools.product("XYZ", repeat=3))
    if s[0] != s[1] and s[1] != s[2])
"""The 24 accepted sequences: 12 intrinsic (upper case) and 12 extrinsic (lower case)."""


def _quat(rot: Rotation) -> np.ndarray:
    q = rot.as_quat(scalar_first=True)
    return q if q[0] >= 0 else -q  # one of the two equivalent signs, w >= 0


def attitude_from_euler(sequence: str, angles, *, degrees: bool = False) -> np.ndarray:
    """B->N quaternion ``[w, x, y, z]`` from three Euler angles.

    Parameters
    ----------
    sequence : str
        One of :data:`EULER_SEQUENCES` (e.g. ``"ZXZ"`` intrinsic, ``"zyx"`` extrinsic).
    angles : array_like (3,)
        The three angles, in rad (or deg with ``degrees=True``), in the order of ``sequence``.

    Raises
    ------
    ValueError
        Unknown ``sequence``, or ``angles`` not three finite numbers.
    """
    if not isinstance(sequence, str) or sequence not in EULER_SEQUENCES:
        raise ValueError(f"unknown Euler `sequence` {sequence!r}; use three axes from x, y, z "
                         f"with no axis twice in a row, all upper case (intrinsic, e.g. 'ZXZ') "
                         f"or all lower case (extrinsic, e.g. 'zyx')")
    a = np.asarray(angles, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"`angles` must be three finite numbers, got {angles!r}")
    return _quat(Rotation.from_euler(sequence, a, degrees=degrees))


def attitude_from_matrix(matrix, *, tol: float = 1e-9) -> np.ndarray:
    """B->N quaternion from a rotation matrix ``R`` (``v_N = R v_B``; columns = body axes in N).

    Raises ``ValueError`` when ``matrix`` is not 3x3 orthonormal with det +1 to ``tol``.
    """
    R = np.asarray(matrix, dtype=np.float64)
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"`matrix` must be a finite 3x3 array, got shape {R.shape}")
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if err > tol or np.linalg.det(R) < 0:
        raise ValueError(f"`matrix` is not a proper rotation (|R^T R - 1| = {err:.2g}, "
                         f"det = {np.linalg.det(R):.6g}); a reflection or a scaled matrix "
                         f"cannot be an attitude")
    return _quat(Rotation.from_matrix(R))


def attitude_from_axis_angle(axis, angle: float, *, degrees: bool = False) -> np.ndarray:
    """B->N quaternion of a rotation by ``angle`` about ``axis`` (N components, any length > 0)."""
    u = np.asarray(axis, dtype=np.float64)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or not np.linalg.norm(u) > 0:
        raise ValueError(f"`axis` must be a finite non-zero 3-vector, got {axis!r}")
    ang = float(angle)
    if not np.isfinite(ang):
        raise ValueError(f"`angle` must be finite, got {angle!r}")
    return _quat(Rotation.from_rotvec(u / np.linalg.norm(u) * ang, degrees=degrees))


def attitude_to_rotation(q) -> Rotation:
    """The ``scipy`` Rotation (B->N) of a scalar-first quaternion ``[w, x, y, z]``."""
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (4,) or not np.all(np.isfinite(q)) or not np.linalg.norm(q) > 0:
        raise ValueError(f"`q` must be a finite non-zero quaternion [w, x, y, z], got {q!r}")
    return Rotation.from_quat(q, scalar_first=True)


def attitude_to_euler(q, sequence: str, *, degrees: bool = False) -> np.ndarray:
    """Euler angles of the B->N attitude ``q`` in ``sequence`` (inverse of
    :func:`attitude_from_euler`, up to the usual angle ambiguity)."""
    if not isinstance(sequence, str) or sequence not in EULER_SEQUENCES:
        raise ValueError(f"unknown Euler `sequence` {sequence!r}; allowed: "
                         f"{', '.join(EULER_SEQUENCES)}")
    return attitude_to_rotation(q).as_euler(sequence, degrees=degrees)


def spin_vector(period: float, axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Angular velocity ``omega`` in B (rad/s) for a rotation of ``period`` seconds about the
    body axis ``axis`` (B components, normalised; default +z_B), right-handed."""
    P = float(period)
    if not (np.isfinite(P) and P > 0):
        raise ValueError(f"`period` must be finite and > 0 s, got {period!r}")
    u = np.asarray(axis, dtype=np.float64)
    if u.shape != (3,) or not np.all(np.isfinite(u)) or not np.linalg.norm(u) > 0:
        raise ValueError(f"`axis` must be a finite non-zero 3-vector, got {axis!r}")
    return 2.0 * np.pi / P * u / np.linalg.norm(u)


def rotation_matrices(q) -> np.ndarray:
    """B->N rotation matrices ``R(q)`` of scalar-first quaternions: shape (n, 4) -> (n, 3, 3),
    or (4,) -> (3, 3); ``v_N = R v_B``. The compiled kernel the dynamics uses (no normalisation:
    pass unit quaternions, as every :class:`~flybyinv.dynamics.Trajectory` holds)."""
    from ..core.rotation import quats_to_matrices

    arr = np.asarray(q, dtype=np.float64)
    if arr.shape[-1:] != (4,) or arr.ndim not in (1, 2) or not np.all(np.isfinite(arr)):
        raise ValueError(f"`q` must be finite quaternions of shape (4,) or (n, 4), got shape "
                         f"{arr.shape}")
    R = quats_to_matrices(np.ascontiguousarray(arr.reshape(-1, 4)))
    return R[0] if arr.ndim == 1 else R
