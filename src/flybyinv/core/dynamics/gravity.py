"""Force and torque of a point-mass Earth on the body: two models with one calling convention.

Both kernels work in the body frame B, about the centre of mass, on ``r_B = R^T r_c`` (the
Earth-to-body-centre vector expressed in B), and return ``(F_B, tau_B)``: the force on the body in
B (N) and the torque about its centre of mass in B (N m). The caller rotates ``F_B`` into N.

* :func:`force_torque_direct_sum` — the paper's mass-point cloud sum (Eqs. 1–2), rearranged so that
  no catastrophic cancellation occurs: the monopole ``-GM m_i r / |r|^3`` is split off analytically,
  and ``s/|s|^3 - r/|r|^3`` (``s = r + d_i``) is evaluated in a cancellation-free form. The torque
  then keeps ~1e-15 relative precision although each point's lever-arm term is ~|r|/|d| ≈ 1e5 times
  larger than the total.
* :func:`force_torque_mass_moments` — the same field expanded in the body's inertia integrals
  ``T_alpha = sum m d^alpha`` to a chosen degree (docs/design.md §5), using the Cartesian
  Taylor coefficients ``a_beta = d^beta(1/|r|) / beta!`` of the inverse distance::

      1/|r + d| = sum_beta a_beta(r) d^beta,   F_b = GM sum_alpha (alpha_b + 1) a_{alpha+e_b} T_alpha,
      tau_x = GM sum_alpha [(alpha_z+1) a_{alpha+e_z} T_{alpha+e_y} - (alpha_y+1) a_{alpha+e_y} T_{alpha+e_z}]

  Degree 2 is the MacCullagh torque ``3 GM / |r|^5 (r_B × I r_B)``; degree 4 agrees with the direct
  sum to rounding at flyby distances (the degree-5 term is (|d|/|r|)^3 ≈ 1e-16 of the leading one).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import REDUCTION_FASTMATH, jit, prange
from ..multiindex import MAX_DEGREE, index_table, multi_indices

_TAYLOR_ORDER = MAX_DEGREE + 1
_IDX = index_table(_TAYLOR_ORDER)          # (i, j, k) -> graded position, orders <= 5
_MI = multi_indices(_TAYLOR_ORDER)        # graded position -> (i, j, k)
N_TAYLOR = _MI.shape[0]


@jit
def inverse_distance_taylor(rx, ry, rz, order):
    """Taylor coefficients ``a_beta`` of ``1/|r|`` for all ``|beta| <= order`` (graded order).

    Recursion (e.g. Duan & Krasny 2001), evaluated on the unit vector u = r/|r| and rescaled by
    ``|r|^-(n+1)``::

        n a_beta = -(2n - 1) sum_i u_i a_{beta - e_i} - (n - 1) sum_i a_{beta - 2 e_i}
    """
    idx = _IDX
    mi = _MI
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    u = (rx / rn, ry / rn, rz / rn)
    count = (order + 1) * (order + 2) * (order + 3) // 6
    a = np.zeros(count)
    a[0] = 1.0
    for p in range(1, count):
        i, j, k = mi[p, 0], mi[p, 1], mi[p, 2]
        n = i + j + k
        acc = 0.0
        if i > 0:
            acc -= (2 * n - 1) * u[0] * a[idx[i - 1, j, k]]
        if j > 0:
            acc -= (2 * n - 1) * u[1] * a[idx[i, j - 1, k]]
        if k > 0:
            acc -= (2 * n - 1) * u[2] * a[idx[i, j, k - 1]]
        if n > 1:
            if i > 1:
                acc -= (n - 1) * a[idx[i - 2, j, k]]
            if j > 1:
                acc -= (n - 1) * a[idx[i, j - 2, k]]
            if k > 1:
                acc -= (n - 1) * a[idx[i, j, k - 2]]
        a[p] = acc / n
    # rescale: a_beta(r) = a_beta(u) / |r|^(n+1)
    inv = 1.0 / rn
    scale = inv
    p = 0
    for n in range(order + 1):
        for _ in range((n + 1) * (n + 2) // 2):
            a[p] *= scale
            p += 1
        scale *= inv
    return a


@jit
def force_torque_mass_moments(r_b, T, degree, gm):
    """Force (B, N) and torque (B, N m) from inertia integrals up to ``degree`` (2..4).

    Parameters
    ----------
    r_b : ndarray (3,)
        Earth-centre to body-centre-of-mass vector in B (m).
    T : ndarray (35,)
        Inertia integrals about the centre of mass in B, graded order (kg m^n).
    degree : int
        Highest moment degree kept (0 = point mass, 2 = MacCullagh, 4 = full model).
    gm : float
        Earth's GM (m^3/s^2).
    """
    idx = _IDX
    mi = _MI
    a = inverse_distance_taylor(r_b[0], r_b[1], r_b[2], degree + 1)
    F = np.zeros(3)
    tau = np.zeros(3)
    count = (degree + 1) * (degree + 2) * (degree + 3) // 6
    for p in range(count):
        i, j, k = mi[p, 0], mi[p, 1], mi[p, 2]
        t = T[p]
        if t != 0.0:
            F[0] += (i + 1) * a[idx[i + 1, j, k]] * t
            F[1] += (j + 1) * a[idx[i, j + 1, k]] * t
            F[2] += (k + 1) * a[idx[i, j, k + 1]] * t
        if i + j + k + 1 <= degree:
            # tau = sum_alpha T_{alpha+e_m} (alpha_l+1) a_{alpha+e_l} eps_{c m l}
            ax = (i + 1) * a[idx[i + 1, j, k]]
            ay = (j + 1) * a[idx[i, j + 1, k]]
            az = (k + 1) * a[idx[i, j, k + 1]]
            tx = T[idx[i + 1, j, k]]
            ty = T[idx[i, j + 1, k]]
            tz = T[idx[i, j, k + 1]]
            tau[0] += ty * az - tz * ay
            tau[1] += tz * ax - tx * az
            tau[2] += tx * ay - ty * ax
    for c in range(3):
        F[c] *= gm
        tau[c] *= gm
    return F, tau


N_CHUNKS = 8
"""The cloud is summed in this many fixed chunks (independent of the thread count, so results do
not change with the number of threads)."""


@jit(fastmath=REDUCTION_FASTMATH)
def _direct_sum_chunk(rx, ry, rz, r2, rn, inv_r3, dx, dy, dz, m):
    """S1, S2, S3 (module docstring) summed over the points of the given slices.

    A plain loop over contiguous coordinate arrays so LLVM vectorises it (re-association is
    allowed here and only here; a test bounds the result against an exactly rounded sum)."""
    s1x = 0.0
    s1y = 0.0
    s1z = 0.0
    s2 = 0.0
    s3x = 0.0
    s3y = 0.0
    s3z = 0.0
    for i in range(m.shape[0]):
        x = dx[i]
        y = dy[i]
        z = dz[i]
        e = 2.0 * (rx * x + ry * y + rz * z) + (x * x + y * y + z * z)  # |s|^2 - |r|^2
        ss = r2 + e
        sn = math.sqrt(ss)
        s3 = ss * sn
        inv = 1.0 / ((rn + sn) * s3)
        inv_s3 = (rn + sn) * inv
        # k = 1/|r|^3 - 1/|s|^3 = e (r^2 + |r||s| + s^2) / ((|r|+|s|) |s|^3 |r|^3)
        k = e * (r2 + rn * sn + ss) * inv * inv_r3
        mi = m[i]
        a = mi * inv_s3
        s1x += a * x
        s1y += a * y
        s1z += a * z
        mk = mi * k
        s2 += mk
        s3x += mk * x
        s3y += mk * y
        s3z += mk * z
    return s1x, s1y, s1z, s2, s3x, s3y, s3z


@jit(parallel=True)
def _direct_sum_accumulate(r_b, d, m):
    """Accumulators S1 = sum m d/|s|^3, S2 = sum m k, S3 = sum m k d over the cloud.

    ``d`` is (3, n): coordinate rows, contiguous for vectorisation."""
    rx, ry, rz = r_b[0], r_b[1], r_b[2]
    r2 = rx * rx + ry * ry + rz * rz
    rn = math.sqrt(r2)
    inv_r3 = 1.0 / (r2 * rn)
    n = m.shape[0]
    parts = np.zeros((N_CHUNKS, 7))
    for c in prange(N_CHUNKS):
        lo = c * n // N_CHUNKS
        hi = (c + 1) * n // N_CHUNKS
        acc = _direct_sum_chunk(rx, ry, rz, r2, rn, inv_r3, d[0, lo:hi], d[1, lo:hi],
                                d[2, lo:hi], m[lo:hi])
        for j in range(7):
            parts[c, j] = acc[j]
    tot = np.zeros(7)
    for c in range(N_CHUNKS):
        tot += parts[c]
    return tot[0], tot[1], tot[2], tot[3], tot[4], tot[5], tot[6]


@jit
def force_torque_direct_sum(r_b, d, m, first_moment, total_mass, gm):
    """Force (B, N) and torque (B, N m) by the point-cloud sum (paper Eqs. 1–2).

    Parameters
    ----------
    r_b : ndarray (3,)
        Earth-centre to body-centre-of-mass vector in B (m).
    d : ndarray (3, n)
        Mass-point positions relative to the centre of mass, in B (m), one row per coordinate.
    m : ndarray (n,)
        Point masses (kg).
    first_moment : ndarray (3,)
        ``sum m_i d_i`` (kg m); zero up to rounding, kept so the sum is exact.
    total_mass, gm : float
        Body mass (kg) and Earth's GM (m^3/s^2).

    Notes
    -----
    With ``s_i = r + d_i``: ``F_i = -GM m_i s_i/|s_i|^3`` and
    ``s/|s|^3 = r/|r|^3 + d/|s|^3 - k r`` with ``k = 1/|r|^3 - 1/|s|^3``, so
    ``F = -GM [M r/|r|^3 + S1 - S2 r]``; about the exact centre of mass (``u = S0/M``)
    ``tau = sum (d_i - u) × F_i = GM [(S3 - S2 u) × r + u × S1]``.
    """
    s1x, s1y, s1z, s2, s3x, s3y, s3z = _direct_sum_accumulate(r_b, d, m)
    rx, ry, rz = r_b[0], r_b[1], r_b[2]
    r2 = rx * rx + ry * ry + rz * rz
    inv_r3 = 1.0 / (r2 * math.sqrt(r2))
    F = np.empty(3)
    F[0] = -gm * (total_mass * rx * inv_r3 + s1x - s2 * rx)
    F[1] = -gm * (total_mass * ry * inv_r3 + s1y - s2 * ry)
    F[2] = -gm * (total_mass * rz * inv_r3 + s1z - s2 * rz)
    # Torque about the cloud's exact centre of mass, which sits at first_moment / M from the
    # origin of d (rounding): tau = sum (d_i - S0/M) × F_i. Done naively, the monopole force times
    # that ~1e-14 m lever arm would be ~1e-10 of the tidal torque at 3e8 m.
    ux = first_moment[0] / total_mass
    uy = first_moment[1] / total_mass
    uz = first_moment[2] / total_mass
    wx = s3x - ux * s2
    wy = s3y - uy * s2
    wz = s3z - uz * s2
    tau = np.empty(3)
    tau[0] = gm * (wy * rz - wz * ry + uy * s1z - uz * s1y)
    tau[1] = gm * (wz * rx - wx * rz + uz * s1x - ux * s1z)
    tau[2] = gm * (wx * ry - wy * rx + ux * s1y - uy * s1x)
    return F, tau


def force_torque_direct_sum_numpy(r_n, R, d, m, gm):
    """Straightforward numpy form of Eqs. 1–2 in N (the benchmark baseline and a test oracle).

    ``F = -GM sum m_i s_i/|s_i|^3`` with ``s_i = r_c + R d_i``; ``tau = sum d_i × (R^T F_i)``.
    Returns (F_N, tau_B).
    """
    s = r_n[None, :] + d @ R.T
    Fi = -gm * m[:, None] * s / np.linalg.norm(s, axis=1)[:, None] ** 3
    return Fi.sum(axis=0), np.cross(d, Fi @ R).sum(axis=0)
