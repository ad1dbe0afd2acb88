"""Scenario files: built-ins load, every bad field is named, simulate writes its files."""

import json

import numpy as np
import pytest

from flybyinv.errors import ScenarioError
from flybyinv.observe import read_observations, read_trajectory
from flybyinv.scenarios import (
    initial_state,
    list_scenarios,
    load_scenario,
    parse_scenario,
    simulate,
)

BUILTIN = ["paper-apophis-bilobed", "paper-apophis-homogeneous", "paper-apophis-rubble-pile",
           "paper-ellipsoid-radial", "paper-ellipsoid-uniform"]


def test_builtin_scenarios_are_listed_and_valid():
    assert list_scenarios() == sorted([*BUILTIN, "apophis-2029", "apophis-2029-goldstone",
                                       "apophis-2029-radar", "apophis-2029-plan", "apophis-2029-slide",
                                       "aime-reference-asymmetric", "aime-reference-symmetric"])
    for name in BUILTIN:
        s = load_scenario(name)
        assert s.name == name and s.propagation["duration"] == 1e5 and s.propagation["dt"] == 5.0
        assert s.body["total_mass"] == 4.6e10


def test_paper_initial_state_matches_table_2():
    # Table 2: |r| = 5.2504e8 m, |v| = 5029 m/s, |omega| = 5.82e-5 rad/s (exact to rounding).
    ini = initial_state(load_scenario("paper-ellipsoid-uniform"))
    assert np.linalg.norm(ini.r_c) == pytest.approx(5.2504e8, rel=1e-15)
    assert np.linalg.norm(ini.v_c) == pytest.approx(5029.0, rel=1e-15)
    assert np.linalg.norm(ini.omega) == pytest.approx(5.82e-5, rel=1e-15)


@pytest.mark.parametrize("section, key, value, match", [
    ("body", "total_mass", -1.0, r"`body.total_mass` must be > 0"),
    ("body", "total_mass", "heavy", r"`body.total_mass` must be a finite number"),
    ("body", "density", "granite", r"`body.density` must be one of"),
    ("body", "n_points", 10, r"`body.n_points` must be in"),
    ("body", "colour", "grey", r"`body.colour` is not a known field"),
    ("orbit", "perigee", 6e8, r"`orbit.perigee`.*must be below"),
    ("attitude", "spin_axis", [0, 0, 0], r"`attitude.spin_axis` must not be the zero vector"),
    ("attitude", "spin_axis", [1, 2], r"`attitude.spin_axis` must be a list of 3"),
    ("propagation", "dt", 0.0, r"`propagation.dt` must be > 0"),
    ("propagation", "output_step", 7.0, r"`propagation.output_step`.*whole multiple"),
    ("propagation", "integrator", "euler", r"`propagation.integrator` must be one of"),
    ("observation", "window", [0.0, 2e5], r"`observation.window` must satisfy"),
    ("observation", "noise", "loud", r"`observation.noise` must be one of"),
    ("observation", "noise", {"position": -1}, r"`observation.noise` position must be"),
])
def test_bad_fields_are_named(section, key, value, match):
    with pytest.raises(ScenarioError, match=match):
        parse_scenario({section: {key: value}}, source="test.toml")


def test_unknown_section_and_missing_file_field():
    with pytest.raises(ScenarioError, match=r"unknown section \[earth\]"):
        parse_scenario({"earth": {}})
    with pytest.raises(ScenarioError, match=r"`body.file` is required"):
        parse_scenario({"body": {"shape": "file"}})
    with pytest.raises(ScenarioError, match="no built-in scenario 'nope'"):
        load_scenario("nope")


