"""Density moments in AIME's normalisation (Dinsmore & de Wit 2022, MNRAS 520, 3459; issue 12).

AIME describes the mass distribution by the dimensionless moments (its Sec. 2, App. A)::

    K_lm = a^(2 - l) / I_A  int rho R_lm(r) d^3r,      I_A = int rho r^2 d^3r,

about the centre of mass in the body (principal) frame, with ``a`` a length (AIME: ``a^2`` the
volume mean of ``r^2``; its reference case quotes ``a_A = 1 km``) and ``R_lm`` the regular solid
harmonics. Convention used here, as AIME's own code computes them (its public repository,
``code/density/core.py``: ``rlm = lpmv(m, l, cos theta) / (l + m)! * r^l * exp(i m phi)`` with
scipy's ``lpmv``, which includes the Condon-Shortley phase ``(-1)^m``); the paper's App. A was not
retrievable from the stored copy of arXiv 2210.10754. It reproduces the published K22 = 0.052,
K20 = -0.202 of the reference ellipsoid (tested)::

    R_lm = r^l P_l^m(cos theta) e^{i m phi} / (l + m)!,   with the Condon-Shortley phase,
    real moments: K_lm = Re(...) for m >= 0, K_l,-m = Im(...) for m > 0 (AIME's fit
    parameters are these real and imaginary parts).

Explicitly (x, y, z body coordinates about the centre of mass; odd m carry the phase's sign)::

    R20 = (2 z^2 - x^2 - y^2) / 4     R21 = -x z / 2    R2-1 = -y z / 2
    R22 = (x^2 - y^2) / 8             R2-2 = x y / 4
    R30 = z (2 z^2 - 3 x^2 - 3 y^2) / 12
    R31 = -x (4 z^2 - x^2 - y^2) / 16 R3-1 = -y (4 z^2 - x^2 - y^2) / 16
    R32 = z (x^2 - y^2) / 8           R3-2 = x y z / 4
    R33 = -(x^3 - 3 x y^2) / 48       R3-3 = -(3 x^2 y - y^3) / 48

So a uniform ellipsoid with semi-axes (A, B, C) along (x, y, z) has ``K20 = (2C^2 - A^2 - B^2) /
(4 (A^2 + B^2 + C^2))`` and ``K22 = (A^2 - B^2) / (8 (A^2 + B^2 + C^2))``: AIME's K22 > 0 puts
the long axis on x.

In the project's convention (docs/design.md §5) the moments are the inertia integrals ``T_gamma = int rho
x^gamma`` (graded order of :mod:`flybyinv.core.multiindex`: degree 2 ``200, 110, 101, 020, 011,
002``; degree 3 ``300, 210, 201, 120, 111, 102, 030, 021, 012, 003``); every ``K_lm`` is a fixed
linear form in them divided by ``I_A = T200 + T020 + T002``, so any common scale (``T / Ixx`` as
the estimators use) gives the same ``K``. The seven ``K3m`` are harmonic: they see only the
observable (torque-producing) part of ``T_3`` (:mod:`flybyinv.invert.common.moments3`).
"""

from __future__ import annotations

import numpy as np

from ...core.invert.attitude_batch import T2_FROM_INERTIA

K2_NAMES = ("K22", "K21", "K20", "K2-1", "K2-2")
K3_NAMES = ("K33", "K32", "K31", "K30", "K3-1", "K3-2", "K3-3")

