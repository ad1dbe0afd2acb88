"""Fits and tests: truth recovered, wrong hypotheses rejected, chi^2 calibrated, seeds honoured."""

import warnings

import numpy as np
import pytest

from flybyinv.errors import ObservabilityWarning
from flybyinv.interior import (
    bilobed,
    core_mantle,
    fit_hypothesis,
    homogeneous,
    lumps,
    simulated,
    test_hypotheses,
)
from flybyinv.interior.fit import chi2_significance

SCALE = 225.0 / 1839.0   # AIME's test lump (r 300 m, 500 m off centre) scaled to this body
LUMP = {"x": 500 * SCALE, "y": 0.0, "z": 0.0, "radius": 300 * SCALE, "contrast": 0.5}


def lump_truth(ctx):
    return lumps(1).with_fixed(**{f"lump1__{k}": v for k, v in LUMP.items()}).bind(ctx)


@pytest.mark.parametrize("rng", [None, 7])
def test_lump_recovered_within_sigma(ctx, cov, rng):
    """AIME's off-centre lump, radius held at the truth (to degree 3 it trades off exactly
    against contrast and distance): noise-free to 1e-6 relative, noisy within 3 sigma."""
    data = simulated(lump_truth(ctx).raw_moments([]), cov, rng=rng)
    fit = fit_hypothesis(data, lumps(1, radius=LUMP["radius"]), ctx, rng=0)
    truth = np.array([LUMP[n.split(".")[1]] for n in fit.names])
    assert fit.success
    if rng is None:
        assert np.allclose(fit.x, truth, rtol=1e-6, atol=1e-5)
        assert fit.chi2 < 1e-8
    else:
        assert np.all(np.abs(fit.x - truth) < 3 * fit.sigma)
        assert np.all(fit.sigma[:3] < 0.05 * LUMP["x"])      # the data do locate it


def test_free_lump_radius_is_not_resolved(ctx, cov):
    """To degree 3 a lump's radius trades off against contrast and distance (scaled Fisher
    eigenvalue ~4e-10): with the radius free its sigma exceeds half the radius (or the fit
    reports the degeneracy), so the lumpy model holds the radius fixed."""
    data = simulated(lump_truth(ctx).raw_moments([]), cov)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservabilityWarning)
        fit = fit_hypothesis(data, lumps(1), ctx, rng=0, n_starts=0, scan=False, max_nfev=50)
    k = fit.names.index("lump1.radius")
    assert fit.status == -1 or fit.sigma[k] > 0.5 * LUMP["radius"]


def test_bilobed_truth_excludes_homogeneous(ctx, cov):
    raw = bilobed(split=0.0, contrast=0.3).bind(ctx).raw_moments([])
    data = simulated(raw, cov, rng=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObservabilityWarning)
        res = test_hypotheses(data, ctx, [homogeneous(), bilobed()], rng=0)
    v = res.verdicts
    assert v["homogeneous"] == "excluded" and v["bilobed"] == "consistent"
    assert res.preferred == "bilobed"
    fit = res.fits[1]
    assert abs(fit.x[1] - 0.3) < 3 * fit.sigma[1]


def test_chi2_calibrated_over_50_draws(ctx, cov):
    """With the truth's hypothesis (core of known radius, contrast free: 14 dof) the chi^2 of 50
    draws has mean 14 +- 0.75 (sampling sigma sqrt(2*14/50)); we allow 4 sampling sigmas."""
    raw = core_mantle(radius=90.0, contrast=0.3).bind(ctx).raw_moments([])
    bh = core_mantle(radius=90.0).bind(ctx)
    chi2 = [fit_hypothesis(simulated(raw, cov, rng=100 + k), bh).chi2 for k in range(50)]
    assert abs(np.mean(chi2) - 14) < 4 * np.sqrt(2 * 14 / 50)


def test_same_seed_same_numbers(ctx, cov):
    data = simulated(lump_truth(ctx).raw_moments([]), cov, rng=5)
    # three seeded random starts (the scan is deterministic): the draws repeat with the seed
    a = fit_hypothesis(data, lumps(1, radius=40.0), ctx, rng=11, n_starts=3, scan=False)
    b = fit_hypothesis(data, lumps(1, radius=40.0), ctx, rng=11, n_starts=3, scan=False)
    assert np.array_equal(a.x, b.x) and a.chi2 == b.chi2


