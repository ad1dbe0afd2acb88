"""The 2029 study from one call (issue 8 item 7), at --quick sizes (seconds): files, every
reported number from the run, reproducibility, the omitted-term biases and bad input; and the
spin-change study's rules (issue 16 item 5): periods mode by mode, Moon/Sun/J2 in, an early
enough start that the result does not move with it."""

import json
import re

import numpy as np
import pytest

from flybyinv.cli import main
from flybyinv.errors import ScenarioError
from flybyinv.studies.spin_change import (
    _record,
    encounter_start,
    mode_by_mode,
    start_time_check,
    summary,
)
from flybyinv.studies.study2029 import run_study, spin_change_sweep, tracked_scenario


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("study")
    assert main(["study", "apophis-2029", "--out", str(out), "--quick", "--quiet",
                 "--calibrate", "3"]) == 0
    return json.loads((out / "study.json").read_text()), (out / "report.md").read_text(), out


def test_study_writes_json_report_and_figures(quick):
    r, md, out = quick
    for stem in ("spin_change", "offset_bias"):
        assert (out / f"{stem}.png").stat().st_size > 1000 and (out / f"{stem}.pdf").exists()
    assert set(r["spin_change"]["sets"]) == {"pravec2014", "lee2022"}
    assert set(r["spin_change"]["phases_only"]) == {"pravec2014"}
    assert r["inversion"]["inertia"] == {"skipped": "quick run"}
    assert "Skipped (quick run)" in md


def test_every_spin_and_offset_number_in_the_report_is_from_the_run(quick):
    from flybyinv.report.study2029 import _frac, _med, spin_runs

    r, md, _ = quick
    for label, s in spin_runs(r["spin_change"]).items():
        row = next(line for line in md.splitlines() if line.startswith(f"| {label} |"))
        assert _frac(s["modes"].get("SAM->LAM"), s["draws"]) in row
        assert _med(s["all_draws"]["pole_shift_deg"]) in row
        if "SAM" in s["same_mode"]:
            assert _med(s["same_mode"]["SAM"]["p_phi_ratio"]) in row
    chk = r["spin_change"]["start_time_check"]
    assert f"largest |z| = {chk['max_abs_z']:.2f}" in md
    for arc, res in r["inversion"]["offset"].items():
        for label, e in res.items():
            row = next(line for line in md.splitlines()
                       if line.startswith(f"| {arc} | {label} |"))
            assert "(" + ", ".join(f"{x:.3g}" for x in e["sigma_m"]) + ")" in row
    dep = r["force_model_departures"]["models"]["two-body"]
    assert f"{dep['max_separation_in_pass_m'] / 1e3:.3f}" in md


def test_omitted_terms_are_biased_and_flagged(quick):
    # Matched model: status 1, no model warning. Each omitted term: the offset moves by more
    # than 10 sigma of the matched fit and the fit says so (status -5, ModelErrorWarning); the
    # Moon's omission on the arc through the lunar pass dominates (> 1000 sigma; measured
    # ~1e5 at these sizes). Thresholds are far from the measured values on purpose.
    inv = quick[0]["inversion"]
    for arc, res in inv["offset"].items():
        assert res["matched"]["status"] == 1 and not res["matched"]["warnings"]
        for label, e in res.items():
            if label == "matched":
                continue
            assert np.abs(e["bias_sigma"]).max() > 10, (arc, label)
            assert e["status"] == -5 and "ModelErrorWarning" in e["warnings"], (arc, label)
    assert np.abs(inv["offset"]["after"]["without-moon"]["bias_sigma"]).max() > 1000
    # the arc through the lunar pass has more samples and a smaller formal sigma
    assert inv["samples"]["after"] > inv["samples"]["before"]
    assert np.all(np.asarray(inv["offset_sigma_ratio_after_over_before"]) < 1)


def test_calibration_is_reported_from_the_run(quick):
    # 3 re-observations (a smoke size: a claim needs >= 50, see docs/method-notes.md)
    r, md, _ = quick
    cal = r["inversion"]["calibration"]
    assert cal["draws"] == 3 and set(cal) >= {"offset_before", "offset_after"}
    assert "ratios_before" not in cal                      # quick: no batch fits
    for key in ("offset_before", "offset_after"):
        assert len(cal[key]["std_z"]) == 3 and all(0 < s < 10 for s in cal[key]["std_z"])
        assert f"| {key} | (" + ", ".join(f"{x:.2f}" for x in cal[key]["mean_z"]) in md


