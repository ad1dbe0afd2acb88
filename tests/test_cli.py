"""CLI: exit codes, error text and files written (the science is tested elsewhere)."""

import json

import pytest

from flybyinv.cli import main


def test_scenarios_lists_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    assert "paper-ellipsoid-uniform" in out and "paper-apophis-rubble-pile" in out
    # each scenario says whether its run reaches perigee (the paper's 1e5 s runs end ~300 s
    # before it), consistently with the scenario's own Kepler perigee
    from flybyinv.scenarios import list_scenarios, load_scenario, perigee_time

    lines = out.splitlines()
    for name in list_scenarios():
        k = next(i for i, line in enumerate(lines) if line.startswith(name + " "))
        s = load_scenario(name)
        tp, duration = perigee_time(s), s.propagation["duration"]
        reach = "passes" if 0 <= tp <= duration else "ends before" if tp > 0 else "starts after"
        assert f"{reach} perigee" in lines[k + 1]


def test_body_json_for_scripts(capsys):
    assert main(["body", "ellipsoid:120,250,170", "--n-points", "3000", "--json"]) == 0
    props = json.loads(capsys.readouterr().out)
    assert props["n_points"] > 2000 and props["total_mass_kg"] == pytest.approx(4.6e10)
    assert set(props["normalised_ratios"]) == {"Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx",
                                               "Iyz/Ixx"}


def test_body_real_shape_file(capsys, shared_data):
    assert main(["body", str(shared_data / "apophis_radar_v233s7.obj"), "--units", "km",
                 "--n-points", "5000"]) == 0
    out = capsys.readouterr().out
    assert "Iyy/Ixx" in out and "density    2.32 g/cm^3" in out


def test_errors_are_messages_not_tracebacks(capsys, tmp_path):
    assert main(["body", str(tmp_path / "missing.obj")]) == 2
    assert "missing.obj" in capsys.readouterr().err
    assert main(["body", "ellipsoid:1,2"]) == 2
    assert "ellipsoid:A,B,C" in capsys.readouterr().err
    assert main(["body", "apophis-like", "--density", "granite"]) == 2
    assert "granite" in capsys.readouterr().err
    assert main(["simulate", "no-such-scenario", "--out", str(tmp_path)]) == 2
    assert "no built-in scenario" in capsys.readouterr().err


def test_simulate_writes_readable_files_with_the_seeded_noise(tmp_path):
    toml = tmp_path / "short.toml"
    toml.write_text('[body]\nshape = "ellipsoid"\nn_points = 2000\n'
                    '[propagation]\nduration = 200.0\n[observation]\nwindow = [0.0, 200.0]\n')
    assert main(["simulate", str(toml), "--out", str(tmp_path / "o"), "--quiet",
                 "--noise", "paper-baseline", "--seed", "3"]) == 0
    import numpy as np

    from flybyinv.observe import observe
    from flybyinv.observe.files import read_observations, read_trajectory

    truth = json.loads((tmp_path / "o" / "truth.json").read_text())
    assert truth["scenario"]["observation"]["seed"] == 3
    traj = read_trajectory(tmp_path / "o" / "trajectory.ecsv")
    obs = read_observations(tmp_path / "o" / "observations.ecsv")
    assert traj.t.size == obs.t.size == 41  # 0..200 s every 5 s
    # the files hold the seeded baseline noise: positions off the noise-free reference-point
    # track by N(0, sigma_r); 123 normalised residuals have std 1 within 4 standard errors
    # (1/sqrt(2*123) = 0.064)
    exact = observe(traj, np.array(truth["body"]["com_offset_m"]))
    z = ((obs.r_o - exact.r_o) / obs.sigma_r).ravel()
    assert abs(z.std() - 1.0) < 0.26 and abs(z.mean()) < 4 / np.sqrt(z.size)
    np.testing.assert_allclose(obs.sigma_r[:, 0], 1e-7 * np.linalg.norm(exact.r_o, axis=1),
                               rtol=1e-6)


def _simulate(tmp_path, name, density="uniform"):
    toml = tmp_path / f"{name}.toml"
    toml.write_text(f'[body]\nshape = "apophis-like"\ndensity = "{density}"\nn_points = 3000\n'
                    '[propagation]\nduration = 40000.0\n[observation]\nwindow = [0.0, 40000.0]\n')
    assert main(["simulate", str(toml), "--out", str(tmp_path / name), "--quiet"]) == 0
    return tmp_path / name