def test_bad_toml_file(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("[body\nshape = 'x'")
    with pytest.raises(ScenarioError, match="broken.toml: not valid TOML"):
        load_scenario(p)


def test_simulate_writes_readable_files(tmp_path):
    s = load_scenario("paper-ellipsoid-uniform").replace(
        body={"n_points": 2000}, propagation={"duration": 500.0}, observation={"window": [0, 500]})
    sim = simulate(s, tmp_path)
    obs = read_observations(tmp_path / "observations.ecsv")
    traj = read_trajectory(tmp_path / "trajectory.ecsv")
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert len(obs) == len(traj) == 101
    # files hold the same numbers as memory, bit for bit (ECSV round-trips float64 exactly)
    assert np.array_equal(obs.r_o, sim.observations.r_o)
    assert np.array_equal(traj.omega, sim.trajectory.omega)
    assert truth["body"]["normalised_ratios"]["Iyy/Ixx"] == sim.body.normalised_ratios[0]
    assert truth["scenario"]["digest"] == s.digest
    # r_o = r_c - R c: the reference point and the centre of mass differ by the true offset
    assert np.allclose(np.linalg.norm(obs.r_o - traj.r_c, axis=1),
                       np.linalg.norm(sim.body.com_offset), rtol=0, atol=1e-6)


def test_same_seed_same_noise(tmp_path):
    s = load_scenario("paper-ellipsoid-uniform").replace(
        body={"n_points": 2000}, propagation={"duration": 100.0},
        observation={"window": [0, 100], "noise": "paper-baseline", "seed": 4})
    a, b = simulate(s), simulate(s)
    c = simulate(s.replace(observation={"seed": 5}))
    assert np.array_equal(a.observations.omega, b.observations.omega)
    assert not np.array_equal(a.observations.omega, c.observations.omega)


def test_slide_scenario_is_detected_by_the_change_fit():
    # apophis-2029-slide: 2e4 kg moved 100 m at perigee + 1 h, Goldstone passes, noise drawn
    # with the scenario's seed; the change test sees it (LR far above chi2(6) at p = 5.7e-7)
    import warnings

    from scipy import stats

    from flybyinv.invert.inertia.change import P5_TWO_SIDED, fit_change
    from flybyinv.studies.change import simulate_with_change
    case, change, tracks = simulate_with_change("apophis-2029-slide")
    assert change.t_c == pytest.approx(case.t_perigee + 3600.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f = fit_change(tracks["attitude"], gm=case.gm, t_c=change.t_c, orbit=case.orbit,
                       perturbations=case.pert, start=case.x11[6:11])
    assert f.lr > stats.chi2.isf(P5_TWO_SIDED, 6)
    true = change.relative(case.body)
    # estimate within 5 sigma of the truth in every component (a Gaussian at 1-sigma level:
    # the 6 components jointly inside 5 sigma fail with probability < 1e-5)
    assert np.all(np.abs(f.delta - true) < 5 * f.sigma)


def test_simulate_flies_the_scenario_mass_change():
    # `flybyinv simulate` of apophis-2029-slide flies its [mass_change] (it flew the rigid body
    # before): its tracks are the study's simulate_with_change's (one perigee source, one
    # propagation; rtol 1e-12: the same integration, round-off only), the rigid run's before
    # t_c, and not after it.
    from flybyinv.studies.change import simulate_with_change
    s = load_scenario("apophis-2029-slide")
    sim = simulate(s)
    case, change, tracks = simulate_with_change(s)
    assert sim.trajectory.meta["mass_change"]["t_c_s"] == pytest.approx(change.t_c, abs=1e-9)
    a, b = sim.tracks["attitude"], tracks["attitude"]
    assert np.array_equal(a.t, b.t)
    assert np.allclose(a.omega, b.omega, rtol=1e-12, atol=0)
    t = np.asarray(sim.trajectory.t)
    before, after = t < change.t_c, t > change.t_c
    w, w_rigid = np.asarray(sim.trajectory.omega), np.asarray(case.traj.omega)
    assert np.allclose(w[before], w_rigid[before], rtol=1e-12, atol=0)
    assert np.max(np.abs(w[after] - w_rigid[after])) > 1e-9 * np.max(np.abs(w_rigid))