# rows: K2_NAMES; columns: T200, T110, T101, T020, T011, T002
_R2 = np.array([
    [1 / 8, 0, 0, -1 / 8, 0, 0],
    [0, 0, -1 / 2, 0, 0, 0],
    [-1 / 4, 0, 0, -1 / 4, 0, 1 / 2],
    [0, 0, 0, 0, -1 / 2, 0],
    [0, 1 / 4, 0, 0, 0, 0],
])
# rows: K3_NAMES; columns: T300, T210, T201, T120, T111, T102, T030, T021, T012, T003
_R3 = np.array([
    [-1 / 48, 0, 0, 3 / 48, 0, 0, 0, 0, 0, 0],
    [0, 0, 1 / 8, 0, 0, 0, 0, -1 / 8, 0, 0],
    [1 / 16, 0, 0, 1 / 16, 0, -4 / 16, 0, 0, 0, 0],
    [0, 0, -3 / 12, 0, 0, 0, 0, -3 / 12, 0, 2 / 12],
    [0, 1 / 16, 0, 0, 0, 0, 1 / 16, 0, -4 / 16, 0],
    [0, 0, 0, 0, 1 / 4, 0, 0, 0, 0, 0],
    [0, -3 / 48, 0, 0, 0, 0, 1 / 48, 0, 0, 0],
])
_TRACE = np.array([1.0, 0, 0, 1.0, 0, 1.0])


def harmonic_forms() -> tuple[np.ndarray, np.ndarray]:
    """``(R2 (5, 6), R3 (7, 10))``: coefficients of ``R_lm`` on the degree-2/3 monomials."""
    return _R2.copy(), _R3.copy()


def aime_moments(t2, t3, a) -> dict:
    """AIME's ``K_2m`` (5) and ``K_3m`` (7) from inertia integrals about the centre of mass.

    Parameters
    ----------
    t2 : array_like (6,)
        Degree-2 integrals ``T200, T110, T101, T020, T011, T002`` (kg m^2, or any common scale).
    t3 : array_like (10,)
        Degree-3 integrals in graded order (same scale times m).
    a : float
        AIME's length ``a`` (m; its reference case: 1000 m).

    Returns
    -------
    dict with ``K2`` (5,), ``K3`` (7,), ``names2``, ``names3``, ``I_A`` (same scale as ``t2``).
    """
    t2 = np.asarray(t2, dtype=float)
    t3 = np.asarray(t3, dtype=float)
    i_a = float(_TRACE @ t2)
    return {"K2": _R2 @ t2 / i_a, "K3": _R3 @ t3 / (i_a * float(a)), "names2": K2_NAMES,
            "names3": K3_NAMES, "I_A": i_a}


def aime_from_estimate(ratios, m3, a, cov=None) -> dict:
    """AIME moments from the estimators' normalised quantities, with a propagated covariance.

    Parameters
    ----------
    ratios : array_like (5,)
        ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx``.
    m3 : array_like (10,) or None
        ``T3 / Ixx`` (m); None: degree 3 left out.
    a : float
        AIME's length (m).
    cov : array_like (5 + 10, 5 + 10) or (5, 5), optional
        Covariance of ``[ratios, m3]`` (the ``m3`` block in the same ten coordinates).

    Returns
    -------
    dict: ``K`` (12,) = K2 then K3, ``names``, ``covariance`` (12, 12) or None, ``sigma``.
    """
    r = np.asarray(ratios, dtype=float)
    ihat = np.r_[1.0, r]
    t2 = T2_FROM_INERTIA @ ihat
    m = np.zeros(10) if m3 is None else np.asarray(m3, dtype=float)
    out = aime_moments(t2, m, a)
    k = np.r_[out["K2"], out["K3"]]
    # dK = (dN - K dD) / D, N and D linear in (ratios, m3)
    dt2 = T2_FROM_INERTIA[:, 1:]
    i_a = out["I_A"]
    dD = _TRACE @ dt2
    J = np.zeros((12, 15))
    J[:5, :5] = (_R2 @ dt2 - np.outer(out["K2"], dD)) / i_a
    J[5:, :5] = -np.outer(out["K3"], dD) / i_a
    J[5:, 5:] = _R3 / (i_a * float(a))
    res = {"K": k, "names": K2_NAMES + K3_NAMES, "jacobian": J, "covariance": None,
           "sigma": None}
    if cov is not None:
        c = np.asarray(cov, dtype=float)
        Jc = J[:, :c.shape[0]]
        ck = Jc @ c @ Jc.T
        res["covariance"] = ck
        res["sigma"] = np.sqrt(np.clip(np.diag(ck), 0, None))
    return res


