"""Corner plots of sampled posteriors beside their Gaussian (issue 18 item 3).

Hand-written with matplotlib (no ``corner`` package needed): on the diagonal each parameter's
sampled marginal (histogram, density-normalised) with the Gaussian's ``N(x0_i, C_ii)`` curve; below
it every pair's samples (a seeded subsample of at most ``max_points``) with the Gaussian's 1- and
2-sigma ellipses of the pair's 2 x 2 block. Axes in units of the Gaussian sigma about ``x0``
(``(x - x0) / sigma``) so parameters of any scale share one plot; the title of each diagonal
panel gives the sampled std / sigma. Written as PNG + PDF (:func:`flybyinv.report.figures.
save_figure`). :func:`gaussian_statement` turns :meth:`Posterior.compare_gaussian` into the
sentence the report prints: where the sampled and the Gaussian posteriors differ, and by what.
"""

from __future__ import annotations

import math

import numpy as np

from .figures import plt, save_figure


def corner_figure(samples, names, x0, cov, path_stem, *, title=None, max_points=3000, seed=0,
                  bins=40):
    """Draw and write the corner plot; returns the written paths (PNG, PDF).

    Parameters
    ----------
    samples : (n, d) array
        Equal-weight posterior samples.
    names : sequence of str
    x0, cov : (d,), (d, d)
        The Gaussian (least-squares solution and covariance) drawn beside the samples.
    path_stem : str or Path
        Output path without suffix.
    max_points, seed : int
        Scatter subsample (seeded) per pair panel.
    """
    s = np.asarray(samples, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    cov = np.asarray(cov, dtype=float)
    d = s.shape[1]
    if s.ndim != 2 or x0.shape != (d,) or cov.shape != (d, d) or len(names) != d:
        raise ValueError(f"`samples` (n, d), `x0` (d,), `cov` (d, d) and `names` (d) must agree,"
                         f" got {s.shape}, {x0.shape}, {cov.shape}, {len(names)}")
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    sig = np.where(sig > 0, sig, 1.0)
    z = (s - x0) / sig
    corr = cov / np.outer(sig, sig)
    gen = np.random.default_rng(seed)
    pick = gen.choice(z.shape[0], size=min(max_points, z.shape[0]), replace=False)
    size = max(1.6 * d, 4.0)
    fig, axes = plt.subplots(d, d, figsize=(size, size), squeeze=False)
    lim = max(4.0, float(np.nanpercentile(np.abs(z), 99.5)) * 1.1)
    grid = np.linspace(-lim, lim, 200)
    th = np.linspace(0, 2 * math.pi, 100)
    for i in range(d):
        for j in range(d):
            ax = axes[i, j]
            if j > i:
                ax.axis("off")
                continue
            if i == j:
                ax.hist(z[:, i], bins=bins, range=(-lim, lim), density=True, color="0.6")
                ax.plot(grid, np.exp(-0.5 * grid ** 2) / math.sqrt(2 * math.pi), "C3", lw=1)
                ax.set_title(f"{names[i]}: std/sigma {np.std(z[:, i]):.3g}", fontsize=7)
                ax.set_yticks([])
            else:
                ax.plot(z[pick, j], z[pick, i], ".", ms=1, color="0.3", alpha=0.4)
                c2 = np.array([[1.0, corr[i, j]], [corr[i, j], 1.0]])
                w, V = np.linalg.eigh(c2)
                circ = np.stack([np.cos(th), np.sin(th)])
                for k in (1, 2):
                    e = V @ (np.sqrt(np.clip(w, 0, None))[:, None] * circ) * k
                    ax.plot(e[1], e[0], "C3", lw=0.8)
                ax.set_ylim(-lim, lim)
            ax.set_xlim(-lim, lim)
            ax.tick_params(labelsize=6)
            if i == d - 1:
                ax.set_xlabel(f"({names[j]} - x0)/sigma", fontsize=7)
            else:
                ax.set_xticklabels([])
            if j == 0 and i > 0:
                ax.set_ylabel(f"({names[i]} - x0)/sigma", fontsize=7)
            elif j > 0:
                ax.set_yticklabels([])
    fig.suptitle(title or "sampled posterior (grey) and the Gaussian (red: N(x0, C), 1 and "
                 "2 sigma)", fontsize=8)
    paths = save_figure(fig, path_stem)
    plt.close(fig)
    return paths


def gaussian_statement(cmp: dict, converged: bool = True) -> str:
    """One sentence from :meth:`Posterior.compare_gaussian`'s result: where they differ
    (prefixed by a warning when the chain has not ``converged``: its spread and n_eff are then
    not yet the posterior's)."""
    if not converged:
        return ("The sampler has NOT converged: the comparison below is of an unconverged "
                "chain and says nothing yet about the posterior. " + gaussian_statement(cmp))
    names = list(cmp["names"])
    bad = [i for i, b in enumerate(cmp["differs"]) if b]
    n = cmp["n_sigma"]
    if not bad:
        return (f"The sampled posterior agrees with the Gaussian in every parameter (std ratio, "
                f"shift, skewness, kurtosis all within {n:g} of their sampling uncertainty).")
    parts = []
    for i in bad:
        parts.append(f"{names[i]} (std/sigma {cmp['ratio_std'][i]:.3g} +- "
                     f"{cmp['ratio_std_unc'][i]:.2g}, shift {cmp['shift_sigma'][i]:+.2g} sigma, "
                     f"skewness {cmp['skewness'][i]:+.2g} +- {cmp['skewness_unc']:.2g}, excess "
                     f"kurtosis {cmp['excess_kurtosis'][i]:+.2g} +- "
                     f"{cmp['excess_kurtosis_unc']:.2g})")
    return (f"The sampled and Gaussian posteriors differ (beyond {n:g} sampling sigma) in "
            + "; ".join(parts) + ": use the samples there, not the ellipse.")