def test_shape_model_error_adds_at_least_the_registration_offset(quick):
    se = quick[0]["inversion"]["shape_model_error"]
    # the 5 m registration offset is aliased one-to-one with the centre-of-mass offset
    assert np.all(np.asarray(se["consider_sigma"]) >= 5.0 * (1 - 1e-6))
    np.testing.assert_allclose(np.square(se["total_sigma"]),
                               np.square(se["formal_sigma"]) + np.square(se["consider_sigma"]),
                               rtol=1e-12)
    assert "consider sigma" in quick[1]


COARSE = {"rtol": 1e-9, "output_step": 900.0}
"""Coarse sweeps for tests: rtol 1e-9 moves a period ratio by ~1e-10 (measured against 1e-11),
far below any tolerance here; 900 s sampling only thins the osculating-mean windows."""


def test_spin_sweep_is_seeded_and_physical():
    kw = {"sets": ("lee2022",), **COARSE}
    a = spin_change_sweep(3, 7, **kw)["lee2022"]
    b = spin_change_sweep(3, 7, **kw)["lee2022"]
    c = spin_change_sweep(3, 8, **kw)["lee2022"]
    assert a["table"] == b["table"] and a["table"]["phi0_rad"] != c["table"]["phi0_rad"]
    # draw k is seeded by its identity: the first 2 draws of a 3-draw run are a 2-draw run
    d = spin_change_sweep(2, 7, **kw)["lee2022"]
    assert d["table"]["psi0_rad"] == a["table"]["psi0_rad"][:2]
    assert all(x > 0 for x in a["table"]["p_phi_after_h"] + a["table"]["p_psi_after_h"])
    assert all(x >= 0 for x in a["table"]["pole_shift_deg"])
    assert a["sampled"] == [] and a["model"]["terms"] == ["earth_j2", "moon", "sun"]
    assert sum(v["count"] for v in a["modes"].values()) == 3


def test_periods_are_compared_mode_by_mode():
    # A constructed outcome that went to LAM: its P_phi is the long axis's precession period
    # and is not divided by the SAM one; it is counted as a mode change with its binomial sigma
    # and its LAM periods are reported apart. (Today's sweep put its ratio in the P_phi ratios.)
    class Draw:
        p_phi_h, p_psi_h, pole_ecliptic, inertia_ratios = 27.38, 263.0, (250.0, -75.0), (
            0.61, 0.965, 1.0)
        body_phase, phi0 = 0.3, 1.0

    class State:
        psi0, energy_ratio = 0.2, 1.0236

    def change(mode, p_phi_h, p_psi_h):
        return {"before": {"mode": "SAM", "p_phi": 27.38 * 3600, "p_psi": 263.0 * 3600},
                "after": {"mode": mode, "p_phi": p_phi_h * 3600, "p_psi": p_psi_h * 3600},
                "p_phi_ratio": p_phi_h / 27.38, "p_psi_ratio": p_psi_h / 263.0,
                "pole_shift_deg": 12.0, "energy_ratio_change": 0.01}

    rows = [_record(Draw, State, change("SAM", p, 263.0 * p / 27.38)) for p in (20.0, 27.0, 35.0)]
    rows.append(_record(Draw, State, change("LAM", 43.4, 375.0)))
    assert rows[-1]["p_phi_ratio"] is None and rows[-1]["p_phi_after_h"] == 43.4
    s = mode_by_mode(rows)
    assert s["same_mode"]["SAM"]["p_phi_ratio"]["n"] == 3
    assert s["same_mode"]["SAM"]["p_phi_ratio"]["max"] == pytest.approx(35.0 / 27.38)
    assert s["modes"]["SAM->LAM"] == {"count": 1, "n": 4, "fraction": 0.25,
                                      "sigma": pytest.approx(np.sqrt(0.25 * 0.75 / 4))}
    assert s["mode_changed"]["SAM->LAM"]["p_phi_after_h"]["median"] == 43.4
    assert s["all_draws"]["pole_shift_deg"]["n"] == 4
    assert s["lam_fraction"] == 0.25 and s["sam_after"] == 3


def test_sweep_reports_ratios_only_where_the_mode_is_kept():
    # 40 coarse Pravec draws with the published uncertainties include draws that leave SAM
    # (~20 %); none of them has a period ratio, every one that stayed has one.
    r = spin_change_sweep(40, 2029, ("pravec2014",), **COARSE)["pravec2014"]
    t = r["table"]
    kept = [m == "SAM" for m in t["mode_after"]]
    assert 0 < sum(kept) < 40
    assert all((p is not None) == k for p, k in zip(t["p_phi_ratio"], kept))
    assert r["same_mode"]["SAM"]["p_phi_ratio"]["n"] == sum(kept)
    assert r["modes"]["SAM->LAM"]["count"] == 40 - sum(kept) == r["lam_after"]
    assert r["sampled"] == ["p_phi", "p_psi", "inertia_ratios", "pole"]
    assert min(t["ia_over_ic"]) < 0.61 < max(t["ia_over_ic"])


