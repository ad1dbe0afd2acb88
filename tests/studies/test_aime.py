"""AIME's reference case as AIME defines it (issue 18): scenarios, forward run, formal sigma.

AIME's paper (Dinsmore & de Wit 2022, arXiv 2210.10754) and the stored copy of its repository
publish the conventions but neither numerical Fisher widths nor the forward run's periods (they
are shown as figures only; docs/aime.md). So the checks here are against independent
computations *in AIME's conventions*: the forward run against a scipy DOP853 integration of
Euler's equation with the MacCullagh torque written here, the formal sigma against a
finite-difference Fisher matrix of AIME's likelihood built on the project's other propagator
(``dynamics.propagate`` with exact mass moments), not the fit's attitude arc.
"""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from flybyinv.errors import EstimationError
from flybyinv.invert.common.aime import aime_gamma
from flybyinv.scenarios import load_scenario
from flybyinv.scenarios.simulate import initial_state
from flybyinv.studies.aime import aime_case, aime_reference, spin_data, truth_vector

GM = 3.986004418e14
R_E_AIME = 6370e3


@pytest.fixture(scope="module")
def asym():
    return aime_case("asymmetric")


@pytest.mark.parametrize("case", ["asymmetric", "symmetric"])
def test_scenarios_are_aimes_case(case):
    sc = load_scenario(f"aime-reference-{case}")
    ini = initial_state(sc)
    r, v = np.linalg.norm(ini.r_c), np.linalg.norm(ini.v_c)
    energy = 0.5 * v * v - GM / r
    h = np.cross(ini.r_c, ini.v_c)
    e_vec = np.cross(ini.v_c, h) / GM - ini.r_c / r
    a = GM / (2 * energy)
    # AIME Sec. 3: perigee 5 R_E (R_E = 6370 km), v_inf 6 km/s, start at 10 r_p; X to perigee,
    # Z the orbit normal (state from typed elements: 1e-9 relative)
    assert a * (np.linalg.norm(e_vec) - 1) == pytest.approx(5 * R_E_AIME, rel=1e-9)
    assert math.sqrt(2 * energy) == pytest.approx(6000.0, rel=1e-9)
    assert r == pytest.approx(50 * R_E_AIME, rel=1e-9)
    assert np.allclose(e_vec / np.linalg.norm(e_vec), [1, 0, 0], atol=1e-9)
    assert np.allclose(h / np.linalg.norm(h), [0, 0, 1], atol=1e-12)
    R = Rotation.from_quat(np.r_[ini.q[1:], ini.q[0]]).as_matrix()
    w_n = R @ ini.omega
    assert 2 * math.pi / np.linalg.norm(w_n) == pytest.approx(9 * 3600, rel=1e-12)
    assert np.allclose(w_n / np.linalg.norm(w_n), np.array([1, 2, -2]) / 3, atol=1e-12)
    # gamma0 = pi/8 as AIME's third z-y-z angle (to rounding of the typed angles, 1e-12)
    assert aime_gamma(ini.q) == pytest.approx(math.pi / 8, abs=1e-12)


def test_aime_gamma_in_flybyinvs_perigee_convention(asym):
    # the review: AIME's pi/8 is 130.93 deg measured from the perigee direction
    assert math.degrees(asym["truth"]["gamma0_perigee"]) == pytest.approx(130.93, abs=0.005)
    assert asym["truth"]["K22"] == pytest.approx(0.052, abs=1e-12)
    assert asym["truth"]["K20"] == pytest.approx(-0.202, abs=1e-12)


