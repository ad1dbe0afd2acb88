"""Figures of a noise campaign (paper Figs. 10–12, calibration, required-accuracy map).

Drawing only: every function takes a :class:`~flybyinv.campaign.analysis.CampaignSummary` (or
parts of it) and returns a matplotlib ``Figure`` (save with
:func:`flybyinv.report.figures.save_figure`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MaxNLocator

from .figures import _LABELS, plt

SOURCE_LABELS = {"position": "position", "velocity": "velocity", "attitude": "attitude",
                 "angular_velocity": "ang. velocity"}


def histogram_figure(summary, s: int, c: int, params: tuple, title: str):
    """Fig. 10: per-parameter histograms of the estimates with the fitted normal, the truth,
    the mean and the 68 % interval; one panel row per estimator (same draws)."""
    ests = [e["name"] for e in summary.campaign["estimators"]
            if (s, c, e["name"]) in summary.samples
            and params[0] in summary.samples[(s, c, e["name"])]]
    fig, axes = plt.subplots(len(ests), len(params), figsize=(3.0 * len(params),
                                                              2.4 * max(len(ests), 1)),
                             squeeze=False)
    for i, e in enumerate(ests):
        for j, p in enumerate(params):
            ax = axes[i, j]
            d = summary.samples[(s, c, e)][p]
            x, truth = d["x"], float(d["truth"][0]) if d["truth"].size else np.nan
            if x.size == 0:
                ax.text(0.5, 0.5, "no trusted draw", ha="center", transform=ax.transAxes)
                continue
            # drawn as deviations from the truth in a power of ten named in the axis label: no
            # offset notation ("1e-5+1.3658"), short tick labels that cannot overlap
            ref = truth if np.isfinite(truth) else float(np.mean(x))
            scale = _decade(x - ref)
            d = (x - ref) / scale
            ax.hist(d, bins=max(5, int(np.sqrt(d.size)) + 1), density=True, color="tab:blue",
                    alpha=0.6)
            mu, sd = float(np.mean(d)), float(np.std(d, ddof=1)) if d.size > 1 else 0.0
            lo, hi = np.percentile(d, [16, 84])
            ax.axvspan(lo, hi, color="gold", alpha=0.3, label="68 % interval")
            if sd > 0:
                g = np.linspace(mu - 4 * sd, mu + 4 * sd, 200)
                ax.plot(g, np.exp(-0.5 * ((g - mu) / sd) ** 2) / (sd * np.sqrt(2 * np.pi)),
                        "r-", lw=1.2, label="fitted normal")
            if np.isfinite(truth):
                ax.axvline(0.0, color="green", lw=1.5, label="truth")
            ax.axvline(mu, color="k", ls="--", lw=1.0, label="mean")
            ax.ticklabel_format(axis="both", style="plain", useOffset=False)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(4))
            ax.tick_params(labelsize=7)
            name = _LABELS.get(p, p)
            ax.set_xlabel(f"{p} − {'truth' if np.isfinite(truth) else 'mean'} {ref:.6g}"
                          + (f"  (×{scale:.0e})" if scale != 1.0 else ""), fontsize=7)
            if i == 0:
                ax.set_title(name, fontsize=9)
            ax.set_ylabel(f"{e}\nprobability density" if j == 0 else "probability density",
                          fontsize=8 if j == 0 else 7)
    handles = [h for ax in axes.ravel() for h in ax.get_legend_handles_labels()[0]]
    if handles:
        h, lab = next(ax.get_legend_handles_labels() for ax in axes.ravel()
                      if ax.get_legend_handles_labels()[0])
        axes[0, -1].legend(h, lab, fontsize=6, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def _decade(values) -> float:
    """The power of ten that brings the spread of ``values`` to 1-1000 (1 for an empty or
    zero spread), for axes read without offset notation."""
    spread = float(np.max(np.abs(values))) if np.size(values) else 0.0
    if not np.isfinite(spread) or spread == 0.0:
        return 1.0
    return float(10.0 ** (3 * np.floor(np.log10(spread) / 3)))


def sensitivity_figure(panels: list, params: tuple, title: str, value_label: str):
    """Figs. 11–12: heatmaps of the error with noise in one source at a time.

    ``panels``: list of ``(row label, column label, sources, matrix)`` with ``matrix`` of shape
    (len(sources), len(params)) (NaN = not run); rows of panels are estimators, columns noise
    levels."""
    rows = sorted({p[0] for p in panels}, key=[p[0] for p in panels].index)
    cols = sorted({p[1] for p in panels}, key=[p[1] for p in panels].index)
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.6 * len(cols),
                                                            2.4 * len(rows) + 0.6),
                             squeeze=False, gridspec_kw={"hspace": 0.5})
    finite = np.concatenate([np.ravel(m[np.isfinite(m) & (m > 0)]) for *_, m in panels] or
                            [np.array([1.0])])
    vmin, vmax = (np.log10(finite.min()), np.log10(finite.max())) if finite.size else (0, 1)
    im = None
    for r, c, sources, m in panels:
        ax = axes[rows.index(r), cols.index(c)]
        with np.errstate(divide="ignore", invalid="ignore"):
            lm = np.log10(np.where(m > 0, m, np.nan))
        im = ax.imshow(lm, cmap="viridis", vmin=vmin, vmax=max(vmax, vmin + 1e-9),
                       aspect="auto")
        mid = 0.5 * (vmin + vmax)
        for (i, j), v in np.ndenumerate(m):
            if np.isfinite(v):  # dark text on the bright end of viridis
                ax.text(j, i, f"{v:.1e}", ha="center", va="center", fontsize=6,
                        color="k" if np.isfinite(lm[i, j]) and lm[i, j] > mid else "w")
        # the parameter without its unit (the unit is in the colour bar's label)
        ax.set_xticks(range(len(params)), [_LABELS.get(p, p).split(" (")[0] for p in params],
                      fontsize=7)
        first = next(p[2] for p in panels if p[0] == r)  # the row's first panel's sources
        ax.set_yticks(range(len(sources)), [SOURCE_LABELS.get(x, x) for x in sources]
                      if cols.index(c) == 0 or list(sources) != list(first) else [], fontsize=7)
        ax.set_title(f"{r}: {c}", fontsize=8)
    if im is not None:
        fig.colorbar(im, ax=axes.ravel().tolist(), label=f"log10 {value_label}", shrink=0.8)
    fig.suptitle(title, fontsize=10)
    return fig


def calibration_figure(summary, s: int, c: int, title: str):
    """Normalised errors ``(x - truth) / sigma`` of every estimator with a formal sigma,
    against N(0, 1) (pooled over the parameters of its family)."""
    ests = []
    for e in summary.campaign["estimators"]:
        d = summary.samples.get((s, c, e["name"]), {})
        z = np.concatenate([v["error"] / v["sigma"] for v in d.values()
                            if v["sigma"].size and np.all(np.isfinite(v["sigma"]))
                            and np.all(v["sigma"] > 0)] or [np.array([])])
        if z.size:
            ests.append((e["name"], z))
    fig, axes = plt.subplots(1, max(len(ests), 1), figsize=(3.2 * max(len(ests), 1), 2.8),
                             squeeze=False)
    g = np.linspace(-4, 4, 200)
    for ax, (name, z) in zip(axes[0], ests):
        zc = np.clip(z, -6, 6)
        ax.hist(zc, bins=np.linspace(-6, 6, 25), density=True, alpha=0.6)
        ax.plot(g, np.exp(-0.5 * g ** 2) / np.sqrt(2 * np.pi), "r-", label="N(0, 1)")
        ax.set_title(f"{name}: std {np.std(z, ddof=1):.2f} (n = {z.size})", fontsize=8)
        ax.set_xlabel("(x - truth) / sigma", fontsize=8)
    if not ests:
        axes[0, 0].text(0.5, 0.5, "no estimator with a formal sigma", ha="center",
                        transform=axes[0, 0].transAxes)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def accuracy_figure(summary, s: int, title: str):
    """Required-accuracy map: the Cramér–Rao scan of each source (others at baseline) against
    the target, with the level where each estimator is predicted to reach it."""
    fams = [("inertia", "max 1-sigma of the ratios"), ("com_offset", "max 1-sigma offset (m)")]
    from ..campaign.store import OFFSET_PARAMS, RATIO_PARAMS
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), squeeze=False)
    acc = summary.campaign["accuracy"]
    for ax, (fam, ylabel) in zip(axes[0], fams):
        params = RATIO_PARAMS if fam == "inertia" else OFFSET_PARAMS
        target = acc["ratios"] if fam == "inertia" else acc["offset"]
        for src in ("position", "velocity", "attitude", "angular_velocity"):
            per = summary.scan.get((s, src))
            if not per:
                continue
            f = np.array([x for x, _ in per[params[0]]])
            sig = np.max([[v for _, v in per[p]] for p in params], axis=0)
            ax.loglog(f, sig, label=SOURCE_LABELS[src])
        ax.axhline(target, color="k", ls=":", label="target")
        ax.axvline(1.0, color="grey", lw=0.8)
        ax.set_xlabel("noise of one source / its baseline (others at baseline)", fontsize=8)
        ax.set_ylabel(f"Cramér–Rao {ylabel}", fontsize=8)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
