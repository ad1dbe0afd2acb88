"""Shape-model uncertainty as a model-error covariance of the predicted moments.

A hypothesis predicts moments *in a given shape*; a shape error mimics an interior change
(``python -m flybyinv.studies.interior_shape``: stretching the built-in shape by 1e-7
relative, 17 um, already excludes the true homogeneous hypothesis at 24 sigma at baseline flyby
noise). A real shape model is good to metres, so the test must carry that error. Here the
surface is perturbed by smooth random radial displacements
``delta(u) = g0 + g . u + u^T G u`` (``u`` the unit vector from the centroid;
``g0``, ``g``, symmetric ``G`` standard normal; scaled so the RMS displacement over the
vertices is ``sigma_m``), the uniform-density moments of each perturbed shape are computed
exactly, and their sample covariance over ``n_draws`` draws is the model-error covariance added
to the data's (:meth:`MomentData.with_model_error`). Degree <= 2 perturbations are the ones the
moments to degree 3 are most sensitive to; finer surface noise averages out.
"""

from __future__ import annotations

import numpy as np

from ..body.polyhedron import mesh_moments
from ..errors import InteriorError
from .data import MomentData, predict_blocks


def shape_error_covariance(ctx, blocks, sigma_m: float, *, n_draws: int = 200,
                           rng=0) -> np.ndarray:
    """Covariance (k, k) of the predicted ``blocks`` under smooth random shape errors of RMS
    ``sigma_m`` (m) (module docstring); seeded by ``rng``.

    Raises
    ------
    InteriorError
        ``sigma_m`` not finite and >= 0, or ``n_draws`` < 20.
    """
    s = float(sigma_m)
    if not (np.isfinite(s) and s >= 0):
        raise InteriorError(f"`sigma_m` (shape error, m) must be finite and >= 0, got {sigma_m!r}")
    if int(n_draws) < 20:
        raise InteriorError(f"`n_draws` must be >= 20 for a covariance, got {n_draws!r}")
    k = sum({"offset": 3, "ratios": 5, "moments3": 7}[b] for b in blocks)
    if s == 0:
        return np.zeros((k, k))
    gen = np.random.default_rng(rng)
    v = np.asarray(ctx.vertices, float)
    d = v - ctx.centroid
    u = d / np.linalg.norm(d, axis=1)[:, None]
    quad = np.stack([u[:, i] * u[:, j] for i in range(3) for j in range(i, 3)], axis=1)
    basis = np.column_stack([np.ones(len(u)), u, quad])          # (n, 10)
    base = predict_blocks(ctx.raw, blocks)
    out = np.empty((int(n_draws), k))
    for t in range(int(n_draws)):
        delta = basis @ gen.normal(size=basis.shape[1])
        delta *= s / np.sqrt(np.mean(delta ** 2))
        raw = mesh_moments(v + delta[:, None] * u, ctx.faces, degree=3)
        out[t] = predict_blocks(raw, blocks) - base
    return np.cov(out, rowvar=False)


def with_shape_error(data: MomentData, ctx, sigma_m: float, *, n_draws: int = 200,
                     rng=0) -> MomentData:
    """``data`` with the shape-error covariance of :func:`shape_error_covariance` added."""
    extra = shape_error_covariance(ctx, data.blocks, sigma_m, n_draws=n_draws, rng=rng)
    return MomentData(data.blocks, data.y, data.covariance + extra,
                      source=f"{data.source} + shape error {sigma_m:g} m",
                      meta={**data.meta, "shape_sigma_m": float(sigma_m)})
