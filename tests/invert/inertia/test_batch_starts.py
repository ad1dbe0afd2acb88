"""The staged start of the batch fit (issue 16 item 2): its pieces on small cases.

The realistic plan it was built for is ``test_batch_goldstone.py``."""

from __future__ import annotations

import dataclasses
import warnings
from types import SimpleNamespace

import _synthetic as S
import numpy as np
import pytest
from scipy.optimize import least_squares

from flybyinv.errors import EstimationError
from flybyinv.invert import BatchOptions, invert_inertia
from flybyinv.invert.common.adequacy import P_MODEL, fit_statistics
from flybyinv.invert.common.trust import STATUS_MODEL_REJECTED
from flybyinv.invert.inertia.batch_starts import (
    AMBIGUOUS_DCHI2,
    check_passes,
    choose_degree,
    degree2_pass,
)


class _DoubleWell:
    """Toy degree-2 problem with two equally good minima, ratio[0] = +1 and -1 (sigma 5e-4):
    ``f = [x[:6] - x_att, (x[6]^2 - 1) / 1e-3, (x[7:11] - 0.5) / 1e-3]``."""

    def __init__(self, x_att):
        self.x_att = x_att

    def _f(self, x):
        return np.r_[x[:6] - self.x_att, (x[6] ** 2 - 1.0) / 1e-3, (x[7:11] - 0.5) / 1e-3]

    def _j(self, x):
        J = np.zeros((11, 11))
        J[:6, :6] = np.eye(6)
        J[6, 6] = 2 * x[6] / 1e-3
        J[7:, 7:] = np.eye(4) / 1e-3
        return J

    def solve(self, x0, max_nfev, xtol=1e-12, ftol=1e-14):
        return least_squares(self._f, x0, jac=self._j, method="lm", max_nfev=max_nfev,
                             xtol=xtol, ftol=ftol)


def _toy_fit():
    win = SimpleNamespace(omega=np.array([[1e-4, 2e-4, 3e-4]]))
    return SimpleNamespace(win=win, options=BatchOptions(max_nfev=50), noise_free=False)


def test_multi_start_stops_when_a_second_start_confirms_the_best_and_flags_a_rival():
    fit = _toy_fit()
    prob = _DoubleWell(np.r_[np.zeros(3), fit.win.omega[0]])
    cands = [("a", np.array([0.9, 0.5, 0.5, 0.5, 0.5])),
             ("b", np.array([-0.9, 0.5, 0.5, 0.5, 0.5]))]
    res, source, _, rec = degree2_pass(fit, prob, cands, False, np.random.default_rng(7), 6)
    # a and b reach different minima, so draws from the rng follow until one confirms the best
    assert [s["source"] for s in rec["starts"]][:2] == ["a", "b"]
    assert rec["confirmed"] and rec["random_draws"] and len(rec["starts"]) <= 6
    assert abs(abs(res.x[6]) - 1.0) < 1e-9
    # the other minimum is as good (delta chi2 < 10.8) and 4000 sigma away: ambiguous
    assert rec["ambiguous"] and rec["ambiguous"][0]["delta_chi2"] < AMBIGUOUS_DCHI2
    assert rec["ambiguous"][0]["distance_sigma"] > 100
    # seeded: the same rng gives the same draws and the same answer
    again = degree2_pass(fit, prob, cands, False, np.random.default_rng(7), 6)
    assert again[3]["random_draws"] == rec["random_draws"] and again[1] == source


def test_a_reliable_closed_form_is_the_only_start():
    fit = _toy_fit()
    prob = _DoubleWell(np.r_[np.zeros(3), fit.win.omega[0]])
    cands = [("a", np.array([0.9, 0.5, 0.5, 0.5, 0.5])),
             ("b", np.array([-0.9, 0.5, 0.5, 0.5, 0.5]))]
    _, source, _, rec = degree2_pass(fit, prob, cands, True, np.random.default_rng(0), 6)
    assert source == "a" and len(rec["starts"]) == 1 and rec["confirmed"] is None


def test_per_pass_test_sees_what_the_whole_arc_dilutes():
    """Two passes of 300 samples; the second's noise is 6.5 % larger than its sigma (a term
    missing there): its own chi-square z = 30 (1.065^2 - 1) = 4.0 > 3.3 (p < P_MODEL / 2), the
    whole arc's z = 2.8 < 3.1 (p > P_MODEL)."""
    rng = np.random.default_rng(0)
    white = rng.standard_normal((600, 6))
    white[300:] *= 1.065
    t = np.r_[np.arange(300) * 60.0, 1e5 + np.arange(300) * 60.0]
    whole = fit_statistics(white, 11)
    assert not whole["model_error_suspected"] and whole["chi2_pvalue"] > P_MODEL
    meta = {}
    with pytest.warns(UserWarning, match="residuals of a pass reject the model"):
        status = check_passes(meta, 1, white, t, 11, False)
    assert status == STATUS_MODEL_REJECTED
    assert [r["model_error_suspected"] for r in meta["fit_per_pass"]] == [False, True]
    # white residuals in both passes: no flag (and none on a continuous arc)
    assert check_passes({}, 1, rng.standard_normal((600, 6)), t, 11, False) == 1
    assert check_passes({}, 1, white, np.arange(600) * 60.0, 11, False) == 1