def _independent_forward(k22, k20, t_end):
    """Spin period and pole change from scipy's DOP853 (rtol 1e-11): Kepler orbit, MacCullagh
    torque 3 GM / r^5 (r_B x I r_B), AIME's moments (its Eq. moi), AIME's z-y-z start."""
    I = np.array([1 + k20 - 6 * k22, 1 + k20 + 6 * k22, 1 - 2 * k20])
    rp, vinf = 5 * R_E_AIME, 6000.0
    e = 1 + rp * vinf ** 2 / GM
    p = rp * (1 + e)
    nu = -math.acos((p / (10 * rp) - 1) / e)
    rr = p / (1 + e * math.cos(nu))
    vs = math.sqrt(GM / p)
    r0 = rr * np.array([math.cos(nu), math.sin(nu), 0])
    v0 = vs * np.array([-math.sin(nu), e + math.cos(nu), 0])
    s = np.array([1, 2, -2]) / 3
    rot = Rotation.from_euler("ZYZ", [math.atan2(2, 1), math.acos(-2 / 3), math.pi / 8])
    w0 = np.array([0, 0, 2 * math.pi / 32400])

    def rhs(t, y):
        r, v, q, w = y[:3], y[3:6], y[6:10], y[10:]
        q = q / np.linalg.norm(q)
        Rm = Rotation.from_quat(q).as_matrix()          # scipy: x, y, z, w
        rb = Rm.T @ (-r)                                  # Earth seen from the body, in B
        tau = 3 * GM / np.linalg.norm(rb) ** 5 * np.cross(rb, I * rb)
        wdot = (tau - np.cross(w, I * w)) / I
        x, yq, z, ww = q
        # q_dot = 1/2 q (x) (0, w), written for scalar-last q
        qd = 0.5 * np.array([ww * w[0] + yq * w[2] - z * w[1],
                             ww * w[1] + z * w[0] - x * w[2],
                             ww * w[2] + x * w[1] - yq * w[0],
                             -x * w[0] - yq * w[1] - z * w[2]])
        return np.r_[v, -GM * r / np.linalg.norm(r) ** 3, qd, wdot]

    y0 = np.r_[r0, v0, rot.as_quat(), w0]
    sol = solve_ivp(rhs, (0, t_end), y0, method="DOP853", rtol=1e-11, atol=1e-14)
    yf = sol.y[:, -1]
    wn = Rotation.from_quat(yf[6:10] / np.linalg.norm(yf[6:10])).apply(yf[10:])
    pole = math.degrees(math.acos(np.clip(wn @ s / np.linalg.norm(wn), -1, 1)))
    return 2 * math.pi / np.linalg.norm(wn) / 3600, pole


@pytest.mark.parametrize("case,k", [("asymmetric", (0.052, -0.202)), ("symmetric", (0, -0.097))])
def test_forward_run_reproduces_the_spin_change(case, k, asym):
    run = asym if case == "asymmetric" else aime_case(case)
    f = run["forward"]
    assert f["period_start_h"] == pytest.approx(9.0, abs=1e-9)
    p_end, pole = _independent_forward(*k, f["t_end_s"])
    # the tolerances: final period to 1e-3 h, pole change to 0.1 deg
    assert f["period_end_h"] == pytest.approx(p_end, abs=1e-3)
    assert f["pole_change_deg"] == pytest.approx(pole, abs=0.1)
    # and a real spin change, far beyond those tolerances (asymmetric: -0.44 h, 12.5 deg)
    assert abs(f["period_end_h"] - 9.0) > 0.03 and f["pole_change_deg"] > 5


def _fd_fisher(run, names_idx, h):
    """Finite-difference Fisher matrix of AIME's likelihood on ``dynamics.propagate`` (exact
    principal moments, degree-3 moments from AIME's K3m), rate residual only (the pole term
    adds < 1e-7 of the information here: sigma_theta 1e-2 vs sigma_P/P 1e-7)."""
    from flybyinv.body.from_inertia import body_from_inertia
    from flybyinv.core.multiindex import index_of
    from flybyinv.dynamics.initial import InitialState
    from flybyinv.dynamics.models import RK4, gravity_from_name
    from flybyinv.dynamics.propagate import propagate
    from flybyinv.invert.common import moments3 as M3
    from flybyinv.invert.common.aime import aime_attitude, ratios_from_k2, u_from_k3

    traj = run["trajectory"]
    spin0 = run["spin0"]
    x_true = truth_vector(run, "aime")

    def rates(x):
        k22, k20 = x[1], x[2]
        rr = ratios_from_k2(k22, k20)
        ixx = 1e17
        u = u_from_k3(x[3:10], k22, k20, 1000.0)
        t3 = ixx * (M3.observable_basis() @ u)
        hm = np.zeros(35)
        deg3 = [(3, 0, 0), (2, 1, 0), (2, 0, 1), (1, 2, 0), (1, 1, 1), (1, 0, 2), (0, 3, 0),
                (0, 2, 1), (0, 1, 2), (0, 0, 3)]
        for val, al in zip(t3, deg3):
            hm[index_of(*al)] = val
        body = body_from_inertia(principal_moments=ixx * np.r_[1.0, rr], total_mass=1e12,
                                 higher_moments=hm, n_points=500)
        q0 = aime_attitude(spin0, x[0])
        ini = InitialState(np.asarray(traj.r_c[0]), np.asarray(traj.v_c[0]), q0,
                           np.array([0, 0, np.linalg.norm(spin0)]))
        tr = propagate(body, ini, float(traj.t[-1]), gravity=gravity_from_name("mass-moments", 3),
                       translation="kepler", integrator=RK4(20.0), output_step=120.0, gm=GM)
        return np.linalg.norm(np.asarray(tr.omega), axis=1)   # |omega_N| = |omega_B|

    cols = []
    for i in names_idx:
        e = np.zeros(10)
        e[i] = h[i]
        cols.append((np.log(rates(x_true + e)) - np.log(rates(x_true - e))) / (2 * h[i]) / 1e-7)
    J = np.column_stack(cols)
    return np.linalg.inv(J.T @ J)


