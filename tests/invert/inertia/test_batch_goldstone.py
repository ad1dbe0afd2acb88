"""The batch fit on the realistic Goldstone plan (issue 16 item 2), CI variant.

``apophis-2029-goldstone``: the real 2029 encounter (Earth J2 + Moon + Sun), two Goldstone passes
at 60 s with a 30-min gap at perigee, the plan's baseline noise. The truth is simulated once per
module (60 s output: the tracking samples are bit for bit those of the scenario's 5 s output) and
only the noise is redrawn per seed (``observe_tracking(rng=seed)``); ``invert_inertia(obs,
method="batch")`` runs with its defaults (the force model from the data, as the front end does).
Before the staged start, 10 of 13 such draws were rejected (status -5).

The 40-draw run is ``python -m flybyinv.studies.batch_goldstone``
(docs/studies/batch-goldstone/); this file takes its first ``N_DRAWS`` seeds.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import stats

from flybyinv.invert import invert_inertia
from flybyinv.scenarios import load_scenario, simulate
from flybyinv.scenarios.simulate import observe_tracking
from flybyinv.studies.study2029 import _combined

N_DRAWS = 10
ALPHA = 1e-3
"""Two-sided significance of each calibration band (as ``test_calibration.py``)."""


def _truth(body=None):
    sc = load_scenario("apophis-2029-goldstone").replace(
        propagation={"output_step": 60.0}, observation={"cadence": 60.0}, **(
            {"body": body} if body else {}))
    return simulate(sc)


def _draw(sim, seed):
    meta = {"scenario": sim.scenario.name}   # the model comes from the trajectory
    return _combined(observe_tracking(sim.scenario, sim.trajectory, sim.body.com_offset, meta,
                                      rng=seed))


def _fit(obs, seed, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return invert_inertia(obs, method="batch", rng=seed, **options)


@pytest.fixture(scope="module")
def goldstone():
    """``(sim, estimates of seeds 1..N_DRAWS, error/sigma (N_DRAWS, 5))``."""
    sim = _truth()
    truth = np.asarray(sim.body.normalised_ratios)
    ests = [_fit(_draw(sim, seed), seed) for seed in range(1, N_DRAWS + 1)]
    z = np.array([(e.x - truth) / np.sqrt(np.diag(e.covariance)) for e in ests])
    return sim, ests, z


def test_goldstone_plan_is_gapped_and_perturbed(goldstone):
    sim, ests, _ = goldstone
    obs = _draw(sim, 1)
    assert len(obs.meta["segments"]) == 2 and obs.model.force_model == "earth_j2+moon+sun"
    # the staged path ran, with the matched force model
    for e in ests:
        assert e.meta["dynamics"] == "perturbed: earth_j2+moon+sun"
        assert e.meta["start_strategy"]["strategy"].startswith("staged")


def test_defaults_are_trusted_and_calibrated(goldstone):
    """>= 9 of 10 trusted (the 40-draw study: 40/40); every trusted error within 4 sigma; the
    errors scatter as the sigmas say.

    Bands for 10 draws, each at ALPHA two-sided: the Mahalanobis sum Q = sum d^T C^-1 d
    ~ chi2(10 x 5), Q/dof in 0.49-1.73 (the study's 0.8-1.25 RMS band needs 40 draws: the RMS of
    n unit normals has a sampling spread ~1/sqrt(2n), 22 % at 10, 11 % at 40); the RMS of each
    ratio's error/sigma in sqrt(chi2(10)/10) at ALPHA, 0.36-1.72."""
    sim, ests, z = goldstone
    truth = np.asarray(sim.body.normalised_ratios)
    ok = np.array([e.status > 0 for e in ests])
    assert ok.sum() >= N_DRAWS - 1, [e.message for e in ests if e.status <= 0]
    assert np.all(np.abs(z[ok]) <= 4.0), z[ok]
    n = int(ok.sum())
    q = sum(float((e.x - truth) @ np.linalg.solve(e.covariance, e.x - truth))
            for e in ests if e.status > 0)
    dof = 5 * n
    assert stats.chi2.ppf(ALPHA / 2, dof) <= q <= stats.chi2.isf(ALPHA / 2, dof), q / dof
    rms = np.sqrt(np.mean(z[ok] ** 2, axis=0))
    lo, hi = (np.sqrt(stats.chi2.ppf(ALPHA / 2, n) / n), np.sqrt(stats.chi2.isf(ALPHA / 2, n) / n))
    assert np.all((rms >= lo) & (rms <= hi)), (rms, lo, hi)


def test_degree2_pass_is_multi_started_where_the_closed_form_is_unreliable(goldstone):
    """The closed form has no lunar torque: its status is negative and its two passes disagree
    by thousands of sigma, so the degree-2 pass needs a second start to agree with the first."""
    _, ests, _ = goldstone
    for e in ests:
        st = e.meta["start_strategy"]
        assert not st["closed_form"]["reliable"]
        assert st["closed_form"]["pass_disagreement_sigma"] > 100.0
        starts = st["degree2"]["starts"]
        assert len(starts) >= 2 and st["degree2"]["confirmed"]
        best = min(s["chi2"] for s in starts)
        assert st["degree2"]["starts"][0]["chi2"] == pytest.approx(best, abs=1.0)
        assert st["fallback"] is None and st["degree3"]["status"] == 1


def test_degree3_is_kept_where_an_unseen_octupole_would_bias_degree2(goldstone):
    """On this plan the octupole is not significant (u^T C^-1 u < chi2(7) at 1e-3 in most
    draws), yet an octupole below a metre would bias the degree-2 ratios by 0.3 sigma: degree 3
    is the honest answer (a rubble pile's 15 m octupole put degree 2 4-6 sigma off, trusted)."""
    _, ests, _ = goldstone
    for e in ests:
        rule = e.meta["torque_degree_rule"]
        assert rule["octupole_check"]["unprotected"]
        assert min(rule["octupole_check"]["octupole_for_threshold_m"]) < 2.0
        assert e.torque_degree == 3


def test_rubble_pile_on_the_goldstone_plan_is_not_silently_biased():
    """A body with an octupole (apophis-like rubble pile, |T3/Ixx| up to 19 m) on the same plan:
    the degree-2 fit is 4-6 sigma off on 5 of 8 draws while its own tests pass; the default
    keeps degree 3 and stays within 4 sigma (measured <= 2.4 sigma over those 8 draws)."""
    sim = _truth({"shape": "apophis-like", "density": "rubble-pile", "total_mass": 4.6e10,
                  "n_points": 20000})
    truth = np.asarray(sim.body.normalised_ratios)
    seed = 5  # a draw where degree 2 is 5.7 sigma off in Izz/Ixx with status 1
    obs = _draw(sim, seed)
    d2 = _fit(obs, seed, moments3=False)
    z2 = np.abs(d2.x - truth) / np.sqrt(np.diag(d2.covariance))
    assert d2.status > 0 and z2.max() > 4.0  # the hazard: a trusted degree-2 answer, biased
    est = _fit(obs, seed)
    z = np.abs(est.x - truth) / np.sqrt(np.diag(est.covariance))
    assert est.status > 0 and est.torque_degree == 3 and z.max() < 4.0, z