def _est(x, cov, status=1, fitness=100.0, u=None, cov_u=None, lsq=2):
    n_m = 0 if u is None else len(u)
    P = np.zeros((11 + n_m, 11 + n_m))
    P[6:11, 6:11] = cov
    meta = {"lsq_status": lsq, "noise_free": False, "covariance_noise_only": P.tolist()}
    if u is not None:
        P[11:, 11:] = cov_u
        meta["covariance_noise_only"] = P.tolist()
        meta["moments3"] = {"coordinates": list(u), "covariance_coordinates": cov_u.tolist(),
                            "x": list(u)}
    return SimpleNamespace(x=np.asarray(x, float), covariance=np.asarray(cov, float),
                           status=status, success=status > 0, fitness=fitness,
                           message=f"status {status}", meta=meta)


def test_degree3_rejected_falls_back_to_degree2_and_says_why():
    e2 = _est(np.ones(5), np.eye(5) * 1e-12)
    e3 = _est(np.ones(5), np.eye(5) * 4e-12, status=STATUS_MODEL_REJECTED, fitness=99.0,
              u=np.full(7, 50.0), cov_u=np.eye(7))
    keep, rule, reasons = choose_degree(e2, e3)
    assert not keep and reasons and "fallback" in rule and "status -5" in rule["fallback"]
    # a degree-3 fit that ends worse than the degree-2 one it started from is rejected too
    e3w = _est(np.ones(5), np.eye(5) * 4e-12, fitness=150.0, u=np.zeros(7), cov_u=np.eye(7))
    assert "exceeds" in choose_degree(e2, e3w)[2][0]


def test_degree3_kept_when_significant_or_when_the_ratios_move_beyond_their_sigma():
    e2 = _est(np.ones(5), np.eye(5) * 1e-12)
    # significant moments (u / sigma_u = 50)
    e3 = _est(np.ones(5), np.eye(5) * 4e-12, fitness=90.0, u=np.full(7, 50.0),
              cov_u=np.eye(7))
    keep, rule, _ = choose_degree(e2, e3)
    assert keep and rule["significant"]
    # moments not significant, but the ratios moved by 10 sigma of the difference (Hausman)
    e3h = _est(np.ones(5) + 10 * np.sqrt(3e-12), np.eye(5) * 4e-12, fitness=99.0,
               u=np.zeros(7), cov_u=np.eye(7) * 1e6)
    keep, rule, _ = choose_degree(e2, e3h)
    assert keep and not rule["significant"] and rule["hausman"]["p_value"] < 1e-3


def test_staged_equals_the_closed_form_path_where_both_work():
    """A gapped synthetic arc (MacCullagh truth, baseline noise) where the closed form is a good
    start: the staged degree-2 answer is the closed-form path's minimum (each grid moves the
    answer by <= 0.01 sigma, the step rule's bound)."""
    t = np.arange(0.0, 8000.0 + 1.0, 5.0)
    obs = S.with_noise(S.simulate(t, t_before=4000.0), 4)
    keep = (t < 3000.0) | (t > 4500.0)
    gapped = dataclasses.replace(obs, **{f.name: getattr(obs, f.name)[keep]
                                         for f in dataclasses.fields(obs) if f.name != "meta"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        staged = invert_inertia(gapped, method="batch", moments3=False, rng=1)
        single = invert_inertia(gapped, method="batch", moments3=False, starts="closed-form")
    assert staged.meta["start_strategy"]["strategy"].startswith("staged")
    assert "start_strategy" not in single.meta
    sig = np.sqrt(np.diag(single.covariance))
    assert staged.status == single.status == 1
    assert np.max(np.abs(staged.x - single.x) / sig) < 0.05


@pytest.mark.parametrize("option, value", [("starts", "random"), ("starts", 3),
                                           ("n_starts", 0), ("n_starts", True)])
def test_start_options_are_checked(option, value):
    obs = S.with_noise(S.simulate(np.arange(0.0, 200.0 + 1.0, 5.0), t_before=100.0), 0)
    with pytest.raises(EstimationError, match=f"`{option}`"):
        invert_inertia(obs, method="batch", **{option: value})


def test_a_rejected_closed_form_fit_on_a_continuous_arc_is_retried_staged(monkeypatch):
    """The wiring of starts="auto" on a continuous arc: when the closed-form path's result is
    rejected (status -5; forced here), the staged fit runs on the same orbit and wins when it
    is trusted."""
    import flybyinv.invert.inertia.batch as B
    real = B.fit_torque_degree

    def rejected(*args, **kw):
        res = real(*args, **kw)
        return (dataclasses.replace(res[0], status=STATUS_MODEL_REJECTED), *res[1:])

    monkeypatch.setattr(B, "fit_torque_degree", rejected)
    obs = S.with_noise(S.simulate(np.arange(0.0, 2000.0 + 1.0, 10.0), t_before=1000.0), 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = invert_inertia(obs, method="batch", rng=3)
        single = invert_inertia(obs, method="batch", starts="closed-form")
    assert est.status == 1 and est.meta["start_strategy"]["strategy"].startswith("staged")
    assert single.status == STATUS_MODEL_REJECTED and "start_strategy" not in single.meta
