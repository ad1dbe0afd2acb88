"""Gap-aware wrappers of the closed-form inertia estimators (issue 8, item 4).

``linear`` and ``integral`` are run on each segment between gaps and combined by information
(:mod:`flybyinv.invert.common.segments`); on gap-free data they are the plain engines.
"""

from __future__ import annotations

import functools
import warnings

from ..common.segments import has_gaps, per_segment_inertia
from . import integral as _integral
from . import linear as _linear

MIN_SAMPLES = {"linear": 8, "integral": 8}
"""Fewest samples of a segment each estimator is run on (5-point stencil + 2 equations, or
two Simpson sub-windows of 2 intervals plus margin)."""


def gap_aware(engine, name):
    """``engine`` that fits each segment alone and combines them when ``win.t`` has gaps."""

    @functools.wraps(engine)
    def wrapped(win, **kwargs):
        if not has_gaps(win.t):
            return engine(win, **kwargs)
        return per_segment_inertia(engine, win, MIN_SAMPLES[name], name, **kwargs)

    return wrapped


linear = gap_aware(_linear.linear, "linear")
integral = gap_aware(_integral.integral, "integral")


def linear_start(win, **kwargs):
    """Closed-form ("linear") estimate as a start for the batch fit, per segment with gaps (its
    no-octupole caveat is not the batch fit's, which fits the moments itself)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="linear: the sigma assumes no octupole")
        return linear(win, **kwargs)
