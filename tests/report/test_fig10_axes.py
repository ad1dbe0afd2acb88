"""Fig. 10 (the campaign histograms) reads as it is: no offset notation, tick labels that do not
overlap, a y label on the density axes, and the truth/mean named in the x label."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest

from flybyinv.report.campaign_figures import histogram_figure

PARAMS = ("Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx", "Iyz/Ixx")


@pytest.fixture
def summary():
    """Two estimators, 100 draws: one scattered by 1e-5 around 1.3658 (the case that printed
    "1e-5+1.3658"), one by 1e-3."""
    rng = np.random.default_rng(3)
    truth = {"Iyy/Ixx": 1.3658, "Izz/Ixx": 1.4321, "Ixy/Ixx": 0.0, "Ixz/Ixx": 2e-3,
             "Iyz/Ixx": -1e-4}
    samples = {}
    for name, spread in (("paper-pso", 1e-3), ("batch", 1e-5)):
        samples[(0, 0, name)] = {p: {"x": t + spread * rng.normal(size=100),
                                     "truth": np.array([t])} for p, t in truth.items()}
    return SimpleNamespace(campaign={"estimators": [{"name": "paper-pso"}, {"name": "batch"}]},
                           samples=samples)


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_fig10_axes_read_without_offsets_or_overlaps(summary):
    import matplotlib.pyplot as plt

    fig = histogram_figure(summary, 0, 0, PARAMS, "Fig. 10 test")
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    try:
        axes = np.array(fig.axes).reshape(2, len(PARAMS))
        for ax in axes.ravel():
            for axis in (ax.xaxis, ax.yaxis):
                assert axis.get_offset_text().get_text() == "", axis.get_offset_text()
            labels = [t for t in ax.get_xticklabels() if t.get_text() and t.get_visible()]
            assert len(labels) >= 2
            boxes = [t.get_window_extent(renderer) for t in labels]
            for k in range(len(boxes) - 1):
                assert not _overlap(boxes[k], boxes[k + 1]), [t.get_text() for t in labels]
            assert "probability density" in ax.get_ylabel()
            assert " − truth " in ax.get_xlabel()
        assert axes[1, 0].get_xlabel().startswith("Iyy/Ixx − truth 1.3658")
        assert "×1e-06" in axes[1, 0].get_xlabel() or "×1e-05" in axes[1, 0].get_xlabel()
        # neighbouring panels' tick labels do not run into each other either
        for row in axes:
            for left, right in itertools.pairwise(row):
                lb = [t.get_window_extent(renderer) for t in left.get_xticklabels()
                      if t.get_text()]
                rb = [t.get_window_extent(renderer) for t in right.get_xticklabels()
                      if t.get_text()]
                assert max(b.x1 for b in lb) < min(b.x0 for b in rb)
    finally:
        plt.close(fig)