def uniform_ellipsoid_k2(semi_axes) -> tuple[float, float]:
    """Closed form ``(K22, K20)`` of a uniform ellipsoid with semi-axes (x, y, z) (m)."""
    A2, B2, C2 = (float(s) ** 2 for s in semi_axes)
    s = A2 + B2 + C2
    return (A2 - B2) / (8 * s), (2 * C2 - A2 - B2) / (4 * s)


# --- AIME's reference case as AIME defines it (issue 18) -------------------------------------
#
# Conventions read from Dinsmore & de Wit (2022), arXiv 2210.10754 (the stored copy of its
# public repository github.com/disruptiveplanets/AIME, ``paper/arxiv/main.tex``) and from the
# fit script of that repository (``code/fit_resolved/fit.py``):
#
# * orientation: z-y-z Euler angles, ``M = Rz(alpha) Ry(beta) Rz(gamma)`` rotating body-fixed
#   vectors into the inertial frame (its Eq. euler-angles, App. A.1); before the encounter the
#   spin lies along body z (the largest moment), so ``alpha0, beta0`` are the pole's azimuth and
#   polar angle and ``gamma0`` the roll about it (its Sec. 2.1 and the "hybrid frame", Sec. 2.4);
# * inertial frame: X from Earth to perigee, Z along the orbit's angular momentum (App. A.1);
# * Earth radius 6370 km (``EARTH_RADIUS = 6370000`` in the fit script), GM 3.986004418e14;
# * reference case (its Sec. 3): perigee 5 R_E, v_inf 6 km/s (e = 3.88), gamma0 = pi/8, 2-minute
#   cadence, sigma_theta = 1e-2 rad, sigma_P/P = 1e-7, 9 h period along X:Y:Z = 1:2:-2,
#   a_A = 1 km, K3m = 0, (K22, K20) = (0.052, -0.202) (asymmetric) or (0, -0.097) (symmetric);
#   the flight starts and ends at D = 10 r_p (Sec. 2.1);
# * likelihood (its Eq. log-likelihood): ``-1/2 sum[theta_i^2 / sigma_theta^2 +
#   ln^2(Omega_i/Omega_i^*) / (sigma_P/P)^2 + 2 ln(Omega_i/Omega_i^*)]`` with ``theta_i`` the whole
#   angle between observed and model spin: each transverse component carries ``sigma_theta``
#   (the noise it draws has ``sigma_theta / sqrt(2)`` per component; flybyinv's default).
#   The ``2 ln`` term (the lognormal's Jacobian, ~1e-7 relative) is left out;
# * fit parameters: gamma0, K22, K20 and the seven real K3m (Re/Im), flat priors, the initial
#   spin known (Sec. 2.3); MCMC with emcee, converged at 100 autocorrelation times.
# Not found in that material: numerical Fisher widths (the paper shows them only as figures)
# and the forward run's periods and pole change; see docs/aime.md.

R_EARTH_AIME = 6370.0e3
"""Earth's radius in AIME's code (m): ``EARTH_RADIUS = 6370000``."""

AIME_CASES = {
    "asymmetric": {"K22": 0.052, "K20": -0.202, "semi_axes": (1839.0, 1140.0, 565.0)},
    "symmetric": {"K22": 0.0, "K20": -0.097, "semi_axes": (1411.0, 1411.0, 1008.0)},
}
"""AIME's two reference bodies (its Sec. 3): published ``(K22, K20)``, ``a_A = 1 km``, K3m = 0,
and the uniform ellipsoids it quotes for them (long axis on x for K22 > 0)."""

