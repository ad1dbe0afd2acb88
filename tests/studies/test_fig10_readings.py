"""The Fig. 10 readings study (issue 21): its campaign, its statistics and verdicts, its report."""

import json

import numpy as np
import pytest

from flybyinv.campaign.spec import load_campaign
from flybyinv.campaign.store import RATIO_PARAMS
from flybyinv.studies.fig10 import (
    PSO_IN_SMALL,
    claim_verdicts,
    fig10_campaign,
    fig10_results,
    ratio_stats,
    verdict,
)


def test_small_and_full_campaigns():
    small, full = fig10_campaign(), fig10_campaign(full=True)
    assert (small.draws, full.draws) == (10, 50)
    pso = {e.name for e in small.estimators if e.options.get("search") != "exact"}
    assert pso == set(PSO_IN_SMALL)
    # every reading is in both, in closed form at least
    exact = {e.name for e in full.estimators if e.options.get("search") == "exact"}
    assert exact == {e.name for e in small.estimators if e.options.get("search") == "exact"}
    assert len(exact) == len(full.estimators) // 2
    # the draws of "baseline" are those of the Section 3.3 campaign: same seed, scenario and
    # configuration index 0 with the same noise (the spawn key is (scenario, configuration,
    # draw)), and "literal" is estimator 0 there too (the same swarm seed)
    s33 = load_campaign("paper-section-3.3")
    assert (full.seed, full.scenarios) == (s33.seed, s33.scenarios)
    assert full.configurations[0].to_dict()["noise"] == s33.configurations[0].to_dict()["noise"]
    assert full.estimators[0].name == "literal" and s33.estimators[0].method == "paper-pso"
    assert full.estimators[0].options == s33.estimators[0].options == {}


def test_statistics_and_verdicts():
    rng = np.random.default_rng(0)
    e = 2e-4 + 1e-4 * rng.standard_normal(400)
    st = ratio_stats(e, -0.004)
    assert st["bias_se"] == pytest.approx(st["scatter"] / 20.0, rel=1e-14)
    assert st["rms"] == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-14)
    assert st["bias_rel"] == pytest.approx(st["bias"] / 0.004, rel=1e-14)
    # the RMS's standard error from the delta method: sd(e^2) / (2 RMS sqrt(n))
    assert st["rms_se"] == pytest.approx(np.std(e ** 2, ddof=1) / (2 * st["rms"] * 20), rel=1e-12)
    assert verdict([9e-4], [1e-5]) == "yes"
    assert verdict([9.9e-4], [1e-5]) == "borderline"   # within, but not by two SE
    assert verdict([1.1e-3], [1e-5]) == "no"
    stats = {p: ratio_stats(np.full(4, 1e-4) + 1e-6 * np.arange(4), t) for p, t in
             zip(RATIO_PARAMS, (1.3, 1.4, 0.006, 0.01, 0.008))}
    v = claim_verdicts(stats)
    # 1e-4 of Ixx is within 0.1 % of Ixx and of the diagonal ratios, but 1.7 % of Ixy/Ixx;
    # the scatter (1.3e-6) is within either way
    assert v == {"of-Ixx": "yes", "diagonal": "yes", "every-ratio": "no",
                 "scatter-of-Ixx": "yes", "scatter-diagonal": "yes"}
    # the scatter's standard error sd / sqrt(2 (n - 1)) (normal draws)
    assert st["scatter_se"] == pytest.approx(st["scatter"] / np.sqrt(798), rel=1e-14)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The small readings campaign with 3 draws on a 4000-point body, run in this process."""
    from flybyinv.campaign.executors import SequentialExecutor
    from flybyinv.campaign.run import run_campaign

    camp = fig10_campaign(draws=3)
    camp = camp.replace(overrides={**camp.overrides, "body": {"n_points": 4000}})
    out = tmp_path_factory.mktemp("fig10")
    store = out / "store-small.sqlite"
    run_campaign(camp, store, executor=SequentialExecutor(), progress=False)
    return out, store, fig10_results(store)


def test_results_hold_every_reading_with_its_prediction(study):
    _, _, res = study
    rows = {(r["configuration"], r["reading"]): r for r in res["readings"]}
    assert ("omega-from-attitude", "literal") in rows and ("noise-free", "step-250s") in rows
    lit = rows[("baseline", "literal")]
    assert lit["source"] == "pso" and set(lit["estimators"]) == {"pso", "exact"}
    # the swarm and the closed-form minimiser of the same fitness agree (same draws)
    for p in RATIO_PARAMS:
        a, b = (lit["estimators"][k]["stats"][p]["bias"] for k in ("pso", "exact"))
        assert a == pytest.approx(b, rel=1e-6)
    # literally read, the paper's estimator is not within 0.1 % (2.8 % here): the EIV bias;
    # its spread is (0.03 %): the claim read as the histograms' width holds
    assert lit["verdicts"]["diagonal"] == "no"
    assert lit["verdicts"]["scatter-diagonal"] == "yes"
    assert lit["prediction"]["valid"] and np.max(np.abs(lit["prediction"]["z"])) < 10
    # omega differenced from the noisy attitude is outside the expansion and far off
    att = rows[("omega-from-attitude", "literal")]
    assert not att["prediction"]["valid"] and att["verdicts"]["of-Ixx"] == "no"
    assert res["match"] is not None and res["match"].startswith("step-")
    assert rows[("baseline", res["match"])]["verdicts"]["of-Ixx"] == "yes"
    assert "noise_free" in rows[("baseline", res["match"])]


def test_report_files_and_the_reproduction_section(study):
    from flybyinv.report.campaign_report import fig10_readings_markdown

    out, _, res = study
    lines = fig10_readings_markdown(out, out.parent)
    text = "\n".join(lines)
    assert "| paper's claim | reading | our result |" in text
    assert "errors-in-variables prediction" in text and "(the matching reading)" in text
    png = out / "fig10-readings.png"
    assert png.stat().st_size > 20_000 and (out / "fig10-readings.pdf").is_file()
    assert f"]({out.name}/fig10-readings.png)" in text  # linked from the including report
    data = json.loads((out / "fig10-readings.json").read_text())
    assert data["match"] == res["match"] and len(data["samples"]["literal"]["errors"]) == 3
    csv_lines = (out / "fig10-readings.csv").read_text().splitlines()
    assert csv_lines[0].startswith("configuration,reading,angular_velocity_law,estimator")
    assert len(csv_lines) == 1 + 5 * sum(len(r["estimators"]) for r in res["readings"])


def test_flybyinv_report_writes_the_readings_report_for_a_readings_store(study, tmp_path,
                                                                         capsys):
    from flybyinv.cli import main

    _, store, res = study
    assert main(["report", str(store), "--out", str(tmp_path)]) == 0
    assert "readings campaign" in capsys.readouterr().out
    data = json.loads((tmp_path / "fig10-readings.json").read_text())
    assert data["match"] == res["match"] and not (tmp_path / "comparison.csv").exists()
