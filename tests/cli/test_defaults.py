"""The path a user takes (issue 16 item 3): `flybyinv simulate` then `flybyinv invert` with no
method flags, on a body that is not a built-in, and on a tracked plan's track files."""

import json

import numpy as np
import pytest

from flybyinv.cli import main

# An elongated rubble pile (Izz/Ixx ~ 3.2; not a built-in), the paper's flyby from 5.3e7 m so
# the run is short, baseline noise on perigee +- 8000 s at 10 s.
ELONGATED = """\
[body]
shape = "ellipsoid"
semi_axes = [250.0, 110.0, 100.0]
density = "rubble-pile"
total_mass = 2.3e10
n_points = 2000
[orbit]
distance = 5.3e7
[attitude]
spin_axis = [0.3, 0.2, 1.0]
[propagation]
duration = 20000.0
integrator = "dop853"
rtol = 1e-12
[observation]
cadence = 10.0
window = ["perigee-8000", "perigee+8000"]
noise = "paper-baseline"
seed = 5
"""


@pytest.fixture(scope="module")
def elongated(tmp_path_factory):
    d = tmp_path_factory.mktemp("elongated")
    (d / "s.toml").write_text(ELONGATED)
    assert main(["simulate", str(d / "s.toml"), "--out", str(d / "run"), "--quiet"]) == 0
    return d / "run"


@pytest.fixture(autouse=True)
def _clean_capture(capsys):
    capsys.readouterr()   # a module fixture's simulate output is not the test's


def test_default_invert_is_trusted_and_right_on_a_held_out_body(elongated, capsys):
    rc = main(["invert", str(elongated / "observations.ecsv"), "--body",
               str(elongated / "truth.json"), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["run"]["exit_code"] == 0
    for fam, method in (("inertia", "batch"), ("com_offset", "joint")):
        est = out[fam]
        assert est["method"] == method and est["trusted"], (fam, est["reason"])
        assert est["force_model_source"] == "data" if "force_model_source" in est else True
        sigma = np.sqrt(np.diag(est["covariance"]))
        z = (np.array(est["x"]) - np.array(est["truth"])) / sigma
        # a calibrated estimate is within 4 sigma (p ~ 6e-5 per component)
        assert np.all(np.abs(z) < 4.0), (fam, z)
    assert np.all(np.sqrt(np.diag(out["com_offset"]["covariance"])) <= 1.0)   # metre-level
    assert out["inertia"]["force_model"] == "kepler"


def test_paper_method_gives_the_paper_pair_and_is_not_trusted_without_sigma(elongated, capsys):
    rc = main(["invert", str(elongated / "observations.ecsv"), "--body",
               str(elongated / "truth.json"), "--method", "paper-pso", "--max-iter", "30",
               "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["inertia"]["method"] == "paper-pso" and out["com_offset"]["method"] == "paper-pso"
    assert rc == 1 and not out["inertia"]["trusted"]
    assert out["inertia"]["reason"].startswith("no formal covariance")


def test_a_track_file_alone_is_refused_with_what_it_lacks(tmp_path, capsys):
    """A radar-only track (position, velocity) cannot give the inertia: exit 2 naming what is
    missing, instead of fitting the unobserved (noise-free) attitude columns of old."""
    from flybyinv.core.kepler import kepler_propagate
    from flybyinv.dynamics import Trajectory
    from flybyinv.observe import NoiseModel, write_observations
    from flybyinv.observe.tracking import Track, TrackingPlan, observe_plan

    r0 = np.array([-165344.684, -60869.150, -78313.512]) * 1e3
    v0 = np.array([4.428878, 2.949831, 3.153686]) * 1e3
    t = np.arange(0.0, 3600.0 + 1, 60.0)
    r, v = kepler_propagate(r0, v0, t, 3.986004418e14)
    n = t.size
    tr = Trajectory(t, r, v, np.tile([1.0, 0, 0, 0], (n, 1)), np.tile([0, 0, 5.7e-5], (n, 1)),
                    meta={"epoch_tdb": "2029-04-13T13:30:00"})
    plan = TrackingPlan((Track("radar", ("position", "velocity"), 60.0,
                               noise=NoiseModel(position=1e-7, velocity=1e-7)),))
    radar = observe_plan(tr, np.zeros(3), plan, rng=1)["radar"]
    write_observations(radar, tmp_path / "observations_radar.ecsv")
    rc = main(["invert", str(tmp_path / "observations_radar.ecsv"), "--body",
               "ellipsoid:200,150,120"])
    err = capsys.readouterr().err
    assert rc == 2 and "needs attitude, angular_velocity" in err and "Traceback" not in err


def test_goldstone_plan_end_to_end_with_no_flags(tmp_path, capsys):
    """The realistic plan as a user runs it (issue 16 done-when; 5 seeds in
    ``python -m flybyinv.studies.goldstone_cli``, docs/studies/goldstone-cli/): simulate the
    built-in Goldstone scenario, invert its two track files with no method flags: both
    estimates trusted, within 4 sigma, the offset sigma <= 5 m."""
    out = tmp_path / "gs"
    assert main(["simulate", "apophis-2029-goldstone", "--out", str(out), "--seed", "3",
                 "--quiet"]) == 0
    capsys.readouterr()
    rc = main(["invert", str(out / "observations_radar.ecsv"),
               str(out / "observations_attitude.ecsv"), "--body", str(out / "truth.json"),
               "--json"])
    res = json.loads(capsys.readouterr().out)
    assert rc == 0
    for fam in ("inertia", "com_offset"):
        est = res[fam]
        assert est["trusted"], (fam, est["reason"])
        assert est["force_model"] == "earth_j2+moon+sun"
        sigma = np.sqrt(np.diag(est["covariance"]))
        z = (np.array(est["x"]) - np.array(est["truth"])) / sigma
        assert np.all(np.abs(z) < 4.0), (fam, z)
    assert np.all(np.sqrt(np.diag(res["com_offset"]["covariance"])) <= 5.0)
