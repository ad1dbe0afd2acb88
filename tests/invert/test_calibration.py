"""Estimator-agnostic calibration harness (issue 7 item 6): is each registered estimator's sigma
the scatter of its errors?

For every estimator in the registries: ``N_DRAWS`` seeded noisy draws of one small, fast case (a
2000 s arc across perigee of the scipy fixture, 5 s cadence, the paper's baseline noise; exact
MacCullagh/Kepler truth), and the Mahalanobis statistic ``Q = sum_draws d^T C^-1 d`` of the errors
``d`` with the estimate's own covariance ``C``. For calibrated sigmas ``Q ~ chi2(N_DRAWS * dim)``;
the test rejects at ``ALPHA`` two-sided. Or the estimator declares it has no sigma
(``covariance is None`` with a ``covariance_reason``: the paper's PSO estimators).

Power: with 50 draws of a 5-parameter estimate (250 dof) a covariance scaled by 1.3^2 or 0.77^2
(sigma wrong by 30 %) is rejected (``test_harness_rejects_sigma_wrong_by_30_percent``, on the
same draws), where the old bands (0.4-1.8 on 8 draws) passed sigma x 1.4.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

sys.path.insert(0, str(Path(__file__).parent))

import _synthetic as S

import flybyinv.invert as inv
from flybyinv.body.mass_model import normalised_ratios

N_DRAWS = 50
ALPHA = 1e-3
"""Two-sided significance of the calibration test (per estimator)."""
BOX = np.array([[-120.0, 120.0], [-250.0, 250.0], [-170.0, 170.0]])


@pytest.fixture(scope="module")
def clean_arc():
    return S.simulate(np.arange(0.0, 2000.0 + 1.0, 5.0), t_before=1000.0)


@pytest.fixture(scope="module")
def short_arc():
    """1000 s at 10 s (101 samples): the batch fits propagate the attitude, ~50x the cost."""
    return S.simulate(np.arange(0.0, 1000.0 + 1.0, 10.0), t_before=500.0)


def calibration_q(errors, covariances) -> tuple[float, int]:
    """``(Q, dof)``: sum of ``d^T C^-1 d`` over draws."""
    q = sum(float(d @ np.linalg.solve(C, d)) for d, C in zip(errors, covariances))
    return q, int(sum(len(d) for d in errors))


def calibrated(q, dof, alpha=ALPHA) -> bool:
    lo, hi = stats.chi2.ppf(alpha / 2, dof), stats.chi2.isf(alpha / 2, dof)
    return bool(lo <= q <= hi)


def _draws(clean, family, method):
    truth_i = normalised_ratios(S.ellipsoid_inertia())
    errors, covs = [], []
    for seed in range(N_DRAWS):
        obs = S.with_noise(clean, 1000 + seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if family == "inertia":
                est = inv.invert_inertia(obs, method=method, rng=seed)
                d = np.asarray(est.x) - truth_i
            else:
                est = inv.invert_com_offset(obs, bounds=BOX, method=method, rng=seed)
                d = np.asarray(est.x) - S.COM
        if est.covariance is None:
            return est, None, None
        errors.append(d)
        covs.append(np.asarray(est.covariance))
    return est, errors, covs


SLOW = ("batch",)


def _case(family, method):
    marks = [pytest.mark.slow] if method in SLOW else []
    return pytest.param(family, method, marks=marks)


CASES = [_case("inertia", m) for m in sorted(inv.INERTIA_METHODS)] + \
        [_case("offset", m) for m in sorted(inv.COM_METHODS)]


@pytest.fixture(scope="module")
def draws(clean_arc, short_arc):
    cache = {}

    def get(family, method):
        if (family, method) not in cache:
            arc = short_arc if method in SLOW else clean_arc
            cache[family, method] = _draws(arc, family, method)
        return cache[family, method]
    return get


@pytest.mark.parametrize("family, method", CASES)
def test_sigma_is_the_scatter_or_declared_absent(draws, family, method):
    est, errors, covs = draws(family, method)
    if errors is None:  # no sigma: it must say so, and why
        assert est.covariance is None and len(est.covariance_reason) > 20, (family, method)
        return
    q, dof = calibration_q(errors, covs)
    assert calibrated(q, dof), (f"{family} {method}: Q = {q:.1f} for chi2({dof}) "
                                f"(Q/dof = {q / dof:.2f}; sigma off by ~{np.sqrt(q / dof):.2f}x)")


def test_paper_pso_declares_no_sigma(clean_arc):
    obs = S.with_noise(clean_arc, 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ei = inv.invert_inertia(obs, rng=0, max_iter=50)
        ec = inv.invert_com_offset(obs, bounds=BOX, rng=0, max_iter=50)
    for est in (ei, ec):
        assert est.covariance is None and "no formal covariance" in est.covariance_reason


@pytest.mark.parametrize("family, method", [("inertia", "integral"), ("offset", "joint")])
def test_harness_rejects_sigma_wrong_by_30_percent(draws, family, method):
    _, errors, covs = draws(family, method)
    q, dof = calibration_q(errors, covs)
    assert calibrated(q, dof)
    for scale in (1.3, 0.77):  # sigma scaled: covariance by scale^2
        q_s, _ = calibration_q(errors, [c * scale ** 2 for c in covs])
        assert not calibrated(q_s, dof), (scale, q_s, dof)


@pytest.fixture(scope="module")
def measured_draws():
    """50 seeded draws of radar + astrometry (0.2 µs, 0.1 Hz, 0.05" + 0.02" per night) over two
    days on the 2029 geometry (Kepler truth, attitude from the truth), each fitted by the
    joint orbit + offset fit from an a-priori orbit 1 km off."""
    import measured_truth as T

    from flybyinv.invert.offset.joint_measured import JointMeasuredOptions, joint_measured

    truth = T.trajectory(2 * 86400.0, 60.0)
    errors, covs = [], []
    for seed in range(N_DRAWS):
        data = T.radar_and_astrometry(truth, rng=500 + seed)
        x0, _ = T.apriori(data)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            est = joint_measured(data, attitude=truth, bounds=BOX, x0=x0, truth=T.C,
                                 options=JointMeasuredOptions(perturbations=None))
        errors.append(np.asarray(est.errors))
        covs.append(np.asarray(est.covariance))
    return errors, covs


def test_measurement_fit_sigma_is_the_scatter(measured_draws):
    # The chi-square test of the harness (Q ~ chi2(150) at ALPHA two-sided), and per offset
    # component the scatter/sigma ratio sqrt(mean(d_i^2 / C_ii)) inside 0.8-1.25: with 50
    # draws its sampling 1-sigma is ~1/sqrt(2*50) = 0.10, so the band is ~2 of them either way
    # (a correct sigma leaves it with probability ~4 %; a 30 % error leaves it almost surely).
    errors, covs = measured_draws
    q, dof = calibration_q(errors, covs)
    assert calibrated(q, dof), f"Q = {q:.1f} for chi2({dof})"
    d, c = np.array(errors), np.array([np.diag(C) for C in covs])
    ratio = np.sqrt(np.mean(d ** 2 / c, axis=0))
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