def test_invert_json(tmp_path, capsys):
    d = _simulate(tmp_path, "a")
    capsys.readouterr()
    rc = main(["invert", str(d / "observations.ecsv"), "--body", str(d / "truth.json"),
               "--json"])
    est = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert set(est) == {"inertia", "com_offset", "run", "body"}
    assert est["body"]["volume_m3"] > 0 and len(est["body"]["extents_m"]) == 3  # for interior
    assert est["run"]["exit_code"] == 0 and est["run"]["warnings"] == []
    for fam in (est["inertia"], est["com_offset"]):
        assert {"x", "errors", "fitness", "nit", "wall_time_s"} <= set(fam)
    # the paper window (40,000 s, noise-free): ratios to 1e-5 (issue 3 threshold)
    assert max(abs(e) for e in est["inertia"]["errors"]) < 1e-5


def test_invert_rejects_a_body_file_from_another_scenario(tmp_path, capsys):
    a, b = _simulate(tmp_path, "a"), _simulate(tmp_path, "b", density="bilobed")
    capsys.readouterr()
    assert main(["invert", str(a / "observations.ecsv"), "--body", str(b / "truth.json")]) == 2
    assert "does not match the observations" in capsys.readouterr().err


def test_invert_rejects_nan_observations(tmp_path, capsys):
    d = _simulate(tmp_path, "a")
    text = (d / "observations.ecsv").read_text().splitlines()
    row = next(i for i, line in enumerate(text) if line and not line.startswith("#")) + 5
    cells = text[row].split(" ")
    cells[3] = "nan"
    text[row] = " ".join(cells)
    (d / "bad.ecsv").write_text("\n".join(text) + "\n")
    assert main(["invert", str(d / "bad.ecsv"), "--body", str(d / "truth.json")]) == 2
    err = capsys.readouterr().err
    assert "bad.ecsv" in err and ("NaN" in err or "non-finite" in err)


def test_reproduce_on_the_convex_lightcurve_model(tmp_path, capsys, monkeypatch, shared_data):
    # Issue 3: `reproduce --shape FILE` runs the Apophis cases on a real shape model. The convex
    # model is in normalised units: scale it to a 450 m long axis. One case keeps the test short.
    from flybyinv.studies import ReproduceSettings

    original = ReproduceSettings.quick

    def one_case(**kw):
        return original(**{**kw, "cases": ("paper-apophis-homogeneous",), "n_points": 3000})

    monkeypatch.setattr(ReproduceSettings, "quick", staticmethod(one_case))
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--shape", str(shared_data / "apophis_1014.obj"),
                 "--units", "m", "--scale-to", "450"]) == 0
    results = json.loads((out / "results.json").read_text())
    case = results["cases"][0]
    assert case["body"]["meta"]["shape"] == "apophis_1014"
    assert max(abs(e) for e in case["inertia"]["paper"]["errors"]) <= 1e-5
    assert (out / "report.md").read_text().count("Homogeneous") >= 2


def test_invert_linear_and_joint_recover_the_truth_with_a_covariance(tmp_path, capsys):
    # issue 4 methods through the CLI: closed-form ratios + joint orbit/offset fit. Noise-free
    # paper window, 3000 points: ratios within 1e-5 (issue 3 threshold; measured 1.1e-6 on the
    # off-diagonal ones), offset within 1e-4 m (measured 5e-6 m), each with a positive-definite
    # formal covariance of the right shape; the text output shows the 1-sigma.
    import numpy as np

    d = _simulate(tmp_path, "a")
    capsys.readouterr()
    args = ["invert", str(d / "observations.ecsv"), "--body", str(d / "truth.json"),
            "--method", "linear", "--com-method", "joint"]
    assert main([*args, "--json"]) == 0
    est = json.loads(capsys.readouterr().out)
    assert est["inertia"]["method"] == "linear" and est["com_offset"]["method"] == "joint"
    assert est["inertia"]["success"] and est["com_offset"]["success"]
    assert max(abs(e) for e in est["inertia"]["errors"]) < 1e-5
    assert max(abs(e) for e in est["com_offset"]["errors"]) < 1e-4
    for fam, dim in (("inertia", 5), ("com_offset", 3)):
        cov = np.array(est[fam]["covariance"])
        assert cov.shape == (dim, dim)
        np.testing.assert_allclose(cov, cov.T, rtol=1e-12, atol=0)
        assert np.all(np.linalg.eigvalsh(cov) > 0)
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "[linear" in out and "[joint" in out and " rel" in out
    assert "noise-free data: no σ" in out   # a covariance at the rounding floor is no sigma
    assert main([*args, "--max-iter", "10"]) == 2
    assert "paper-pso method only" in capsys.readouterr().err