def test_significance_far_tail():
    p, z = chi2_significance(15.0, 15)
    assert 0.4 < p < 0.5 and z < 1
    p, z = chi2_significance(1e4, 15)      # p underflows; z from the log tail
    assert p == 0.0 and 60 < z < 200


def test_multistart_finds_the_global_optimum_past_a_known_local_minimum(tmp_path, cov):
    """Issue 24: a two-parameter fit can stall. On the contact-binary mesh of the end-to-end
    tests with a denser lobe at its neck (split 0, contrast 0.3; flyby-like covariance, exact
    shape), the single local fit from the default start ends in a local minimum near split 28 m
    (chi^2 ~1300 on 13 dof, measured on 3 seeds); the default multi-start (scan + random starts)
    finds the truth's basin (chi^2 ~5-14) and the bilobed hypothesis is preferred, as the lowest
    BIC among the global optima."""
    import warnings

    from flybyinv.body import load_shape
    from flybyinv.body.example_meshes import peanut_mesh
    from flybyinv.interior import ShapeContext, core_mantle, homogeneous, simulated, test_hypotheses

    ctx = ShapeContext(load_shape(peanut_mesh(tmp_path / "peanut.obj"), units="m"))
    data = simulated(bilobed(split=0.0, contrast=0.3).bind(ctx).raw_moments([]), cov, rng=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        local = fit_hypothesis(data, bilobed(), ctx, n_starts=0, scan=False)
        best = fit_hypothesis(data, bilobed(), ctx)
        table = test_hypotheses(data, ctx, [homogeneous(), bilobed(), core_mantle()])
    assert local.chi2 > 500 and abs(local.x[0] - 28.0) < 5.0          # the known local minimum
    assert best.chi2 < 40 and abs(best.x[0] / best.sigma[0]) < 3.0     # the truth's basin
    assert abs(best.x[1] - 0.3) < 3.0 * best.sigma[1]
    assert table.preferred == "bilobed"
    assert min(table.fits, key=lambda f: f.bic).name == "bilobed"


def test_fit_at_a_bound_says_which(ctx, cov):
    """A rubble pile (a spherical core, contrast <= 20) fitted to a bilobed body runs to a small
    core of contrast 20 (seen through the CLI on a simulated bilobed Apophis): status -3 and the
    message names the bound; ``n_starts`` is validated."""
    import warnings

    from flybyinv.errors import InteriorError
    from flybyinv.interior import rubble_pile, simulated

    data = simulated(bilobed(split=0.0, contrast=0.3).bind(ctx).raw_moments([]), cov, rng=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_hypothesis(data, rubble_pile(0), ctx, n_starts=2)
    assert fit.status == -3 and not fit.success
    assert "core.contrast at its upper bound 20" in fit.message
    with pytest.raises(InteriorError, match="`n_starts`"):
        fit_hypothesis(data, rubble_pile(0), ctx, n_starts=-1)


def test_offset_informed_starts_with_part_of_the_position_fixed(ctx, cov):
    """A lump held on the x axis (y, z fixed) gets offset-informed starts on its free x only,
    and the fit from them recovers the truth noise-free (it raised ValueError on the fixed
    coordinates' names before)."""
    data = simulated(lump_truth(ctx).raw_moments([]), cov, rng=None)
    h = lumps(1, radius=LUMP["radius"]).with_fixed(lump1__y=0.0, lump1__z=0.0)
    starts = h.bind(ctx).data_starts(data)
    assert starts and all(s.shape == (2,) for s in starts)      # x and contrast free
    assert all(abs(s[0] - LUMP["x"]) < 0.5 * LUMP["x"] for s in starts
               if abs(s[1] - LUMP["contrast"]) < 1e-12)           # the true contrast's start
    fit = fit_hypothesis(data, h, ctx, rng=0)
    assert np.allclose(fit.x, [LUMP["x"], LUMP["contrast"]], rtol=1e-6)