@pytest.mark.slow
def test_formal_sigma_is_aimes_fisher_width(asym):
    rep = aime_reference(case_run=asym, parameters="aime")
    idx = list(range(10))
    h = np.r_[1e-5, 1e-6, 1e-6, [1e-3] * 7]
    cov = _fd_fisher(asym, idx, h)
    for i, n in enumerate(rep["names"]):
        # the issue asks 10 % of AIME's width; the FD Fisher (central differences at ~1-10x
        # the sigmas, RK4 20 s vs the fit's 60 s) agrees with the variational one to 4e-7
        # (measured), so 1e-3 leaves room for the step and difference errors only
        assert rep["formal_sigma"][n] == pytest.approx(math.sqrt(cov[i, i]), rel=1e-3), n


def test_full_set_with_a_tight_spin_prior_converges_to_the_aime_set(asym):
    aime = aime_reference(case_run=asym, parameters="aime")["formal_sigma"]
    free = aime_reference(case_run=asym, parameters="full")["formal_sigma"]
    sig = {}
    for s in (1e-4, 1e-6, 1e-9):
        sig[s] = aime_reference(case_run=asym, parameters="full", pole_prior=s,
                                rate_prior=s * 1e-3)["formal_sigma"]
    for n in aime:
        # free initial spin widens every sigma; a tight prior closes the gap monotonically;
        # at 1e-9 rad (1e-12 rate) the prior's residual leverage is ~1e-6: 1e-4 relative
        assert free[n] >= aime[n] * (1 - 1e-6), n
        assert sig[1e-4][n] >= sig[1e-6][n] * (1 - 1e-6) >= sig[1e-9][n] * (1 - 2e-6), n
        assert sig[1e-9][n] == pytest.approx(aime[n], rel=1e-4), n
    # the free spin widens gamma0 the most (pole and roll trade off; the issue: 1.3-15x)
    assert free["gamma0"] / aime["gamma0"] > 5


def test_symmetric_case_says_gamma0_is_unobservable():
    rep = aime_reference("symmetric")
    assert rep["formal_sigma"]["gamma0"] == math.inf
    assert np.isfinite(rep["formal_sigma"]["K20"])


def test_bad_input_is_named(asym):
    with pytest.raises(EstimationError, match="parameters"):
        aime_reference(case_run=asym, parameters="bogus")
    with pytest.raises(EstimationError, match="pole_sigma"):
        aime_reference(case_run=asym, parameters="full", pole_prior=0.0, rate_prior=1e-6)
    with pytest.raises(EstimationError, match="rate_sigma_rel"):
        aime_reference(case_run=asym, parameters="full", pole_prior=1e-3, rate_prior=-1.0)
    with pytest.raises(EstimationError, match="full"):
        aime_reference(case_run=asym, parameters="aime", pole_prior=1e-3, rate_prior=1e-6)


def test_cli_json_keys_and_one_line_errors(capsys):
    from flybyinv.cli import main

    assert main(["aime", "--parameters", "aime", "--draws", "0", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    keys = ("gamma0", "K22", "K20", "ReK33", "ImK33", "ReK32", "ImK32", "ReK31", "ImK31", "K30")
    assert all(rep["formal_sigma"][k] > 0 for k in keys)
    assert set(rep["forward"]) >= {"period_start_h", "period_end_h", "period_min_h",
                                   "period_max_h", "pole_change_deg"}
    assert "mc_scatter" not in rep
    info = rep["information"]["sigma"]
    assert all(info["joint_aime"][k] <= info["spin_only_aime"][k] for k in keys[1:])
    assert main(["aime", "--parameters", "full", "--pole-prior-deg", "-1", "--rate-prior",
                 "1e-6"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pole_sigma" in err[0]


def test_monte_carlo_scatter_is_reported(asym):
    rep = aime_reference(case_run=asym, n_draws=3, seed=4)
    assert set(rep["mc_scatter"]) == set(rep["names"])
    # 3 draws: a scatter within a factor 4 of sigma (chi with 2 dof: P(< 1/4 or > 4) < 1e-3
    # per parameter, 10 parameters)
    for n in rep["names"]:
        assert 0.25 < rep["mc_scatter"][n] / rep["formal_sigma"][n] < 4, n
    assert rep["mc_status_counts"] == {"1": 3}


def test_spin_data_is_seeded(asym):
    a = spin_data(asym, rng=5).omega_n
    b = spin_data(asym, rng=5).omega_n
    assert np.array_equal(a, b) and not np.array_equal(a, spin_data(asym, rng=6).omega_n)