AIME_K3_ORDER = ("ReK33", "ImK33", "ReK32", "ImK32", "ReK31", "ImK31", "K30")
"""AIME's names of the seven real degree-3 parameters; ``ImK3m`` is flybyinv's ``K3-m``."""
_K3_PERM = np.array([K3_NAMES.index(n) for n in
                     ("K33", "K3-3", "K32", "K3-2", "K31", "K3-1", "K30")])


def ratios_from_k2(k22, k20) -> np.ndarray:
    """``[Iyy, Izz] / Ixx`` of AIME's principal moments (its Eq. moi:
    ``I_x, I_y, I_z = 2/3 I_A (1 + K20 -/+ 6 K22), 2/3 I_A (1 - 2 K20)``)."""
    d = 1.0 + k20 - 6.0 * k22
    return np.array([(1.0 + k20 + 6.0 * k22) / d, (1.0 - 2.0 * k20) / d])


def k2_from_ratios(ratios) -> tuple[float, float]:
    """Inverse of :func:`ratios_from_k2`: ``(K22, K20)`` from ``[Iyy, Izz] / Ixx``."""
    ry, rz = (float(x) for x in ratios)
    s = 1.0 + ry + rz                      # (I_x + I_y + I_z) / I_x = 2 I_A / I_x
    return (ry - 1.0) / (4.0 * s), (1.0 + ry - 2.0 * rz) / (2.0 * s)


_K3_MATRIX = []


def _k3_matrix() -> np.ndarray:
    """``R3 B3`` (7, 7) in AIME's order (computed once: ``observable_basis`` is an SVD)."""
    if not _K3_MATRIX:
        from . import moments3 as M3

        _K3_MATRIX.append(_R3[_K3_PERM] @ M3.observable_basis())
    return _K3_MATRIX[0]


def u_from_k3(k3_aime, k22, k20, a) -> np.ndarray:
    """Observable degree-3 moments ``u = B3^T T3 / Ixx`` (m; :mod:`.moments3`) from AIME's seven
    real ``K3m`` (order :data:`AIME_K3_ORDER`), ``K22``, ``K20`` and its length ``a`` (m).

    ``K3 = R3 T3 / (I_A a)`` and ``I_A / Ixx = 3 / (2 (1 + K20 - 6 K22))`` (AIME's Eq. moi)."""
    scale = 1.5 / (1.0 + k20 - 6.0 * k22) * float(a)
    return np.linalg.solve(_k3_matrix(), np.asarray(k3_aime, dtype=float)) * scale


def k3_from_u(u, k22, k20, a) -> np.ndarray:
    """Inverse of :func:`u_from_k3` (AIME's order)."""
    scale = 1.5 / (1.0 + k20 - 6.0 * k22) * float(a)
    return _k3_matrix() @ np.asarray(u, dtype=float) / scale


def aime_attitude(spin_n, gamma) -> np.ndarray:
    """Scalar-first q (B -> N) of AIME's convention: ``M = Rz(alpha) Ry(beta) Rz(gamma)`` with
    body z along ``spin_n`` (``alpha``, ``beta`` its azimuth and polar angle in N)."""
    from scipy.spatial.transform import Rotation

    s = np.asarray(spin_n, dtype=float) / np.linalg.norm(spin_n)
    alpha, beta = float(np.arctan2(s[1], s[0])), float(np.arccos(np.clip(s[2], -1.0, 1.0)))
    xyzw = Rotation.from_euler("ZYZ", [alpha, beta, float(gamma)]).as_quat()
    return np.r_[xyzw[3], xyzw[:3]]


def aime_gamma(q) -> float:
    """AIME's ``gamma`` (rad, (-pi, pi]): the third z-y-z Euler angle of q (B -> N)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q, dtype=float)
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]])
    import warnings

    with warnings.catch_warnings():   # gimbal lock (pole along Z) is reported by scipy only
        warnings.simplefilter("ignore", UserWarning)
        return float(R.as_euler("ZYZ")[2])
