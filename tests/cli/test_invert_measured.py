"""``flybyinv invert`` on the files ``flybyinv simulate`` writes for a measured scenario (issue
17, item 6): ADES PSV (radar delay/Doppler, astrometry), the attitude track and the SPK kernel
as the a-priori orbit, on a short arc of ``apophis-2029-radar`` (its own tracking tables and
precision; 1000 mass points, 60 s output, 11 h from the scenario's epoch: two astrometry nights
and the first Goldstone pass after perigee)."""

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from _short_radar import END, short_radar_toml

from flybyinv.cli import main


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("measured")
    toml = short_radar_toml(d)
    out = {}
    for name, extra in (("none", ["--noise", "none"]), ("noisy", ["--seed", "3"])):
        assert main(["simulate", str(toml), "--out", str(d / name), "--quiet", *extra]) == 0
        out[name] = d / name
    return out


def invert(run, capsys, *extra):
    capsys.readouterr()
    rc = main(["invert", str(run / "measurements.psv"), str(run / "observations_attitude.ecsv"),
               "--apriori-orbit", str(run / "trajectory.bsp"), "--body", str(run / "truth.json"),
               "--window", "25200", str(END), "--com-window", "0", str(END), "--json", *extra])
    return rc, json.loads(capsys.readouterr().out)


def _z(fam):
    """|x - truth| / sigma per component."""
    return np.abs(np.array(fam["x"]) - np.array(fam["truth"])) / np.array(fam["sigma"])


def test_radar_and_astrometry_files_give_the_offset(runs, capsys):
    # noise-free: the offset back to <= 1e-3 of its sigma (measured ~1e-5: the file resolution,
    # 1 ps and 1 µHz); the ratios to <= 0.5 sigma (measured <= 0.16: the fit's degree-2 torque
    # on a 1000-point truth flown with degree-4 mass moments). The offset's sigma on this arc (~50-80 m) exceeds
    # 5 % of the box (the default trust rule): exit 1, said so, not a silent number.
    rc, out = invert(runs["none"], capsys)
    assert rc == 1 and not out["com_offset"]["trusted"]
    assert "not observable" in out["com_offset"]["reason"]
    assert np.all(_z(out["com_offset"]) <= 1e-3)
    assert np.all(_z(out["inertia"]) <= 0.5) and out["inertia"]["trusted"]
    run = out["run"]
    assert run["com_offset"]["kinds"] == ["optical_astrometry", "radar_delay", "radar_doppler"]
    assert run["com_offset"]["apriori_orbit"].startswith("SPK ")
    assert run["inertia"]["route"].startswith("batch_measured on attitude samples")
    files = {Path(i["file"]).name: i for i in run["inputs"]}
    assert set(files["measurements.psv"]["kinds"]) == {"radar_delay", "radar_doppler",
                                                       "optical_astrometry"}
    assert run["time_base"]["force_model"] == "earth_j2+moon+sun"


def test_noisy_files_offset_within_sigma_and_trusted_under_a_stated_box_rule(runs, capsys):
    # seeded noise at the stated precision (0.2 µs, 0.1 Hz, 0.05" + 0.02"/night): every offset
    # component within 4 sigma (a 3-component test at 4 sigma fails by chance with p ~ 2e-4),
    # trusted with the box rule set to half the box (the user's --com-option).
    rc, out = invert(runs["noisy"], capsys, "--com-option", "std_max_frac=0.5")
    assert rc == 0, out["com_offset"]["reason"]
    assert out["com_offset"]["trusted"] and out["inertia"]["trusted"]
    assert np.all(_z(out["com_offset"]) <= 4.0) and np.all(_z(out["inertia"]) <= 4.0)
    assert out["com_offset"]["status"] == 1 and np.all(np.array(out["com_offset"]["sigma"]) > 0)


def test_a_mix_that_cannot_determine_a_quantity_is_refused(runs, capsys):
    run = runs["none"]
    rc = main(["invert", str(run / "measurements.psv"), "--apriori-orbit",
               str(run / "trajectory.bsp"), "--body", str(run / "truth.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot determine the inertia" in err and err.count("\n") == 1
    rc = main(["invert", str(run / "measurements.psv"), str(run / "observations_attitude.ecsv"),
               "--body", str(run / "truth.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "a-priori orbit" in err


def test_plan_files_with_defaults_choose_the_degree_the_data_need(tmp_path):
    """apophis-2029-plan cut to 11 h (radar, astrometry, photometry, landmark imaging, attitude
    samples), noisy, through `flybyinv invert` with no method flags: the degree-2 attitude fit is
    rejected by its own fit statistics (a 1000-point truth flown with degree-4 dynamics; binned
    p ~ 1e-27 measured), so the default `auto` refits at degree 3, which is accepted, and the
    ratios are within 4 sigma (a Gaussian's 4-sigma band: 6e-5 per component by chance)."""
    plan = short_radar_toml(tmp_path, "apophis-2029-plan")
    run = tmp_path / "run"
    assert main(["simulate", str(plan), "--out", str(run), "--seed", "2"]) == 0
    files = [str(run / f) for f in ("measurements.psv", "lightcurves.ecsv", "images.ecsv",
                                    "observations_attitude.ecsv")]
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["invert", *files, "--apriori-orbit", str(run / "trajectory.bsp"), "--body",
                   str(run / "truth.json"), "--com-option", "std_max_frac=0.5", "--json"])
    d = json.loads(buf.getvalue())
    inertia = d["inertia"]
    choice = inertia["meta"]["torque_degree_choice"]
    assert choice["degree2_status"] == -5 and choice["degree3_status"] == 1, choice
    assert rc == 0 and inertia["trusted"] and d["com_offset"]["trusted"]
    z = (np.array(inertia["x"]) - np.array(inertia["truth"])) / np.array(inertia["sigma"])
    assert np.all(np.abs(z) < 4), z
