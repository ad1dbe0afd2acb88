"""The reproduction pipeline on one small case: estimates, report tables, figures, resume."""

import json
import pickle

import numpy as np
import pytest

from flybyinv.campaign import ReproduceSettings, reproduce
from flybyinv.report import parse_table3_markdown, table3_rows, write_reproduction_report


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    settings = ReproduceSettings.quick(cases=("paper-apophis-rubble-pile",), n_points=4000)
    results = reproduce(out, settings, progress=False)
    paths = write_reproduction_report(results, settings, out)
    return out, settings, results, paths


def test_paper_window_meets_issue_thresholds(run):
    # Issue 3: noise-free, prior-box start, paper window: ratios within 1e-5 relative, offset
    # within 1e-4 m (the paper reports < 1e-5 and ~1e-5 m).
    _, _, results, _ = run
    r = results[0]
    assert r.inertia["paper"].meta.get("start", "prior-box") == "prior-box"
    from flybyinv.report.reproduction import max_ratio_error
    assert max_ratio_error(r.inertia["paper"]) <= 1e-5
    assert np.max(np.abs(r.com_offset["paper"].errors)) <= 1e-4
    assert r.windows["paper"] == (0.0, 40_000.0)
    # the perigee window is centred on perigee (within one 5 s sample)
    w = r.windows["perigee"]
    assert abs(0.5 * (w[0] + w[1]) - r.perigee_time) <= 5.0
    assert r.perigee_distance == pytest.approx(3.8e7, rel=1e-3)


def test_report_tables_agree_with_estimates(run):
    out, _, results, paths = run
    text = paths["report"].read_text()
    parsed = parse_table3_markdown(text.split("## Results on a 40,000 s window")[0])
    r = results[0]
    rows = table3_rows([{"label": r.label, "inertia": r.inertia["paper"],
                         "com_offset": r.com_offset["paper"]}])
    for row in rows:
        (t, x, e), = parsed[row["parameter"]]
        (t0, x0, e0), = row["cells"]
        # 9 significant digits for values, 3 for errors: the printed precision
        assert t == pytest.approx(t0, rel=1e-8, abs=1e-12)
        assert x == pytest.approx(x0, rel=1e-8, abs=1e-12)
        assert e == pytest.approx(e0, rel=1e-2, abs=1e-300)
    # results.json holds the same estimates
    data = json.loads(paths["results"].read_text())
    assert data["cases"][0]["inertia"]["paper"]["x"] == list(r.inertia["paper"].x)


def test_figures_written_as_png_and_pdf(run):
    out, _, _, paths = run
    for key in ("shape", "mass-distributions", "paper-apophis-rubble-pile-paper-inertia"):
        png, pdf = paths["figures"][key]
        assert png.stat().st_size > 10_000 and pdf.stat().st_size > 5_000


def test_interrupted_run_resumes_from_stored_cases(run):
    # A finished case is stored atomically; a rerun with the same settings loads it (no
    # recomputation: the loaded estimate is the stored one, bit for bit).
    out, settings, results, _ = run
    stored = list((out / "cases").glob("*.pkl"))
    assert len(stored) == 1
    again = reproduce(out, settings, progress=False)
    assert np.array_equal(again[0].inertia["paper"].x, results[0].inertia["paper"].x)
    with open(stored[0], "rb") as fh:
        assert pickle.load(fh).name == "paper-apophis-rubble-pile"
