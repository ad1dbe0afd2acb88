"""Every flag of the setup and inversion subcommands is run by a test here (issue 7: "a test
runs each CLI flag").

Each test names the flags it exercises with ``@covers``; ``test_every_flag_is_run`` fails when
a subcommand gains a flag that no test runs.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from flybyinv.cli import build_parser, main
from flybyinv.observe import read_observations

COVERED: set = set()


def covers(command, *flags):
    def mark(fn):
        COVERED.update((command, f) for f in flags)
        return fn
    return mark


def _parser_flags():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    out = {("flybyinv", f) for a in parser._actions for f in a.option_strings
           if f not in ("-h", "--help")}
    for name, p in sub.choices.items():
        for a in p._actions:
            if a.option_strings:
                out.update((name, f) for f in a.option_strings if f not in ("-h", "--help"))
    return out


COMMANDS_HERE = {"flybyinv", "reproduce", "invert", "scenarios", "simulate", "body"}
"""Subcommands whose flags this module runs (campaign, report, campaigns, interior, validate
are tested with their own modules)."""


def test_every_flag_is_run():
    missing = sorted(f for f in _parser_flags() - COVERED if f[0] in COMMANDS_HERE)
    assert not missing, f"flags no test runs: {missing}"


@covers("flybyinv", "--version")
def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0 and capsys.readouterr().out.startswith("flybyinv ")


# -- body -------------------------------------------------------------------------------------

@covers("body", "--units", "--n-points", "--json")
def test_body_units_json(capsys, data_dir):
    assert main(["body", str(data_dir / "apophis_radar_v233s7.obj"), "--units", "km",
                 "--n-points", "3000", "--json"]) == 0
    cap = capsys.readouterr()
    props = json.loads(cap.out)
    s = props["summary"]
    # radar model (Brozovic et al.): ~0.34 km equivalent diameter, so 2.3 g/cm^3 at 4.6e10 kg
    assert s["volume_m3"] == pytest.approx(1.98e7, rel=0.01)
    assert s["bulk_density_g_cm3"] == pytest.approx(4.6e10 / s["volume_m3"] / 1000, rel=1e-12)
    assert 2500 < props["n_points"] < 3500 and s["warnings"] == []
    assert "PlausibilityWarning" not in cap.err


@covers("body", "--mass", "--density")
def test_body_mass_and_density(capsys):
    # 4.6e13 kg in 2.77e7 m^3 = 1660 g/cm^3: implausible, named in the warning
    assert main(["body", "apophis-like", "--mass", "4.6e13", "--density", "radial",
                 "--n-points", "2000"]) == 0
    cap = capsys.readouterr()
    assert "radial" in cap.out and "mass       4.6e+13 kg" in cap.out
    assert "PlausibilityWarning" in cap.err and "bulk density 1.66e+03 g/cm^3" in cap.err


@covers("body", "--scale-to")
def test_body_scale_to(capsys, data_dir):
    assert main(["body", str(data_dir / "apophis_1014.obj"), "--units", "m", "--scale-to", "450",
                 "--n-points", "2000", "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)["summary"]
    assert s["longest_extent_m"] == pytest.approx(450.0, rel=1e-9)
    assert s["warnings"] == [] and "PlausibilityWarning" not in cap.err


# -- simulate ---------------------------------------------------------------------------------

@covers("simulate", "--out", "--shape", "--units", "--scale-to", "--n-points", "--mass",
        "--noise", "--seed", "--quiet")
def test_simulate_overrides(tmp_path, capsys, short_toml, data_dir):
    out = tmp_path / "o"
    assert main(["simulate", str(short_toml), "--out", str(out), "--quiet",
                 "--shape", str(data_dir / "apophis_1014.obj"), "--units", "m",
                 "--scale-to", "400", "--n-points", "2000", "--mass", "3e10",
                 "--noise", "position=50m,velocity=1mm/s,attitude=20arcsec,omega=1e-9rad/s",
                 "--seed", "5"]) == 0
    assert "propagating" not in capsys.readouterr().err  # --quiet: no progress bar
    truth = json.loads((out / "truth.json").read_text())
    sc = truth["scenario"]
    assert sc["body"]["total_mass"] == 3e10 and sc["body"]["scale_to"] == 400.0
    assert sc["body"]["units"] == "m" and sc["observation"]["seed"] == 5
    assert 1500 < truth["body"]["n_points"] < 2500
    obs = read_observations(out / "observations.ecsv")
    # absolute levels in SI; 20 arcsec = 9.696e-5 rad
    assert np.allclose(obs.sigma_r, 50.0) and np.allclose(obs.sigma_v, 1e-3)
    assert np.allclose(obs.sigma_omega, 1e-9) and np.allclose(obs.sigma_att, 20 * np.pi / 648000)


@covers("simulate", "--window")
def test_simulate_window_relative_to_perigee(tmp_path, perigee_run, capsys):
    truth = json.loads((perigee_run / "truth.json").read_text())
    tp = truth["perigee"]["time_s"]
    assert truth["perigee"]["in_run"] and truth["closest_approach"]["is_perigee"]
    obs = read_observations(perigee_run / "observations.ecsv")  # TOML: perigee-4000 ... +4000
    assert obs.t[0] >= tp - 4000 - 1e-6 and obs.t[0] - (tp - 4000) <= 5.0  # 5 s output step
    assert obs.t[-1] <= tp + 4000 + 1e-6 and (tp + 4000) - obs.t[-1] <= 5.0
    toml = perigee_run.parent / "perigee.toml"
    out = tmp_path / "w"
    assert main(["simulate", str(toml), "--out", str(out), "--quiet", "--noise", "baseline*10",
                 "--window", "perigee-100", "perigee+100"]) == 0
    stdout = capsys.readouterr().out
    assert "perigee 3.8e+07 m" in stdout
    obs = read_observations(out / "observations.ecsv")
    assert abs(obs.t[0] - (tp - 100)) <= 5.0 and abs(obs.t[-1] - (tp + 100)) <= 5.0
    # baseline*10: relative 1e-6 of |r| per component
    rel = obs.sigma_r[:, 0] / np.linalg.norm(obs.r_o, axis=1)
    assert np.allclose(rel, 1e-6, rtol=1e-3)  # sigma from the true |r|, obs from the noisy one


# -- invert -----------------------------------------------------------------------------------

def _invert(perigee_run, *extra):
    return ["invert", str(perigee_run / "observations.ecsv"), "--body",
            str(perigee_run / "truth.json"), *extra]


@covers("invert", "--body", "--method", "--com-method", "--window", "--json")
def test_invert_window_and_labels(perigee_run, capsys):
    # octupole_bound=0: this test is about windows and labels, not the octupole check
    assert main(_invert(perigee_run, "--method", "linear", "--com-method", "joint",
                        "--window", "perigee-3000", "perigee+3000", "--json",
                        "--option", "octupole_bound=0")) == 0
    out = json.loads(capsys.readouterr().out)
    tp = json.loads((perigee_run / "truth.json").read_text())["perigee"]["time_s"]
    # perigee from the first observed state's Kepler orbit: the reference point is ~15 m from the
    # COM, so the time differs from the true one by ~ms
    assert out["run"]["perigee_time_s"] == pytest.approx(tp, abs=0.1)
    assert out["run"]["window_s"] == pytest.approx([tp - 3000, tp + 3000], abs=0.1)
    lab_i, lab_c = out["inertia"]["labels"], out["com_offset"]["labels"]
    assert lab_i["error_kind"] == ["relative"] * 5 and lab_c["error_kind"] == ["absolute"] * 3
    assert lab_c["value_unit"] == "m" and lab_c["sigma_unit"] == "m"
    assert out["run"]["exit_code"] == 0 and out["inertia"]["success"]


@covers("invert", "--units")
def test_invert_with_a_shape_body(perigee_run, capsys, data_dir):
    # a shape as --body: only its bounding box (km file) bounds the offset search; no truth
    assert main(["invert", str(perigee_run / "observations.ecsv"),
                 "--body", str(data_dir / "apophis_radar_v233s7.obj"), "--units", "km",
                 "--method", "linear", "--com-method", "joint", "--json",
                 "--option", "octupole_bound=0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["inertia"]["errors"] is None and out["inertia"]["labels"]["error_kind"] == \
        ["relative"] * 5


@covers("invert", "--moments3", "--option", "--com-option")
def test_invert_moments3_and_options(perigee_run, capsys):
    for flag, degree in (("on", 3), ("off", 2), ("auto", None)):
        assert main(_invert(perigee_run, "--method", "batch", "--com-method", "joint",
                            "--moments3", flag, "--option", "max_nfev=20",
                            "--com-option", "velocities=false", "--json")) in (0, 1)
        out = json.loads(capsys.readouterr().out)
        value = {"on": True, "off": False, "auto": "auto"}[flag]
        if degree is not None:
            assert out["inertia"]["torque_degree"] == degree
        else:  # auto: the estimator decides from the data, and says which degree it used
            assert out["inertia"]["torque_degree"] in (2, 3)
        # the run records the options that differ from the estimator's defaults ("auto" is
        # batch's), the estimate all of them
        assert out["run"]["options"]["inertia"] == {"max_nfev": 20, **(
            {} if value == "auto" else {"moments3": value})}
        assert out["inertia"]["options"]["moments3"] == value
        assert out["inertia"]["options_class"] == "BatchOptions"
        assert out["com_offset"]["meta"]["velocities"] is False
    # on, with no estimator that has the option: an error, not a silent no-op
    assert main(_invert(perigee_run, "--method", "paper-pso", "--com-method", "joint",
                        "--moments3", "on")) == 2
    assert "neither --method 'paper-pso'" in capsys.readouterr().err
    assert main(_invert(perigee_run, "--method", "linear", "--option", "bogus=1",
                        "--com-method", "joint")) == 2
    assert "bogus" in capsys.readouterr().err
    assert main(_invert(perigee_run, "--option", "max_iter")) == 2
    assert "KEY=VALUE" in capsys.readouterr().err


@covers("invert", "--max-iter", "--seed")
def test_invert_seed_reproducible(perigee_run, capsys):
    runs = []
    for seed in (1, 1, 2):
        main(_invert(perigee_run, "--method", "paper-pso", "--com-method", "joint",
                     "--max-iter", "5", "--seed", str(seed), "--json"))
        runs.append(json.loads(capsys.readouterr().out)["inertia"])
    assert runs[0]["nit"] == 5 and runs[0]["x"] == runs[1]["x"] and runs[0]["x"] != runs[2]["x"]


@covers("invert", "--allow-bound")
def test_invert_exit_code_at_a_bound(perigee_run, capsys, monkeypatch):
    import flybyinv.invert as inv

    real = inv.invert

    def at_bound(*a, **kw):  # the estimator's verdict, as a bound-aware estimator returns it
        res = real(*a, **kw)
        hit = "Iyy/Ixx = 1.2 at the upper bound 1.2 of the search box"
        est = replace(res.inertia, status=-4, message="at a search bound: the optimiser stopped "
                      "at the edge of its box", meta={**res.inertia.meta, "bound_hits": [hit]})
        return replace(res, inertia=est)

    monkeypatch.setattr(inv, "invert", at_bound)
    args = _invert(perigee_run, "--method", "linear", "--com-method", "joint", "--option",
                   "octupole_bound=0")
    assert main(args) == 3
    assert "at a bound" in capsys.readouterr().err
    assert main(args + ["--allow-bound"]) == 0
    assert "at a bound" not in capsys.readouterr().err
    assert main(args + ["--allow-bound", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["inertia"]["at_bound"] is True


# -- reproduce --------------------------------------------------------------------------------

@covers("reproduce", "--out", "--full", "--shape", "--units", "--scale-to", "--seed")
def test_reproduce_flags_reach_the_settings(tmp_path, capsys, monkeypatch, data_dir):
    from flybyinv import report, studies

    seen = {}

    def fake_reproduce(out, settings, progress):
        seen.update(out=out, settings=settings)
        return []

    monkeypatch.setattr(studies, "reproduce", fake_reproduce)
    monkeypatch.setattr(report, "write_reproduction_report",
                        lambda r, s, out: {"report": "r.md", "results": "r.json", "figures": []})
    assert main(["reproduce", "--out", str(tmp_path / "rep"), "--full", "--shape",
                 str(data_dir / "apophis_1014.obj"), "--units", "m", "--scale-to", "450",
                 "--seed", "7"]) == 0
    s = seen["settings"]
    assert seen["out"] == str(tmp_path / "rep") and s.seed == 7 and s.n_points == 20_000
    assert s.shape_units == "m" and s.shape_scale_to == 450.0
    assert s.shape_file.endswith("apophis_1014.obj")
    assert "longest 450 m" in capsys.readouterr().out  # the shape was shown before the run


@covers("invert", "--com-window", "--com-first")
def test_invert_com_window_and_order(perigee_run, capsys):
    assert main(_invert(perigee_run, "--method", "linear", "--com-method", "joint",
                        "--com-window", "perigee-2000", "perigee+2000", "--com-first",
                        "--json", "--option", "octupole_bound=0")) == 0
    out = json.loads(capsys.readouterr().out)
    tp = out["run"]["perigee_time_s"]
    assert out["run"]["com_first"] is True and out["run"]["window_s"] is None
    assert out["run"]["com_window_s"] == pytest.approx([tp - 2000, tp + 2000], abs=1e-9)
    # the offset fit used only its window (4000 s at 5 s: 800 or 801 samples, edges inclusive);
    # the inertia fit all 8000 s, with the fitted offset as its torque arm
    assert out["com_offset"]["meta"]["n_samples_used"] in (800, 801)
    assert out["inertia"]["meta"]["n_samples_window"] in (1600, 1601)
    assert out["inertia"]["meta"]["com_offset_used"] == pytest.approx(out["com_offset"]["x"])


def test_invert_exit_code_at_a_real_bound(perigee_run, capsys):
    # End to end with the estimators' bound check (A1's branch; runs once it is merged): a box
    # whose upper diagonal bound 1.2 excludes the true Iyy/Ixx = 1.376 parks the swarm on it.
    pytest.importorskip("flybyinv.invert.common.trust", reason="bound statuses not merged yet")
    args = _invert(perigee_run, "--method", "paper-pso", "--com-method", "joint",
                   "--max-iter", "50", "--option", "diag_bounds=[0.5,1.2]")
    # the paper's PSO has no formal covariance: untrusted (exit 1) whatever the bound says,
    # and --allow-bound does not forgive that; the bound is still named
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "EstimateWarning" in err and "Iyy/Ixx = 1.2 at the upper bound" in err
    assert "no formal covariance" in err
    assert main(args + ["--allow-bound"]) == 1


@covers("simulate", "--start-offset")
def test_simulate_start_offset_needs_an_epoch(tmp_path, capsys, short_toml):
    # an earlier start propagates back from the scenario's epoch: without one it is refused
    assert main(["simulate", str(short_toml), "--out", str(tmp_path / "o"), "--quiet",
                 "--start-offset", "-100"]) == 2
    assert "`orbit.start_offset` needs `orbit.epoch`" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_invert_linear_bounds_the_octupole_from_the_body(perigee_run, capsys):
    """The body is known to the CLI: linear gets octupole_bound = the body's own |u| plus a 50 %
    density contrast's octupole, and on this +-3000 s perigee arc of the apophis-like body an
    octupole within it could bias the degree-2 ratios by several sigma: a warning naming it and
    exit 1, not a silent "converged"."""
    from flybyinv.invert.common.moments3 import normalised_moments3, observable_basis
    from flybyinv.scenarios import build_scenario_body, parse_scenario

    rc = main(_invert(perigee_run, "--method", "linear", "--com-method", "joint",
                      "--window", "perigee-3000", "perigee+3000", "--json"))
    out = json.loads(capsys.readouterr().out)
    bound = out["run"]["options"]["inertia"]["octupole_bound"]
    truth = json.loads((perigee_run / "truth.json").read_text())
    body = build_scenario_body(parse_scenario(truth["scenario"]["raw"]))
    own = np.linalg.norm(observable_basis().T @ normalised_moments3(body))
    radius = np.max(np.linalg.norm(np.asarray(body.points) - body.com_offset, axis=1))
    assert bound == pytest.approx(own + 0.5 * 5 / 32 * radius, abs=1e-3)  # rounded to 1 mm
    assert rc == 1 and out["inertia"]["status"] == -6
    assert any("octupole within" in w["message"] for w in out["run"]["warnings"])


@covers("invert", "--spin-start", "--apriori-orbit")
def test_invert_instrument_flags_refuse_what_they_cannot_use(perigee_run, capsys, tmp_path):
    # the instrument-file path's flags (run end to end in test_invert_measured.py): a spin
    # start given with state files only, an a-priori orbit that is not an SPK kernel -- each a
    # one-line error naming the flag, exit 2
    obs = str(perigee_run / "observations.ecsv")
    body = str(perigee_run / "truth.json")
    assert main(["invert", obs, "--body", body, "--spin-start", "{}"]) == 2
    err = capsys.readouterr().err
    assert "--spin-start" in err and "Traceback" not in err
    bad = tmp_path / "orbit.bsp"
    bad.write_text("not a kernel\n")
    assert main(["invert", obs, "--body", body, "--apriori-orbit", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "--apriori-orbit" in err and "Traceback" not in err, err
