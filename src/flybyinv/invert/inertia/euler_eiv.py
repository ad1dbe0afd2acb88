"""Errors-in-variables (EIV) bias of the paper's Euler-residual minimiser (Sec. 2.4.1, Eq. 12).

The paper's fitness is ``F(theta) = sum_k |A_k p|^2``, ``p = [theta; 1]`` with the five ratios
``theta`` and ``Ixx = 1`` (:mod:`~flybyinv.invert.inertia.euler_pso`; the PSO converges to its
minimiser, ``search="exact"`` computes it). The rows ``A_k`` are built from the data: omega_dot
(differentiated), omega (gyroscopic term) and r_B (torque). Noise makes them ``A_k = Abar_k +
dA_k``; at the true ratios ``Abar_k pbar = 0`` (up to the noise-free model floor). Expanding
the minimiser ``theta_hat = -(A_theta^T A_theta)^-1 A_theta^T a_xx`` to second order in the
noise::

    theta_hat - theta = -H^-1 sum_k Abar_theta,k^T dA_k pbar
                        -H^-1 sum_k dA_theta,k^T dA_k pbar  + O(noise^2 / n),
    H = sum_k Abar_theta,k^T Abar_theta,k.

The first term has zero mean; the second does not, because the same noise sits in the columns
and in the residual (errors in variables). Its mean is the bias (**EIV-1**)::

    b = E[theta_hat] - theta = -H^-1 g,     g_j = sum_k E[(dA_k e_j)^T (dA_k pbar)].

Derivative term (**EIV-2**). A reading differentiates by a linear filter, ``omega_dot_k =
sum_m d_m omega_{k+m} / h`` (stencil of step ``k h``, optionally on Savitzky-Golay-smoothed
omega: :func:`~flybyinv.invert.common.stencil.derivative_kernel`). With omega noise
``d omega_k = sum_l g_l z_{k+l}``, ``z ~ N(0, Sigma)`` (the data's noise law,
:func:`~flybyinv.observe.noise.omega_noise_kernel`; ``g = [1]`` for white noise), the omega_dot
error is ``sum_p (d*g)_p z_{k+p} / h`` with covariance ``S_k = sum_p (d*g)_p^2 Sigma_{k+p} /
h^2``. Column ``j`` of ``dA_k`` from it is ``E_j d omega_dot_k`` (``E_j`` the symmetric basis
tensor of ratio j) and ``dA_k pbar = Ibar d omega_dot_k``, so ``g_j = sum_k tr(E_j Ibar S_k)``.
For the docs/design.md §9 law (each component sigma_k = level |omega_k|, ``Sigma_k = sigma_k^2 E``)
this is (**EIV-3**)::

    b = -(sum_m d_m^2 / h^2) H^-1 t sum_k sigma_k^2,    t = [Iyy, Izz, 2 Ixy, 2 Ixz, 2 Iyz],

i.e. ``E[|d omega_dot|^2] ~ sigma_omega^2 sum d^2 / h^2`` through the normal equations: it
falls as ``1 / k^2`` with the step (``sum d^2 = sum c^2 / k^2`` for the spaced stencil), with
the omega variance (1/3 of it for the vector-norm law) and with smoothing (a smaller
``sum d^2``).

All orders of the linear errors (**EIV-4**). The noise also adds to the normal matrix,
``E[A_theta^T A_theta] = H + G`` with ``G_ij = sum_k E[(dA_k e_i)^T (dA_k e_j)]`` (``=
sum_k tr(E_i E_j S_k)`` from the derivative). Since the errors enter the rows linearly, the
minimiser tends for many samples to ``theta + b`` with (the classical attenuation form)::

    b = -(H + G)^-1 g,

of which EIV-1 is the first order; they differ by about ``|H^-1 G|`` of ``b`` (4 % for the
paper's 5 s stencil on its window, where the measured bias agrees with EIV-4 and misses EIV-1
by ~15 standard errors over 40 draws). ``G`` holds the same gyroscopic and cross terms.

Gyroscopic term. omega (smoothed with the weights ``s``) enters ``omega × I omega``;
``d(omega × E_j omega) = Gamma_j d omega``, ``Gamma_j = [omega]× E_j - [E_j omega]×``, adding
``tr(Gamma_j^T Gammabar S_w,k)`` with ``S_w,k = sum_p (s*g)_p^2 Sigma_{k+p}``: (|omega| h)^2
~ 1e-7 of the derivative term at the paper's cadence. The cross terms between the omega_dot
and omega errors vanish when ``Sigma`` is constant over the filter (``d*g`` and ``s*g`` are one
symmetric, one antisymmetric); they are computed anyway.

Left out: attitude and position noise in the torque columns (relative order ``sigma_att^2`` ~
1e-8 at baseline), the mean of ``d omega × I d omega`` (zero for isotropic ``Sigma``; relative
~ level^2 otherwise), terms ``O(b^2)`` (a few % of ``b`` where ``|b|`` is a few % of the ratio)
and ``O(1/n)``. Valid while ``b`` is small: for omega derived from the noisy attitude (sigma ~
25 % of |omega|) the expansion does not hold and the prediction is only an order of magnitude.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...body.mass_model import inertia_from_ratios
from ...core.invert.euler import euler_design_matrix
from ...errors import EstimationError
from ...observe.noise import NoiseModel, omega_noise_kernel
from ..common.segments import has_gaps
from ..common.stencil import derivative_kernel
from ..common.validate import inertia_truth, observation_window, resolve_gm, stencil_spacing
from ..common.wls import skew
from .euler_pso import prepare

VALID_SHARE = 0.3
"""Largest ``noise_share`` at which :class:`EivPrediction` is called a prediction."""
_BASIS = ((1, 1), (2, 2), (0, 1), (0, 2), (1, 2))  # E_j of the ratios Iyy, Izz, Ixy, Ixz, Iyz


def _basis(j: int) -> np.ndarray:
    a, b = _BASIS[j]
    E = np.zeros((3, 3))
    E[a, b] = E[b, a] = 1.0
    return E


@dataclass(frozen=True)
class EivPrediction:
    """EIV bias of the ratios (estimate - truth, dimensionless; module docstring).

    ``bias``: the large-sample value ``-(H + G)^-1 g`` (EIV-4); ``first_order``: ``-H^-1 g``
    (EIV-1), the sum of ``derivative`` (EIV-2), ``gyroscopic`` and ``cross``; ``noise_share``:
    the spectral radius of ``H^-1 G``, the noise's share of the normal matrix (the two agree to
    about this fraction; above ~0.3 neither is a prediction, :data:`VALID_SHARE`);
    ``relative`` is ``bias / |truth|``; ``gain2`` is ``sum d_m^2 / h^2`` (1/s^2) of the
    reading, ``omega_dot_sigma`` the RMS 1-sigma per component of the omega_dot error
    (rad/s^2), ``n_samples`` the rows used."""

    bias: np.ndarray
    first_order: np.ndarray
    noise_share: float
    derivative: np.ndarray
    gyroscopic: np.ndarray
    cross: np.ndarray
    relative: np.ndarray
    truth: np.ndarray
    gain2: float
    omega_dot_sigma: float
    n_samples: int
    reading: dict

    def to_dict(self) -> dict:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v)
                for k, v in self.__dict__.items()}


def _moving_sum(Sigma, weights, index, n):
    """``sum_p w_p Sigma[index + p]`` (p centred on the weights), ends clipped: (m, 3, 3)."""
    half = weights.size // 2
    out = np.zeros((index.size, 3, 3))
    for p, w in zip(range(-half, half + 1), weights):
        if w != 0.0:
            out += w * Sigma[np.clip(index + p, 0, n - 1)]
    return out


def predicted_eiv_bias(obs, truth, noise: NoiseModel, *, window=None, gm=None, order: int = 4,
                       diff_step=None, savgol_window=None, savgol_order: int = 3,
                       com_offset=None) -> EivPrediction:
    """Predicted EIV bias of the paper's minimiser for a reading and a noise law (EIV-1..3).

    Parameters
    ----------
    obs : Observations
        *Noise-free* observations (the truth at the cadence): the design ``Abar`` and the
        noise law's sigmas are evaluated on them.
    truth : MassModel, (3, 3) tensor or (5,) ratios
        The true inertia (``Ibar``).
    noise : NoiseModel
        The noise law of the noisy data the bias is predicted for (its omega level and
        ``angular_velocity_law``; attitude for "from-attitude").
    window, gm, order, diff_step, savgol_window, savgol_order, com_offset
        As ``invert_inertia(method="paper-pso")``: the reading.

    Returns
    -------
    EivPrediction

    Raises
    ------
    EstimationError
        The window has gaps (the prediction is for one uniform arc), or a bad reading.
    """
    win = observation_window(obs, window)
    if has_gaps(win.t):
        raise EstimationError("predicted_eiv_bias: the window has gaps; predict each pass")
    ratios = inertia_truth(truth)
    gm, _ = resolve_gm(gm, obs)
    spacing = stencil_spacing(win, diff_step)
    omega, omega_dot, r_b, index, h = prepare(win, order=order, com_offset=com_offset,
                                              spacing=spacing, savgol_window=savgol_window,
                                              savgol_order=savgol_order)
    A = euler_design_matrix(omega, omega_dot, r_b, float(gm))[:, :, 1:]  # drop Ixx: (m, 3, 5)
    H = np.einsum("kai,kaj->ij", A, A)
    I0 = inertia_from_ratios(ratios)
    _, d, s = derivative_kernel(order, spacing, savgol_window, savgol_order)
    g_kernel, Sigma = omega_noise_kernel(noise, win.omega, win.t)
    dg, sg = np.convolve(d, g_kernel), np.convolve(s, g_kernel)
    n = win.t.size
    S = _moving_sum(Sigma, dg * dg, index, n) / h ** 2      # Cov(d omega_dot_k)
    Sw = _moving_sum(Sigma, sg * sg, index, n)               # Cov(d omega~_k)
    C = _moving_sum(Sigma, dg * sg, index, n) / h            # E[d omega_dot_k d omega~_k^T]
    w_sk = skew(omega)                                       # [omega]x, (m, 3, 3)
    gam0 = -skew(omega @ I0.T) + w_sk @ I0                   # Gammabar_k
    parts = np.zeros((3, 5))
    G = np.zeros((5, 5))                 # E[dA_theta^T dA_theta] (EIV-4)
    gams = []
    for j in range(5):
        E = _basis(j)
        gam_j = -skew(omega @ E.T) + w_sk @ E
        gams.append(gam_j)
        parts[0, j] = np.einsum("ab,kba->", E @ I0, S)                      # tr(E_j I S)
        parts[1, j] = np.einsum("kab,kac,kcb->", gam_j, gam0, Sw)           # tr(G_j^T G S_w)
        parts[2, j] = (np.einsum("ab,kbc,kac->", E, gam0, C)                # tr(E_j G C^T)
                       + np.einsum("kba,bc,kca->", gam_j, I0, C))           # tr(G_j^T I C)
    for i in range(5):
        Ei = _basis(i)
        for j in range(i, 5):
            Ej = _basis(j)
            G[i, j] = G[j, i] = (np.einsum("ab,kba->", Ei @ Ej, S)
                                 + np.einsum("kab,kac,kcb->", gams[i], gams[j], Sw)
                                 + np.einsum("ab,kbc,kac->", Ei, gams[j], C)
                                 + np.einsum("kba,bc,kca->", gams[i], Ej, C))
    Hinv = np.linalg.inv(H)
    der, gyro, cross = (-(Hinv @ parts[i]) for i in range(3))
    first = der + gyro + cross
    bias = -np.linalg.solve(H + G, parts.sum(axis=0))
    share = float(np.max(np.abs(np.linalg.eigvals(Hinv @ G))))
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = bias / np.abs(ratios)
    return EivPrediction(
        bias=bias, first_order=first, noise_share=share, derivative=der, gyroscopic=gyro, cross=cross, relative=rel, truth=ratios,
        gain2=float(np.sum(d * d) / h ** 2),
        omega_dot_sigma=float(np.sqrt(np.mean(np.trace(S, axis1=1, axis2=2) / 3.0))),
        n_samples=int(omega.shape[0]),
        reading={"order": order, "diff_step_s": spacing * h, "savgol_window": savgol_window,
                 "savgol_order": None if savgol_window is None else savgol_order,
                 "angular_velocity_law": noise.angular_velocity_law,
                 "angular_velocity": noise.angular_velocity, "attitude": noise.attitude})
