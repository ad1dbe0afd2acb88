"""Figures of the paper's reproduction (matplotlib only; figures are drawn from result values,
never recomputed). Every function returns a ``Figure``; :func:`save_figure` writes PNG and PDF."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; safe on machines without a display
import matplotlib.pyplot as plt
import numpy as np

_LABELS = {"Iyy/Ixx": r"$I_{yy}/I_{xx}$", "Izz/Ixx": r"$I_{zz}/I_{xx}$",
           "Ixy/Ixx": r"$I_{xy}/I_{xx}$", "Ixz/Ixx": r"$I_{xz}/I_{xx}$",
           "Iyz/Ixx": r"$I_{yz}/I_{xx}$", "rho_x": r"$\rho_x$ (m)", "rho_y": r"$\rho_y$ (m)",
           "rho_z": r"$\rho_z$ (m)"}


def save_figure(fig, path_stem: str | Path) -> list[Path]:
    """Write ``<stem>.png`` (150 dpi) and ``<stem>.pdf``; close the figure; return the paths."""
    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def convergence_figure(estimate, title: str):
    """Global-best parameters and fitness versus PSO iteration (paper Figs. 2–5, 8, 9).

    One panel per parameter (true value as a red dashed line when known) and one for the fitness
    on a log scale.
    """
    hx = np.asarray(estimate.history_x)
    hf = np.asarray(estimate.history_f)
    n = hx.shape[1]
    ncol = 3
    nrow = int(np.ceil((n + 1) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.0 * nrow), squeeze=False)
    it = np.arange(hx.shape[0])
    for k in range(n):
        ax = axes.flat[k]
        ax.plot(it, hx[:, k], color="tab:blue", lw=1.2, label="global best")
        if estimate.truth is not None:
            ax.axhline(estimate.truth[k], color="tab:red", ls="--", lw=1.0, label="true value")
        ax.set_xlabel("iteration")
        ax.set_ylabel(_LABELS.get(estimate.names[k], estimate.names[k]))
        ax.set_title(f"({chr(97 + k)})", loc="left", fontsize=9)
        if k == 0:
            ax.legend(fontsize=8)
    ax = axes.flat[n]
    positive = hf[hf > 0]
    ax.semilogy(it, np.where(hf > 0, hf, positive.min() if positive.size else 1.0),
                color="k", lw=1.2)
    ax.set_xlabel("iteration")
    ax.set_ylabel("fitness (global best)")
    ax.set_title(f"({chr(97 + n)})", loc="left", fontsize=9)
    for ax in list(axes.flat)[n + 1:]:
        ax.set_visible(False)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def shape_figure(vertices: np.ndarray, faces: np.ndarray, com_offset=None,
                 title: str = "Shape and reference point"):
    """The shape mesh in B with its reference point (origin, red) — paper Fig. 6 — and the
    centre of mass of the uniform body (black cross) when given. Vertices in m."""
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_trisurf(vertices[:, 0], vertices[:, 1], vertices[:, 2], triangles=faces,
                    color="0.75", edgecolor="0.45", linewidth=0.1, alpha=0.55)
    ax.scatter([0], [0], [0], color="red", s=40, label="reference point (origin of B)",
               depthshade=False)
    if com_offset is not None:
        c = np.asarray(com_offset)
        ax.scatter([c[0]], [c[1]], [c[2]], color="k", marker="x", s=50,
                   label="centre of mass", depthshade=False)
    _equal_3d(ax, vertices)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title)
    return fig


def mass_distribution_figure(bodies: list[tuple[str, object]], max_points: int = 6000,
                             title: str = "Mass distribution models"):
    """Mass points coloured by point mass, one column per model (paper Fig. 7): a 3-D view (top)
    and the lattice layer nearest the centre of mass (bottom), which shows the voids and the
    density contrast. ``bodies`` is a list of ``(label, MassModel)``."""
    n = len(bodies)
    fig = plt.figure(figsize=(4.6 * n, 8.0))
    masses = np.concatenate([np.asarray(b.masses) for _, b in bodies])
    vmin, vmax = masses.min(), masses.max()
    for k, (label, body) in enumerate(bodies):
        pts, m = np.asarray(body.points), np.asarray(body.masses)
        step = max(1, pts.shape[0] // max_points)
        ax = fig.add_subplot(2, n, k + 1, projection="3d")
        sc = ax.scatter(pts[::step, 0], pts[::step, 1], pts[::step, 2], c=m[::step], s=2,
                        cmap="viridis", vmin=vmin, vmax=vmax)
        _equal_3d(ax, pts)
        ax.set_title(f"({chr(97 + k)}) {label}")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax2 = fig.add_subplot(2, n, n + k + 1)
        layers = np.unique(pts[:, 2])
        zc = layers[np.argmin(np.abs(layers - body.com_offset[2]))]  # lattice layer nearest COM
        sl = np.abs(pts[:, 2] - zc) <= 1e-9 * max(1.0, abs(zc))
        xs, ix = np.unique(pts[sl, 0], return_inverse=True)
        ys, iy = np.unique(pts[sl, 1], return_inverse=True)
        grid = np.full((ys.size, xs.size), np.nan)
        grid[iy, ix] = m[sl]
        hx = xs[1] - xs[0] if xs.size > 1 else 1.0
        hy = ys[1] - ys[0] if ys.size > 1 else 1.0
        ax2.imshow(grid, origin="lower", cmap="viridis", vmin=vmin, vmax=vmax,
                   extent=(xs[0] - hx / 2, xs[-1] + hx / 2, ys[0] - hy / 2, ys[-1] + hy / 2),
                   interpolation="nearest")
        ax2.plot([0], [0], "r.", ms=8)
        ax2.set_aspect("equal")
        ax2.set_xlabel("x (m)")
        ax2.set_ylabel("y (m)")
        ax2.set_title(f"slice z = {zc:.1f} m", fontsize=9)
    fig.subplots_adjust(right=0.86)
    fig.colorbar(sc, cax=fig.add_axes([0.9, 0.3, 0.015, 0.4]), label="point mass (kg)")
    fig.suptitle(title)
    return fig


def _equal_3d(ax, pts):
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo).max()
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