def test_start_is_early_and_the_force_model_is_full():
    # The default start is the scenario's JPL state moved 24 h back with the full model: the
    # full-model perigee is then at the published 21:46:12.74 TDB (to 0.1 s; the scenario notes
    # 21:46:12.744) and 38 011.475 km (to 100 m).
    s = encounter_start()
    assert s["epoch_tdb"] == "2029-04-12T13:30:00.000" and s["start_offset_s"] == -86400.0
    assert s["perigee_s"] - 86400.0 == pytest.approx(8 * 3600 + 16 * 60 + 12.744, abs=0.1)
    assert s["perigee_distance_m"] == pytest.approx(38_011_475.0, abs=100.0)
    assert s["perturbations"].names == ("earth_j2", "moon", "sun")
    # Moon, Sun and J2 change the spin outcome of a draw (orbit and torque), by a small amount
    full = spin_change_sweep(1, 3, ("pravec2014",), **COARSE)["pravec2014"]["table"]
    bare = spin_change_sweep(1, 3, ("pravec2014",), terms=(), **COARSE)["pravec2014"]["table"]
    assert full["psi0_rad"] == bare["psi0_rad"]
    assert 1e-7 < abs(full["energy_ratio_change"][0] - bare["energy_ratio_change"][0]) < 1e-2


def test_result_does_not_move_with_the_start_time():
    # Starts at the scenario epoch (8.28 h before perigee, the former start; 97.9 % of the r^-3
    # impulse to come) and 48 h earlier (99.96 %): the widest pair, so the test has power.
    # 300 coarse draws each, independent seeds, published values (phases only: the
    # distribution a start time can bias). Every compared number -- the SAM->LAM fraction
    # (binomial sigma ~0.02), the medians of the SAM->SAM ratios, pole shift and E/E0 change
    # (order-statistic sigmas) -- agrees within 3 combined sigma (measured: largest |z| 1.1).
    # The run is seeded, so it passes or fails for good; for a correct sampler each |z| > 3 has
    # probability 0.3 %. Uniform-psi phases, the sampling this replaces, give SAM->LAM 0.25 vs
    # 0.11 here (z = 4.6, measured with the same seeds and sizes): the test fails on them.
    kw = {"sets": ("pravec2014",), "uncertainties": False, **COARSE}
    a = spin_change_sweep(300, 1, start_offset=0.0, **kw)["pravec2014"]
    b = spin_change_sweep(300, 2, start_offset=-172800.0, **kw)["pravec2014"]
    chk = start_time_check(a, b)
    assert set(chk["numbers"]) >= {"lam_fraction", "SAM->SAM p_phi_ratio median",
                                   "pole_shift_deg median"}
    assert chk["max_abs_z"] < 3.0, chk["numbers"]
    assert 0.1 < a["lam_fraction"] < 0.3 and 0.1 < b["lam_fraction"] < 0.3


def test_summary_median_sigma_is_the_order_statistic_interval():
    # For a normal sample the order-statistic sigma of the median approaches
    # sqrt(pi / 2) sigma / sqrt(n) = 0.0396 for n = 1000 (10 % tolerance: its own scatter).
    x = np.random.default_rng(0).standard_normal(1000)
    assert summary(x)["median_sigma"] == pytest.approx(np.sqrt(np.pi / 2 / 1000), rel=0.1)
    assert summary([1.0, 2.0])["median_sigma"] is None


def test_bad_input_is_named():
    with pytest.raises(ScenarioError, match=r"`draws` must be an integer >= 1"):
        spin_change_sweep(0)
    with pytest.raises(ScenarioError, match=r"`sets`: unknown spin set 'pravec2015'"):
        spin_change_sweep(1, sets=("pravec2015",))
    with pytest.raises(ScenarioError, match=r"`start_offset` must be <= 0"):
        encounter_start(start_offset=3600.0)
    with pytest.raises(ScenarioError, match=r"not a real-date scenario"):
        tracked_scenario("paper-ellipsoid-uniform")
    with pytest.raises(ScenarioError, match=r"no built-in scenario"):
        run_study("apophis-2030", quick=True)


def test_cli_help_lists_study(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert re.search(r"\bstudy\b", capsys.readouterr().out)
