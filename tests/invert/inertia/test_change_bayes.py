"""The Bayes factor of "no change" against "change" (issue 20): the Laplace formula and the
Savage–Dickey ratio against the closed-form evidences of a linear-Gaussian model, and on the
change fit."""

import _change_data as D
import _synthetic as S
import numpy as np
import pytest

from flybyinv.invert.inertia.change import fit_change
from flybyinv.invert.inertia.change_bayes import bayes_factor
from flybyinv.observe import NoiseModel


def _ln_evidence(y, U, W):
    inner = np.linalg.inv(W) + U.T @ U
    u = U.T @ y
    quad = float(y @ y - u @ np.linalg.solve(inner, u))
    return -0.5 * quad - 0.5 * (np.linalg.slogdet(inner)[1] + np.linalg.slogdet(W)[1])


@pytest.mark.parametrize("shift", [0.0, 1.0, 4.0])
def test_matches_the_closed_form_evidences_of_a_linear_gaussian_model(shift):
    """``y = A theta + B dN + e``, ``e ~ N(0, Sigma)``; ``theta ~ N(0, s^2 I)`` in both models
    (``s`` huge: the flat prior the fit assumes), ``dN ~ N(0, P)`` under H1. The evidences are
    Gaussian densities of ``y``: ``Z0 = N(y; 0, Sigma + s^2 A A^T)``, ``Z1 = N(y; 0, Sigma +
    s^2 A A^T + B P B^T)``."""
    rng = np.random.default_rng(20)
    n, p, k = 60, 4, 6
    A, B = rng.normal(size=(n, p)), rng.normal(size=(n, k))
    sig = rng.uniform(0.5, 2.0, n)
    P = np.diag(rng.uniform(0.2, 1.0, k)) ** 2
    dN = shift * rng.normal(size=k) * 0.3
    y = A @ rng.normal(size=p) + B @ dN + sig * rng.normal(size=n)
    s2 = 1e8
    Aw, Bw, yw0 = A / sig[:, None], B / sig[:, None], y / sig
    # ln N(y; 0, Sigma + U W U^T) whitened by Sigma, by Woodbury and the determinant lemma
    # (stable at s^2 = 1e8; the common ln det Sigma and 2 pi cancel in the ratio)
    ln_z0 = _ln_evidence(yw0, Aw, s2 * np.eye(p))
    ln_z1 = _ln_evidence(yw0, np.hstack([Aw, Bw]),
                         np.block([[s2 * np.eye(p), np.zeros((p, k))], [np.zeros((k, p)), P]]))
    ln_b01_exact = ln_z0 - ln_z1
    # the fit: weighted least squares of [theta, dN], dN's marginal covariance, chi2 difference
    X = np.hstack([A, B]) / sig[:, None]
    yw = y / sig
    cov = np.linalg.inv(X.T @ X)
    x = cov @ X.T @ yw
    chi2_1 = float(np.sum((yw - X @ x) ** 2))
    th0 = np.linalg.lstsq(A / sig[:, None], yw, rcond=None)[0]
    chi2_0 = float(np.sum((yw - A @ th0 / sig) ** 2))
    r = bayes_factor(x[p:], cov[p:, p:], chi2_0 - chi2_1, prior_covariance=P)
    # s^2 = 1e8 against O(1) data: the proper nuisance prior departs from the flat one by
    # ~ p / s^2 relative in the determinants (~1e-7 in ln B); rounding ~1e-10
    assert r["ln_B01"] == pytest.approx(ln_b01_exact, abs=1e-6)
    assert r["ln_B01_savage_dickey"] == pytest.approx(ln_b01_exact, abs=1e-6)
    # no statistic given: d^T C^-1 d, the same in the linear model
    assert bayes_factor(x[p:], cov[p:, p:], prior_covariance=P)["ln_B01"] == pytest.approx(
        ln_b01_exact, abs=1e-6)


def test_lindley_and_the_change_fit():
    # a change at perigee + 1 h of ~1e-5 per dI/Ixx component (~30 sigma each; LR 5.5e4) on
    # the change fit's test data
    t_c = D.T_PERIGEE + 3600.0
    dN = (1e-5, -5e-6, 8e-6, 2e-6, -3e-6, 1e-6)
    noise = NoiseModel.paper_baseline()
    f1 = fit_change(D.observations((t_c, dN, (0.0, 0.0, 0.0)), noise=noise, seed=5), gm=S.GM,
                    t_c=t_c, orbit=D.truth_orbit(), start=D.body().normalised_ratios)
    f0 = fit_change(D.observations(None, noise=noise, seed=5), gm=S.GM, t_c=t_c,
                    orbit=D.truth_orbit(), start=D.body().normalised_ratios)
    b1, b0 = f1.bayes_factor(1e-5), f0.bayes_factor(1e-5)
    # on the fit the Laplace form (chi2 difference) and Savage-Dickey (Gaussian d, C) agree to
    # the fit's nonlinearity: LR vs d^T C^-1 d, observed < 1e-3 of LR at these sizes
    assert abs(b1["ln_B01"] - b1["ln_B01_savage_dickey"]) < 1e-3 * max(f1.lr, 1.0)
    assert b1["ln_B10"] > np.log(100.0)      # observed 2.8e4: decisive for "change"
    assert b0["ln_B10"] < 0.0                # observed -27.7: for "no change"
    # Lindley: data with no change (|d| ~ sigma ~ 1e-7 << tau) give ln B01 ~ sum ln(tau /
    # sigma_i) + O(1), so a 100x wider prior adds 6 ln 100 (the O(sigma^2/tau^2) rest < 1e-3)
    wide = f0.bayes_factor(1e-3)["ln_B01"] - b0["ln_B01"]
    assert wide == pytest.approx(6 * np.log(100.0), rel=0.05)
