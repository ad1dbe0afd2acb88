"""Setups that show what they are (issue 7 item 7): size and density printed and checked, every
input validated before any computation, outputs all-or-nothing, "perigee" only when passed."""

import importlib
import json
import math

import pytest

from flybyinv.body import Ellipsoid
from flybyinv.body.summary import plausibility_warnings, summarise
from flybyinv.cli import main

BOUND_TOML = """\
[body]
shape = "ellipsoid"
n_points = 2000
[orbit]
r_c = [5.0e8, 0.0, 0.0]
v_c = [0.0, 500.0, 0.0]     # m/s; escape speed at 5e8 m is 1263 m/s: a bound orbit
[propagation]
duration = 200.0
"""


def test_wrong_units_on_the_radar_model_is_named(capsys, data_dir):
    # Done-when of issue 7: the radar model is in km; read as m it is a 0.43 m body of
    # 2.3e9 g/cm^3. Both numbers are named, with the unit that makes them plausible.
    assert main(["body", str(data_dir / "apophis_radar_v233s7.obj"), "--units", "m",
                 "--n-points", "2000"]) == 0
    err = capsys.readouterr().err
    assert "PlausibilityWarning" in err
    assert "bulk density 2.32e+09 g/cm^3" in err and "size (longest extent) 0.4265 m" in err
    assert "read in km the body would be 426.5 m long with 2.32 g/cm^3" in err


def test_wrong_units_on_the_normalised_model_is_named(capsys, data_dir):
    # the convex model is normalised (~1.9 units long); read as km: 1.9 km, 0.035 g/cm^3
    assert main(["body", str(data_dir / "apophis_1014.obj"), "--units", "km",
                 "--n-points", "2000"]) == 0
    cap = capsys.readouterr()
    assert "PlausibilityWarning" in cap.err and "bulk density 0.035 g/cm^3" in cap.err
    assert "longest 1904.82 m" in cap.out


def test_summary_of_an_ellipsoid_is_its_closed_form():
    a, b, c = 120.0, 250.0, 170.0
    s = summarise(Ellipsoid(a, b, c), 4.6e10)
    volume = 4.0 / 3.0 * math.pi * a * b * c
    # exact shape, so agreement to rounding (1e-12 relative)
    assert s.volume_m3 == pytest.approx(volume, rel=1e-12)
    assert s.extents_m == pytest.approx((2 * a, 2 * b, 2 * c), rel=1e-12)
    assert s.longest_extent_m == pytest.approx(2 * b, rel=1e-12)
    assert s.bulk_density_kg_m3 == pytest.approx(4.6e10 / volume, rel=1e-12)
    assert s.equivalent_diameter_m == pytest.approx(2 * (a * b * c) ** (1 / 3), rel=1e-12)
    assert plausibility_warnings(s) == []


@pytest.mark.parametrize(("shape", "mass", "words"), [
    (Ellipsoid(0.2, 0.3, 0.4), 100.0, "size (longest extent) 0.8 m"),           # 0.3 g/cm^3 too
    (Ellipsoid(6e4, 6e4, 6e4), 1.8e21, "size (longest extent) 1.2e+05 m"),      # 2 g/cm^3
    (Ellipsoid(100.0, 100.0, 100.0), 4.6e10, "bulk density 11 g/cm^3"),         # iron is 7.9
    (Ellipsoid(100.0, 100.0, 100.0), 1.0e9, "bulk density 0.239 g/cm^3"),
])
def test_plausibility_ranges(shape, mass, words):
    assert any(words in w for w in plausibility_warnings(summarise(shape, mass)))


def test_plausibility_range_edges():
    r = (3 * 1.0 / (4 * math.pi)) ** (1 / 3) * 100.0  # volume 1e6 m^3 (to rounding)
    for rho in (500.0, 8000.0):
        inside = rho * (1 + 1e-9) if rho == 500.0 else rho * (1 - 1e-9)
        outside = rho * (1 - 1e-3) if rho == 500.0 else rho * (1 + 1e-3)
        assert plausibility_warnings(summarise(Ellipsoid(r, r, r), inside * 1e6)) == []
        assert len(plausibility_warnings(summarise(Ellipsoid(r, r, r), outside * 1e6))) == 1


def _no_propagation(monkeypatch):
    sim = importlib.import_module("flybyinv.scenarios.simulate")  # not the same-named verb

    def fail(*a, **k):
        raise AssertionError("propagate must not run when an input is bad")

    monkeypatch.setattr(sim, "propagate", fail)


