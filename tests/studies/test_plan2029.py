"""The 2029 observing plan (issue 17, item 8): the built-in ``apophis-2029-plan`` simulated and
written (ADES for radar and astrometry, ECSV for lightcurves and images, read back the same),
the plan study's table (information only adds; what each instrument alone can and cannot see)
and its required-accuracy map (at the level it reports, the bound meets the target), and
``flybyinv plan``."""

import itertools
import json
import math

import numpy as np
import pytest

from flybyinv.cli import main
from flybyinv.observe.measurements.ecsv import read_imaging, read_lightcurve
from flybyinv.scenarios import load_scenario, simulate
from flybyinv.scenarios.simulate import build_shape
from flybyinv.studies.plan2029 import (
    _combined,
    _sigmas,
    information_by_instrument,
    markdown,
    plan_study,
)


@pytest.fixture(scope="module")
def plan_sim(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "run"
    sc = load_scenario("apophis-2029-plan").replace(
        propagation={"output_step": 60.0}, observation={"cadence": 60.0, "noise": "none"})
    return simulate(sc, out), out


@pytest.fixture(scope="module")
def study(plan_sim):
    return plan_study(plan_sim[0])


def test_plan_scenario_writes_every_kind_and_reads_it_back(plan_sim):
    sim, out = plan_sim
    assert set(sim.measurements) == {"radar_delay", "radar_doppler", "optical_astrometry",
                                     "photometry", "landmark_imaging"}
    for name in ("measurements.psv", "lightcurves.ecsv", "images.ecsv", "trajectory.bsp"):
        assert (out / name).is_file(), name
    lc = read_lightcurve(out / "lightcurves.ecsv", shape=build_shape(sim.scenario))
    ph = sim.measurements["photometry"]
    assert np.array_equal(lc.magnitude, ph.magnitude) and lc.meta["shape_differs"] is False
    im = read_imaging(out / "images.ecsv")
    assert np.array_equal(im.u, sim.measurements["landmark_imaging"].u)
    # ground photometry only at night: Maunakea/Haleakala at the start, La Palma through perigee
    hours = ph.t / 3600.0
    assert set(ph.station) == {"568", "F51", "950"} and hours.max() < 9.4
    assert np.all(hours[ph.station == "950"] > 7.0)


def test_information_only_adds_and_each_instrument_sees_its_part(study):
    rows = {r["combination"]: r for r in study["table"]}
    order = ["radar", "radar + optical", "radar + optical + photometry",
             "radar + optical + photometry + Ramses"]
    for a, b in itertools.pairwise(order):
        for key in ("offset_m", "ratios_octupole_known", "ratios"):
            assert np.all(np.asarray(rows[b][key]) <= np.asarray(rows[a][key]) * (1 + 1e-6))
    # the uniform ellipsoid's offset is ~0: radar sees no rotation, the ratios are unobservable
    assert not np.any(np.isfinite(rows["radar + optical"]["ratios_octupole_known"]))
    # photometry alone cannot place the orbit; imaging (relative trajectory known) cannot at all
    assert min(rows["photometry alone"]["offset_m"]) > 1e6
    assert not np.any(np.isfinite(rows["Ramses alone"]["offset_m"]))
    full = rows["radar + optical + photometry + Ramses"]
    assert max(full["ratios_octupole_known"]) < 3e-3 and max(full["offset_m"]) < 50.0
    assert min(full["moments3_m"]) > 1e3   # attitude-only data do not reach the octupole


def test_required_levels_meet_their_targets(plan_sim, study):
    names, F, base = information_by_instrument(plan_sim[0])
    kinds = list(F)
    checked = 0
    for e in study["required"]:
        for key, target in (("offset_m", study["targets"]["target_offset_m"]),
                            ("ratios_octupole_known", study["targets"]["target_ratio"])):
            level = e[key]
            if isinstance(level, str):
                continue
            scale = level / base[e["kind"]][0]
            worst = float(np.max(_sigmas(names, _combined(F, kinds, {e["kind"]: scale}))[key]))
            assert worst == pytest.approx(target, rel=1e-6)
            checked += 1
    assert checked >= 4
    req = {e["instrument"]: e for e in study["required"]}
    assert req["radar delay"]["offset_m"] < 0.2           # 5 m needs a better radar than 0.2 µs
    assert req["photometry"]["offset_m"] == "unreachable"
    assert math.isfinite(req["Ramses imaging"]["ratios_octupole_known"])


def test_markdown_and_cli(study, tmp_path):
    text = markdown(study)
    assert text.count("\n| radar") >= 4 and "Ramses imaging | px | 1 |" in text
    out = tmp_path / "plan"
    assert main(["plan", "--out", str(out), "--output-step", "60", "--bound-cadence", "3600",
                 "--target-offset", "5", "--target-ratio", "1e-3",
                 "--target-moments3", "10"]) == 0
    saved = json.loads((out / "plan.json").read_text())
    assert [r["combination"] for r in saved["table"]] == [r["combination"]
                                                         for r in study["table"]]
    assert (out / "plan.md").read_text().startswith("# apophis-2029-plan")
