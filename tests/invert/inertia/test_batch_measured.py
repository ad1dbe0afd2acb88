"""The batch attitude fit on photometry and landmark imaging (issue 17, item 6), 2029 geometry.

Truth: ``apophis-2029-goldstone`` (the real encounter, Earth J2 + Moon + Sun, coupled
orbit/attitude with the degree-4 mass moments; the uniform ellipsoid with the Pravec et al.
tumbling state) simulated once at 60 s. Measurements of it (:mod:`flybyinv.observe.measurements`):

* ground photometry where it can be taken — at night above 15 deg, which on this arc is
  Maunakea and Haleakala before 0.7 h and La Palma from 7.0 to 9.3 h (through perigee at 8.27 h;
  after perigee the body is in the daytime sky at phase ~166 deg) — every 300 s, 0.01 mag with a
  0.02 mag zero point per observatory-night;
* a Ramses-like companion 9.4 km off the body (a fixed offset in N) imaging 100 landmarks with
  a 1020 px, 5.5 deg camera every 600 s over the whole arc, 1 px.

The fit starts off the truth (attitude 2 mrad, angular velocity 1e-4 relative, ratios 1e-3
relative: a few sigma) with the truth's orbit and offset given (as a radar + astrometry fit
would give them). Tolerances: noise-free recovery <= 1e-6 sigma with the propagation checked to
``step_tol = 1e-7`` (at the default 0.01 the grid alone may move a parameter by 1 % of its
sigma, by design); calibration over 50 seeded draws: the RMS of error/sigma of each ratio in
0.8-1.25 (the RMS of 50 unit normals has a sampling spread of 1/sqrt(100) = 0.10) and the
Mahalanobis sum against chi2(250) at alpha 1e-3.

Ground photometry alone does not determine the ratios on this arc (sigma 1.5-10; the fit
reports status -2): the free tumbling over 9 h and the tides at perigee do not move the
lightcurve enough at 0.01 mag. Its information is in the attitude; the ratios come with imaging.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from flybyinv.invert.crb import cramer_rao_bound
from flybyinv.invert.inertia.batch_measured import BatchMeasuredOptions, batch_measured
from flybyinv.studies.measured_setup import make_plan, noisy

N_DRAWS = 50
ALPHA = 1e-3


@pytest.fixture(scope="module")
def plan():
    return make_plan()


def _fit(data, orbit, start, truth, attitude=None, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return batch_measured(data, orbit=orbit, start=start, truth=truth, attitude=attitude,
                              options=BatchMeasuredOptions(**options))


def _state_errors(est, sim):
    """Errors / sigma of the 11 fitted parameters (attitude as a body-frame rotation)."""
    tr = sim.trajectory
    i0 = int(np.searchsorted(tr.t, est.meta["window_s"][0]))
    cov = np.asarray(est.meta["covariance_full"])
    sig = np.sqrt(np.diag(cov))
    d_phi = (Rotation.from_quat(tr.q[i0], scalar_first=True).inv()
             * Rotation.from_quat(est.meta["attitude_t0"], scalar_first=True)).as_rotvec()
    d_w = np.asarray(est.meta["omega_t0"]) - tr.omega[i0]
    return np.r_[d_phi, d_w, est.x - np.asarray(sim.body.normalised_ratios)] / sig[:11]


def test_noise_free_photometry_and_imaging_recover_the_truth(plan):
    sim, _, clean, orbit, start, truth = plan
    est = _fit(list(clean.values()), orbit, start, truth, step_tol=1e-7, max_nfev=50)
    assert est.status == 1, est.message
    assert est.meta["kinds"] == ["landmark_imaging", "photometry"]
    z = _state_errors(est, sim)
    assert np.max(np.abs(z)) <= 1e-6, z
    sig = np.sqrt(np.diag(est.covariance))
    assert np.all(sig < 5e-3)       # the ratios to a few 1e-3 (imaging)


def test_ground_photometry_alone_leaves_the_ratios_unobservable(plan):
    """The photometry-only fit's ratios have sigma > 0.3 (measured 1.5-10): status -2, not a
    trusted number."""
    _, _, clean, orbit, start, truth = plan
    est = _fit([clean["photometry"]], orbit, start, truth, max_nfev=20)
    assert est.status == -2
    assert np.min(np.sqrt(np.diag(est.covariance))) > 0.3


def test_photometry_adds_to_imaging_and_to_attitude_samples(plan):
    """The information adds: photometry + imaging bounds the attitude at least as tightly as
    imaging alone, and the state-vector attitude samples of the Goldstone track fitted besides
    tighten the ratios further."""
    sim, _, clean, orbit, start, truth = plan
    both = _fit(list(clean.values()), orbit, start, truth, max_nfev=10)
    img = _fit([clean["landmark_imaging"]], orbit, start, truth, max_nfev=10)
    s_both = np.sqrt(np.diag(np.asarray(both.meta["covariance_full"])))
    s_img = np.sqrt(np.diag(np.asarray(img.meta["covariance_full"])))
    assert np.all(s_both[:6] <= s_img[:6] * (1 + 1e-9))
    from flybyinv.observe import NoiseModel, observe
    att = observe(sim.trajectory, sim.body.com_offset, cadence=600.0,
                  noise=NoiseModel(attitude=1e-4, angular_velocity=1e-7), rng=3)
    att = att.window(float(clean["photometry"].t[0]), float(att.t[-1]))
    besides = _fit(list(clean.values()), orbit, start, truth, attitude=att, max_nfev=20)
    assert "attitude" in besides.meta["kinds"]
    assert np.all(np.sqrt(np.diag(besides.covariance)) < np.sqrt(np.diag(both.covariance)))


def test_cramer_rao_bound_uses_the_same_models(plan):
    """The bound's ratios with the orbit and offset known equal the fit's noise-only sigma at
    the truth (same partials and the same arc sensitivities; the bound's fixed 5 s RK4 grid and
    the fit's graded grid agree to < 1 %)."""
    sim, _, clean, orbit, start, truth = plan
    est = _fit(list(clean.values()), orbit, start, truth, consider_orbit=False, max_nfev=10)
    crb = cramer_rao_bound(sim, data=(), cadence=3600.0, measurements=list(clean.values()))
    assert crb.meta["measurements"] == {"photometry": len(clean["photometry"]),
                                        "landmark_imaging": len(clean["landmark_imaging"])}
    np.testing.assert_allclose(crb.meta["ratios_sigma_orbit_known"],
                               est.meta["sigma_noise_only"], rtol=0.01)


@pytest.mark.slow
def test_calibrated_over_50_draws(plan):
    _, _, clean, orbit, start, truth = plan
    seeds = np.random.SeedSequence(17).spawn(N_DRAWS)
    z, terms = [], []
    for ss in seeds:
        rng = np.random.default_rng(ss)
        data = [noisy(clean[k], rng) for k in ("photometry", "landmark_imaging")]
        est = _fit(data, orbit, start, truth)
        assert est.status == 1, est.message
        d = est.x - truth
        z.append(d / np.sqrt(np.diag(est.covariance)))
        terms.append(float(d @ np.linalg.solve(est.covariance, d)))
    z = np.array(z)
    rms = np.sqrt(np.mean(z ** 2, axis=0))
    assert np.all((rms >= 0.8) & (rms <= 1.25)), rms
    dof = 5 * N_DRAWS
    lo, hi = stats.chi2.ppf(ALPHA / 2, dof), stats.chi2.isf(ALPHA / 2, dof)
    q = sum(terms)
    assert lo <= q <= hi, q / dof
    assert np.all(np.abs(z) < 4.5)
    # power: the same errors judged with sigmas 30 % too large or too small fail the test
    for scale in (1.3, 0.77):
        assert not lo <= q / scale ** 2 <= hi, scale