def test_bound_orbit_fails_before_anything_runs_or_is_written(tmp_path, capsys, monkeypatch):
    _no_propagation(monkeypatch)
    toml = tmp_path / "bound.toml"
    toml.write_text(BOUND_TOML)
    assert main(["simulate", str(toml), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "bound.toml" in err and "bound to Earth" in err and "escape speed 1262.7 m/s" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bound.toml"]


@pytest.mark.parametrize(("extra", "words"), [
    (["--window", "perigee-100", "perigee+100"], "`observation.window` ['perigee-100'"),
    (["--window", "0", "perig"], "edge 'perig'"),
    (["--noise", "position=5furlong"], "--noise: position='5furlong': unknown unit"),
    (["--noise", "baseline,position=50m"], "mixes relative"),
    (["--shape", "missing.obj"], "missing.obj"),
])
def test_bad_inputs_fail_before_propagation(tmp_path, capsys, monkeypatch, short_toml, extra,
                                            words):
    _no_propagation(monkeypatch)
    assert main(["simulate", str(short_toml), "--out", str(tmp_path / "o"), "--quiet",
                 *extra]) == 2
    assert words in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_outputs_are_all_or_nothing(tmp_path, capsys, monkeypatch, short_toml):
    sim = importlib.import_module("flybyinv.scenarios.outputs")  # where the files are written

    out = tmp_path / "o"
    assert main(["simulate", str(short_toml), "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == {"trajectory.ecsv", "observations.ecsv", "truth.json"}

    def disk_full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(sim, "write_observations", disk_full)
    # an existing folder keeps its complete old files; a new one is not created
    assert main(["simulate", str(short_toml), "--out", str(out), "--quiet", "--seed", "9"]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main(["simulate", str(short_toml), "--out", str(tmp_path / "new"), "--quiet"]) == 2
    assert "No space left" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o", "short.toml"]  # no temp folder


def test_perigee_is_named_only_when_the_run_passes_it(tmp_path, capsys, short_toml):
    assert main(["simulate", str(short_toml), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "closest distance in the run 5.24039e+08 m at t = 200 s" in out
    assert "(the run ends before perigee, t = 100298 s)" in out
    truth = json.loads((tmp_path / "o" / "truth.json").read_text())
    assert truth["perigee"]["in_run"] is False
    assert truth["closest_approach"]["time_s"] == 200.0


def test_reproduce_checks_its_shape_first(tmp_path, capsys, monkeypatch, data_dir):
    from flybyinv import studies

    def never(*a, **k):
        raise AssertionError("reproduce must not start before --shape is checked")

    monkeypatch.setattr(studies, "reproduce", never)
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--shape",
                 str(tmp_path / "missing.obj")]) == 2
    assert "missing.obj" in capsys.readouterr().err

    ran = []
    monkeypatch.setattr(studies, "reproduce", lambda *a, **k: ran.append(1) or [])
    from flybyinv import report
    monkeypatch.setattr(report, "write_reproduction_report",
                        lambda r, s, out: {"report": "r.md", "results": "r.json", "figures": []})
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--shape",
                 str(data_dir / "apophis_radar_v233s7.obj"), "--units", "m"]) == 0
    assert ran and "PlausibilityWarning" in capsys.readouterr().err


def test_estimator_warnings_reach_stderr_and_json(perigee_run, capsys):
    # the paper's Kepler-fit offset is not observable on this 8000 s arc: status -2, a warning,
    # exit 1 (not trusted), and the warning in --json
    rc = main(["invert", str(perigee_run / "observations.ecsv"), "--body",
               str(perigee_run / "truth.json"), "--method", "linear", "--com-method",
               "paper-pso", "--max-iter", "20", "--window", "perigee-3000", "perigee+3000",
               "--json"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert rc == 1 and out["run"]["exit_code"] == 1 and not out["com_offset"]["success"]
    assert "warning: ObservabilityWarning: centre-of-mass offset" in cap.err
    assert "ObservabilityWarning" in [w["class"] for w in out["run"]["warnings"]]
    # --allow-bound forgives a bound, not a failed observability check
    assert main(["invert", str(perigee_run / "observations.ecsv"), "--body",
                 str(perigee_run / "truth.json"), "--method", "linear", "--com-method",
                 "paper-pso", "--max-iter", "20", "--window", "perigee-3000", "perigee+3000",
                 "--allow-bound"]) == 1


def test_invert_checks_the_size_of_a_shape_body(perigee_run, capsys, data_dir):
    # a km file read as m bounds the offset search by a 0.4 m box: named before the fit runs
    rc = main(["invert", str(perigee_run / "observations.ecsv"), "--body",
               str(data_dir / "apophis_radar_v233s7.obj"), "--units", "m", "--method", "linear",
               "--com-method", "joint"])
    err = capsys.readouterr().err
    assert rc in (0, 1)
    assert "PlausibilityWarning" in err and "size (longest extent) 0.4265 m" in err
    assert "read in km the body would be 426.5 m long (check the units)" in err


def test_bad_density_parameters_fail_before_propagation(tmp_path, capsys, monkeypatch):
    _no_propagation(monkeypatch)
    toml = tmp_path / "d.toml"
    toml.write_text('[body]\nshape = "ellipsoid"\nn_points = 2000\ndensity = "radial"\n'
                    '[body.density_params]\ngranite = 3.0\n[propagation]\nduration = 200.0\n')
    assert main(["simulate", str(toml), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "granite" in capsys.readouterr().err and not (tmp_path / "o").exists()
