"""Campaign statistics and report: numbers from the store, byte-identical tables, figures."""

from __future__ import annotations

import numpy as np
import pytest
from _camp import TINY

from flybyinv.campaign.analysis import required_factor, summarise
from flybyinv.campaign.crb_scan import inverse_information
from flybyinv.report.campaign_report import write_campaign_report


def test_required_factor_interpolates_log_log():
    f = [0.1, 1.0, 10.0]
    # sigma = 1e-7 * factor: the target 1e-6 is met at factor 10 exactly, 3e-7 at 3
    assert required_factor(f, [1e-8, 1e-7, 1e-6], 1e-6) == (10.0, ">")
    v, flag = required_factor(f, [1e-8, 1e-7, 1e-6], 3e-7)
    assert flag == "" and v == pytest.approx(3.0, rel=1e-12)
    assert required_factor(f, [1e-5, 1e-4, 1e-3], 1e-6) == (0.1, "<")


def test_inverse_information_flags_unobservable_directions():
    F = np.diag([4.0, 1e6, 0.0])
    cov = inverse_information(F)
    assert cov[0, 0] == pytest.approx(0.25, rel=1e-14)
    assert cov[1, 1] == pytest.approx(1e-6, rel=1e-12)
    assert np.isinf(cov[2, 2])


def test_statistics_come_from_the_stored_rows(reference_store):
    import sqlite3
    s = summarise(reference_store)
    st = s.stat(0, 1, "joint", "rho_x")      # configuration 1: omega noise only, offset trusted
    con = sqlite3.connect(str(reference_store))
    err = np.array([r[0] for r in con.execute(
        "SELECT e.error FROM estimates e JOIN results r USING (scenario_index, "
        "configuration_index, draw, estimator) WHERE e.configuration_index = 1 AND "
        "e.estimator = 'joint' AND e.parameter = 'rho_x' AND r.status > 0")])
    con.close()
    assert st["n"] == err.size == 3
    assert st["rms"] == pytest.approx(np.sqrt(np.mean(err ** 2)), rel=1e-15)
    assert st["bias"] == pytest.approx(np.mean(err), rel=1e-15)
    # the baseline bound on the offset is finite (all sources noisy), the one-source
    # configuration has a noise-free source and therefore no finite bound
    assert s.stat(0, 0, "joint", "rho_x")["crb"] > 0
    assert s.stat(0, 1, "joint", "rho_x")["crb"] is None
    assert any(a["estimator"] == "Cramér–Rao bound" for a in s.accuracy)


def test_report_tables_are_byte_identical_between_runs(reference_store, tiny, tmp_path):
    from flybyinv.campaign.executors import SequentialExecutor
    from flybyinv.campaign.run import run_campaign

    other = tmp_path / "again.sqlite"
    run_campaign(tiny, other, executor=SequentialExecutor(), progress=False)
    a = write_campaign_report(summarise(reference_store), tmp_path / "a")
    b = write_campaign_report(summarise(other), tmp_path / "b")
    for name in ("comparison", "accuracy", "confirmation", "statuses", "warnings"):
        assert a[name].read_bytes() == b[name].read_bytes(), name
    text = a["report"].read_text()
    assert "Estimator comparison at baseline noise" in text
    assert "Required-accuracy map" in text and "Section 3.3" in text
    stems = {p.stem for p in a["figures"]}
    for prefix in ("fig10-", "fig11-", "fig12-", "calibration-", "accuracy-"):
        assert any(x.startswith(prefix) for x in stems), prefix
    assert all(p.stat().st_size > 1000 for p in a["figures"])
    assert "mean_s" in (tmp_path / "a" / "timings.csv").read_text()


def test_section33_small_campaign_and_its_report_section(reference_store, tmp_path):
    import shutil

    from flybyinv.report.campaign_report import section33_markdown
    from flybyinv.studies.section33 import section33_campaign

    small, full = section33_campaign(), section33_campaign(full=True)
    assert (small.draws, full.draws) == (10, 100)
    assert not any(c.sweep == "accuracy" for c in small.configurations)
    assert {c.name for c in small.configurations} < {c.name for c in full.configurations}
    assert section33_markdown(tmp_path) == []          # nothing run yet: nothing to add
    shutil.copy(reference_store, tmp_path / "store-small.sqlite")
    lines = section33_markdown(tmp_path)
    text = "\n".join(lines)
    assert lines[0].startswith("## Section 3.3") and "the paper's statements" in text
    assert (tmp_path / "report.md").is_file() and (tmp_path / "comparison.csv").is_file()


def test_confirmation_skips_a_configuration_with_no_trusted_estimate(tiny, tmp_path):
    """Regression (the full paper-section-3.3 run): an estimator that flags every draw of an
    accuracy point (the paper's Kepler fit, status -2 throughout) has no RMS there; the report is
    still written, without a confirmation row for it."""
    import sqlite3
    import tomllib

    from flybyinv.campaign.executors import SequentialExecutor
    from flybyinv.campaign.run import run_campaign
    from flybyinv.campaign.spec import parse_campaign

    data = tomllib.loads(TINY.read_text())
    data["campaign"]["draws"] = 2
    data["sweep"].append({"name": "acc", "sources": ["position"], "factors": [10],
                          "others": "baseline"})
    camp = parse_campaign(data, source="tiny+acc")
    store = tmp_path / "acc.sqlite"
    run_campaign(camp, store, executor=SequentialExecutor(), progress=False)
    con = sqlite3.connect(str(store))
    ci = con.execute("SELECT configuration_index FROM configurations WHERE sweep = 'acc'"
                     ).fetchone()[0]
    with con:  # baseline trusted (it sets the efficiency), the accuracy point not at all
        con.execute("UPDATE results SET status = CASE configuration_index WHEN ? THEN -2 "
                    "ELSE 1 END WHERE estimator = 'joint'", (ci,))
    con.close()
    s = summarise(store)
    st = s.stat(0, ci, "joint", "rho_x")
    assert st["rms"] is None and st["crb"] is not None
    assert s.stat(0, 0, "joint", "rho_x")["rms_over_crb"] is not None
    paths = write_campaign_report(s, tmp_path / "rep")
    assert paths["report"].exists()
    assert not [r for r in s.confirmation if r["estimator"] == "joint" and
                r["configuration"].startswith("acc")]
