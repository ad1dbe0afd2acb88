"""Weighted least-squares helpers shared by the issue-4 estimators (linear, integral, batch,
joint): observation sigmas with a rounding floor, the homogeneous weighted solve with ``Ixx = 1``,
observability status, small vector helpers.

Conventions as docs/design.md §5: tensor normalised to ``Ixx = 1``, ratios ``[Iyy, Izz, Ixy, Ixz, Iyz]``,
``That`` the normalised inertia integrals of :mod:`flybyinv.core.invert.attitude_batch`.
"""

from __future__ import annotations

import warnings

import numpy as np

from ...body.mass_model import ratio_errors
from ...core.invert.attitude_batch import T2_FROM_INERTIA
from ...core.invert.euler_noise import unwhiten_rows, whiten_rows
from ...core.rotation import quats_to_matrices
from ...errors import EstimationError, ObservabilityWarning
from .options import EstimatorOptions, option, options_class, real, vector3
from .trust import moments3_mode

FLOOR_REL = 1e-15
"""Relative sigma floor (omega, position) and absolute floor (rad, attitude) used as weights on
noise-free data."""


def skew(v):
    """(n, 3, 3) cross-product matrices ``[v]×`` of (n, 3) vectors."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def sigma_floors(win):
    """Observation sigmas with the rounding floor (noise-free data still get finite weights).

    Returns ``(s_r, s_v, s_att, s_w, noise_free)``, each (n, 3)."""
    nr = np.linalg.norm(win.r_o, axis=1)[:, None]
    nv = np.linalg.norm(win.v_o, axis=1)[:, None]
    nw = np.linalg.norm(win.omega, axis=1)[:, None]
    s_r = np.maximum(win.sigma_r, FLOOR_REL * nr)
    s_v = np.maximum(win.sigma_v, FLOOR_REL * nv)
    s_a = np.maximum(win.sigma_att, FLOOR_REL)
    s_w = np.maximum(win.sigma_omega, FLOOR_REL * np.maximum(nw, 1e-300))
    noise_free = not (np.any(win.sigma_omega) or np.any(win.sigma_att) or np.any(win.sigma_r))
    return s_r, s_v, s_a, s_w, noise_free


def inertia_matrix(x5) -> np.ndarray:
    """Normalised tensor from the ratios ``[Iyy, Izz, Ixy, Ixz, Iyz]``."""
    yy, zz, xy, xz, yz = x5
    return np.array([[1.0, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def that_vector(x5, m10=None) -> np.ndarray:
    """Normalised integrals (20,): degree 2 from the ratios, degree 3 = ``m10`` (m) or 0."""
    T = np.zeros(20)
    T[4:10] = T2_FROM_INERTIA @ np.r_[1.0, x5]
    if m10 is not None:
        T[10:20] = m10
    return T


def com_vector(com_offset):
    """(3,) offset from a vector or a ComOffsetEstimate-like object (``.x``)."""
    return np.asarray(getattr(com_offset, "x", com_offset), dtype=float)


def weighted_solve(A, C=None, *, L=None, gain=True):
    """Homogeneous weighted least squares with ``p[0] = 1``.

    Parameters
    ----------
    A : ndarray (m, 3, P)
        Equation rows; column 0 multiplies ``Ixx = 1``.
    C : ndarray (m, 3, 3), optional
        Covariance of each equation's residual (weights ``W = C^-1``).
    L : ndarray (m, 3, 3), optional
        Its Cholesky factors instead (``C = L L^T``, e.g. from
        :func:`flybyinv.core.invert.euler_noise.residual_cholesky`).
    gain : bool
        Compute ``G`` (the sandwich covariance and the bias estimates need it; a reweighting
        pass does not: None).

    Returns
    -------
    x (P - 1,), Hinv (P-1, P-1), G (m, 3, P-1) = W B H^-1 (or None), white residuals (m, 3),
    singular values of the column-scaled whitened design, chi2.
    """
    if L is None:
        L = np.linalg.cholesky(C)
    A = np.ascontiguousarray(A, dtype=float)
    Aw = whiten_rows(L, A)  # L^-1 A  (whitening)
    P1 = A.shape[2] - 1
    flat = Aw.reshape(-1, P1 + 1)
    # column norms, G and the residuals as single 2-D products over the 3m rows (a stacked
    # (m, 3, P) @ (P, P) runs m small products, a norm along axis 0 makes a squared copy):
    # ~2.5 ms of a solve's ~7 on the paper window, identical values measured (issue 23)
    scale = np.sqrt(np.einsum("ij,ij->j", flat[:, 1:], flat[:, 1:]))
    scale[scale == 0] = 1.0
    # QR of [B/scale | a] first (rows >> columns, by blocks), then the SVD of the small triangle
    M = np.empty_like(flat)
    np.divide(flat[:, 1:], scale, out=M[:, :P1])
    M[:, P1] = flat[:, 0]
    Rf = r_factor(M)
    Rf = np.vstack([Rf, np.zeros((max(0, P1 + 1 - Rf.shape[0]), P1 + 1))])
    U, s, Vt = np.linalg.svd(Rf[:P1, :P1])
    tiny = s[0] * 1e-14 if s.size else 0.0
    inv_s = np.where(s > tiny, 1.0 / np.where(s > 0, s, 1.0), 0.0)
    xs = -(Vt.T * inv_s) @ (U.T @ Rf[:P1, P1])
    x = xs / scale
    Hinv = ((Vt.T * inv_s ** 2) @ Vt) / np.outer(scale, scale)
    # G_k = W_k B_k H^-1 = L_k^-T (L_k^-1 B_k) H^-1
    Bw = flat[:, 1:]
    G = unwhiten_rows(L, (Bw @ Hinv).reshape(A.shape[0], 3, P1)) if gain else None
    white = (Bw @ x).reshape(A.shape[0], 3) + Aw[:, :, 0]
    chi2 = float(np.sum(white ** 2))
    sv = s / s[0] if s.size and s[0] > 0 else s
    return x, Hinv, G, white, sv, chi2, bool(np.any(s <= tiny))


def r_factor(A, chunk=4096):
    """Triangular factor of the QR of a tall ``A`` by blocks (TSQR: the R of each block of
    ``chunk`` rows, then of their stack; the same R up to row signs, in cache: ~5x faster than
    one Householder pass over 1e5 rows)."""
    if A.shape[0] <= 2 * chunk:
        return np.linalg.qr(A, mode="r")
    blocks = [np.linalg.qr(A[i:i + chunk], mode="r") for i in range(0, A.shape[0], chunk)]
    return np.linalg.qr(np.vstack(blocks), mode="r")


def _lower_solve3(L, B):
    """``L^-1 B`` for lower-triangular (n, 3, 3) ``L`` and (n, 3, P) ``B`` (forward
    substitution per sample, compiled)."""
    return whiten_rows(np.ascontiguousarray(L, dtype=float), np.ascontiguousarray(B, dtype=float))


def _upper_solve3(L, B):
    """``L^-T B`` for lower-triangular (n, 3, 3) ``L`` (back substitution on its transpose)."""
    return unwhiten_rows(np.ascontiguousarray(L, dtype=float),
                         np.ascontiguousarray(B, dtype=float))


def regularise(C):
    """Add a relative jitter of 1e-12 of the trace: keeps rank-deficient per-equation covariances
    (e.g. attitude noise alone, whose torque error has no component along r_B) invertible."""
    tr = np.trace(C, axis1=1, axis2=2)[:, None, None]
    return C + (1e-12 * tr + 1e-300) * np.eye(3)


def relative_errors(x, truth):
    """Errors of ratios in the paper's form (:func:`flybyinv.body.mass_model.ratio_errors`):
    relative, or absolute where the true ratio is ~0 (never NaN)."""
    if truth is None:
        return None
    return ratio_errors(x, truth)[0]


def observability_status(sigma5, response_snr, snr_min, std_max, singular) -> int:
    if not response_snr > snr_min:
        return -1
    if singular or np.any(~(sigma5 <= std_max)):
        return -2
    return 1


def warn_status(status, table, what="inertia ratios"):
    if status < 0:
        warnings.warn(f"{what}: {table[status]}", ObservabilityWarning, stacklevel=4)


def geometry(win, c):
    """Rotation matrices R (n, 3, 3), ``s = R^T r_o`` and ``r_B = s + c`` (n, 3)."""
    R = quats_to_matrices(np.ascontiguousarray(win.q))
    s = np.einsum("kji,kj->ki", R, win.r_o)
    r_b = s if c is None else s + c
    return R, np.ascontiguousarray(s), np.ascontiguousarray(r_b)


def gyro_jacobian(Ihat, w):
    """``d(omega × Ihat omega)/d omega = -[Ihat omega]× + [omega]× Ihat`` (n, 3, 3)."""
    n = w.shape[0]
    # [omega]× Ihat as one (3n, 3) @ (3, 3) product: the stacked broadcast runs n small ones
    # (same values, ~8x the time)
    return -skew(w @ Ihat.T) + (skew(w).reshape(3 * n, 3) @ Ihat).reshape(n, 3, 3)


def check_moments3(name, v):
    """The ``moments3`` option: True, False or "auto"."""
    moments3_mode(v)


def check_moments3_truth(name, v):
    """The ``moments3_truth`` option: None or the ten T3 / Ixx (m)."""
    if v is not None and np.shape(v) != (10,):
        raise EstimationError(f"`{name}` must be the ten T3 / Ixx (m), got shape {np.shape(v)}")


@options_class
class WlsOptions(EstimatorOptions):
    """Options shared by the least-squares inertia estimators ("linear", "integral",
    "batch")."""

    com_offset: object = option("fit", "'fit', None, (3,) or ComOffsetEstimate", "centre-of-"
                                "mass offset in ``r_B = R^T r_o + c``: 'fit' runs the joint "
                                "orbit + offset fit on the same window; None: the reference "
                                "point (the paper)", check=vector3(strings=("fit",)))
    moments3: bool | str = option(False, "bool or 'auto'", "estimate the seven observable "
                                  "degree-3 moments too (torque degree 3); 'auto': keep them "
                                  "when significant", check=check_moments3)
    moments3_truth: tuple | None = option(None, "(10,) or None", "true T3 / Ixx (m), for the "
                                          "moments' errors", check=check_moments3_truth)
    snr_min: float = option(10.0, "float", "response test: status -1 below this signal-to-"
                            "noise", check=real(positive=True))
    std_max: float = option(0.01, "float", "conditioning test: status -2 when a ratio's "
                            "1-sigma exceeds it", check=real(positive=True))