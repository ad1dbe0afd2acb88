"""Gap-aware estimators (issue 8 item 4): no stencil or integral across a gap."""

import dataclasses
import warnings

import _synthetic as S
import numpy as np
import pytest

from flybyinv.errors import EstimationError, ObservabilityWarning
from flybyinv.invert import invert_inertia
from flybyinv.invert.common.segments import combine_information, segment_slices

GM = S.GM


def _truth():
    I = S.ellipsoid_inertia()
    return np.array([I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]) / I[0, 0]


def _subset(obs, keep):
    arrays = {f.name: getattr(obs, f.name)[keep] for f in dataclasses.fields(obs)
              if f.name != "meta"}
    return dataclasses.replace(obs, **arrays)


@pytest.fixture(scope="module")
def gapped(scipy_perigee):
    """scipy fixture (8000 s at 5 s) with a 1500 s gap at 3000-4500 s."""
    t = scipy_perigee.t
    return _subset(scipy_perigee, (t < 3000.0) | (t > 4500.0))


def test_segment_slices():
    t = np.r_[np.arange(0, 50, 5.0), np.arange(100, 130, 5.0)]
    sl = segment_slices(t)
    assert [(s.start, s.stop) for s in sl] == [(0, 10), (10, 16)]
    assert len(segment_slices(np.arange(0, 50, 5.0))) == 1


@pytest.mark.parametrize("method", ["linear", "integral"])
def test_gap_equals_union_of_segments(gapped, method):
    truth = _truth()
    est = invert_inertia(gapped, method=method, gm=GM, truth=truth, com_offset=S.COM)
    parts = [invert_inertia(gapped, method=method, gm=GM, truth=truth, com_offset=S.COM,
                            window=w) for w in ((0.0, 2995.0), (4505.0, 8000.0))]
    x, cov = combine_information(parts)
    # the combination of the two passes fitted alone, to rounding (1e-12 relative)
    assert np.allclose(est.x, x, rtol=1e-12, atol=1e-15)
    assert np.allclose(est.covariance, cov, rtol=1e-9, atol=1e-30)
    assert len(est.meta["segments"]) == 2
    # noise-free matching model: the truth to 1e-7 relative (a differenced or integrated gap
    # would be off by O(1): omega changes by ~1e-2 relative over 1500 s near perigee)
    assert np.all(np.abs(est.errors) < 1e-7), est.errors


def test_paper_pso_stencil_stays_inside_passes(gapped):
    est = invert_inertia(gapped, method="paper-pso", gm=GM, truth=_truth(), rng=3,
                         com_offset=S.COM, polish=True, max_iter=300)
    n = [s.stop - s.start for s in segment_slices(gapped.t)]
    # the five-point stencil drops 2 samples at both ends of each pass
    assert est.meta["n_samples_used"] == sum(k - 4 for k in n)
    # the exact minimiser of the summed Euler residual: the truth (noise-free) to 1e-7
    ls = np.array(est.meta["least_squares_x"])
    assert np.all(np.abs((ls - _truth()) / np.abs(_truth())) < 1e-7)


def test_short_pass_is_skipped_with_a_warning(gapped, scipy_perigee):
    t = scipy_perigee.t
    # a 4-sample pass (fewer than the 8 "linear" needs) after another gap
    short = _subset(scipy_perigee, (t < 3000.0) | ((t > 4500.0) & (t < 6000.0))
                    | ((t >= 7000.0) & (t < 7020.0)))
    base = _subset(scipy_perigee, (t < 3000.0) | ((t > 4500.0) & (t < 6000.0)))
    with pytest.warns(ObservabilityWarning, match="7000.0-7015.0 s holds 4 samples"):
        est = invert_inertia(short, method="linear", gm=GM, com_offset=S.COM)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObservabilityWarning)
        ref = invert_inertia(base, method="linear", gm=GM, com_offset=S.COM)
    assert np.allclose(est.x, ref.x, rtol=1e-13)


def test_all_passes_too_short_is_an_error(scipy_perigee):
    t = scipy_perigee.t
    keep = np.zeros(t.size, bool)
    for k in range(0, t.size - 5, 40):
        keep[k:k + 4] = True
    with pytest.raises(EstimationError, match="no pass between"):
        invert_inertia(_subset(scipy_perigee, keep), method="linear", gm=GM, com_offset=S.COM)


def test_batch_flies_through_the_gap(gapped):
    est = invert_inertia(gapped, method="batch", gm=GM, truth=_truth(), moments3=False,
                         orbit={"r0": gapped.r_c[0], "v0": gapped.v_c[0], "t0": gapped.t[0]},
                         com_offset=S.COM)
    # started from the per-segment closed form; noise-free scipy truth to 1e-7
    assert est.meta["start"].startswith("linear")
    assert np.all(np.abs(est.errors) < 1e-7), est.errors
