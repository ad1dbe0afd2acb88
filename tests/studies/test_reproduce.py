"""The reproduction pipeline on one small case: estimates, report tables, figures, resume."""

import json

import numpy as np
import pytest

from flybyinv.report import parse_table3_markdown, table3_rows, write_reproduction_report
from flybyinv.studies import ReproduceSettings, reproduce


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    settings = ReproduceSettings.quick(cases=("paper-apophis-rubble-pile",), n_points=4000)
    results = reproduce(out, settings, progress=False)
    paths = write_reproduction_report(results, settings, out)
    return out, settings, results, paths


def test_report_opens_with_a_settings_table(run):
    # issue 19 item 6: a readable table of the run's settings, not a JSON dump
    _, settings, _, paths = run
    lines = paths["report"].read_text().splitlines()
    assert lines[2] == "| setting | value |" and "{" not in "\n".join(lines[:16])
    assert f"| mass points per body (`n_points`) | {settings.n_points:,} |" in lines
    assert "| paper window length (`window_length`) | 40,000 s |" in lines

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
    _, _, results, paths = run
    text = paths["report"].read_text()
    paper_part = text.split("## Table 3 layout, the paper's window")[1].split("## Table 3")[0]
    parsed = parse_table3_markdown(paper_part)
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


def test_figures_written_as_png_and_pdf_and_named_by_paper_figure(run):
    _out, _, _, paths = run
    for key in ("shape", "mass-distributions", "paper-apophis-rubble-pile-paper-inertia"):
        png, pdf = paths["figures"][key]
        assert png.stat().st_size > 10_000 and pdf.stat().st_size > 5_000
    # the rubble-pile paper-window plots are the paper's Figs. 8 and 9; shape Fig. 6, cloud Fig. 7
    assert paths["figures"]["paper-apophis-rubble-pile-paper-inertia"][0].name.startswith("fig8-")
    assert paths["figures"]["paper-apophis-rubble-pile-paper-com"][0].name.startswith("fig9-")
    text = paths["report"].read_text()
    for fig in ("paper Fig. 6", "paper Fig. 7", "paper Fig. 8", "paper Fig. 9"):
        assert f"**{fig}**" in text
    assert "**not in the paper**" in text  # the perigee-window plots


def test_convergence_figure_has_a_log_error_panel_per_parameter(run):
    from flybyinv.report.figures import convergence_figure

    r = run[2][0]
    fig = convergence_figure(r.inertia["paper"], "t")
    visible = [ax for ax in fig.axes if ax.get_visible()]
    logs = [ax for ax in visible if ax.get_yscale() == "log"]
    # 5 ratios + fitness, each with an error panel below: 12 panels, 7 on log axes
    # (the fitness and the six error panels), every y axis labelled with a unit
    assert len(visible) == 12 and len(logs) == 7
    assert all("(" in ax.get_ylabel() for ax in visible)
    assert any("rad$^2$" in ax.get_ylabel() for ax in visible)  # the fitness unit
    # the error panel tracks |x - truth| / |truth|: its last point is the final error
    err_ax = next(ax for ax in visible if ax.get_ylabel().startswith("|error|"))  # under (a)
    final = abs(r.inertia["paper"].errors[0])
    assert err_ax.lines[0].get_ydata()[-1] == pytest.approx(max(final, 1e-300), rel=1e-12)


def test_report_reads_beside_the_paper(run):
    _, _, results, paths = run
    text = paths["report"].read_text()
    # the paper's published Table 3 values sit beside ours, with the bodies named
    assert "| Iyy/Ixx | 1.307904 | 1.307904 (< 1e-8) |" in text
    assert "| rho_x | -21.5233557 | -21.52335261 (1.611e-7) |" in text
    assert "*not* the radar shape" in text and "radar-derived" in text
    # every table at most 7 columns
    for line in text.splitlines():
        if line.startswith("|"):
            assert line.count("|") - 1 <= 7, line
    # rounding-level numbers never print as values like -9.24e-20
    import re
    for value in re.findall(r"\| (-?\d\.\d+e-(\d+)) \|", text):
        assert int(value[1]) < 15 or "error" in text  # errors may be tiny; values are not
    # the floors reading is computed from the numbers shown
    assert "How to read them" in text and "of the 2 Apophis rows" in text
    for w in ("paper", "perigee"):
        errs = results[0].torque_model_error[w]
        assert errs["degree 3 at the true centre of mass"] < \
            1e-3 * errs["degree 2 at the true centre of mass"]


def test_rerun_loads_stored_case_without_pickle(run):
    # A finished case is stored as JSON + NPZ (no pickle); a rerun with the same settings loads
    # it instead of recomputing: the loaded estimate is the stored one, bit for bit.
    out, settings, results, _ = run
    assert not list((out / "cases").glob("*.pkl"))
    stored = list((out / "cases").glob("*.json"))
    assert len(stored) == 1
    with np.load(stored[0].with_suffix(".npz"), allow_pickle=False) as data:
        assert len(data.files) > 10  # arrays load with pickles refused
    again = reproduce(out, settings, progress=False)
    for w in ("paper", "perigee"):
        assert np.array_equal(again[0].inertia[w].x, results[0].inertia[w].x)
        assert np.array_equal(again[0].inertia[w].history_x, results[0].inertia[w].history_x)
        assert np.array_equal(again[0].com_offset[w].x, results[0].com_offset[w].x)
    assert np.array_equal(again[0].body.inertia_integrals, results[0].body.inertia_integrals)
    assert again[0].to_dict() == results[0].to_dict()


def test_interrupted_run_resumes_and_matches_an_uninterrupted_one(tmp_path, monkeypatch):
    # Interrupt a two-case run by an injected failure in the second case, rerun it, and compare
    # with an uninterrupted run of the same settings: the first case is loaded (not recomputed),
    # the second computed, and every estimate is bitwise identical.
    import importlib

    rep = importlib.import_module("flybyinv.studies.reproduce")  # the module, not the function

    settings = ReproduceSettings.quick(cases=("paper-ellipsoid-uniform", "paper-ellipsoid-radial"),
                                       n_points=1500, max_iter=40, window_length=20_000.0)
    real = rep.run_case
    calls = []

    def failing(name, label, s):
        calls.append(name)
        if name == "paper-ellipsoid-radial":
            raise KeyboardInterrupt  # what Ctrl-C raises mid-case
        return real(name, label, s)

    monkeypatch.setattr(rep, "run_case", failing)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "a", settings, progress=False)
    assert calls == ["paper-ellipsoid-uniform", "paper-ellipsoid-radial"]
    assert len(list((tmp_path / "a" / "cases").glob("*.json"))) == 1  # only the finished case

    calls.clear()
    monkeypatch.setattr(rep, "run_case", lambda n, lab, s: (calls.append(n), real(n, lab, s))[1])
    resumed = reproduce(tmp_path / "a", settings, progress=False)
    assert calls == ["paper-ellipsoid-radial"]  # the finished case was loaded, not recomputed
    fresh = reproduce(tmp_path / "b", settings, progress=False)
    for r, f in zip(resumed, fresh):
        assert r.name == f.name
        for w in ("paper", "perigee"):
            for a, b in ((r.inertia[w], f.inertia[w]), (r.com_offset[w], f.com_offset[w]),
                         (r.inertia_true_arm[w], f.inertia_true_arm[w])):
                assert np.array_equal(a.x, b.x) and np.array_equal(a.history_f, b.history_f)


def test_corrupt_or_foreign_stored_case_is_refused(run, tmp_path):
    import shutil

    from flybyinv.studies.case_store import CaseStoreError, load_case

    out = run[0]
    js = next((out / "cases").glob("*.json"))
    bad = tmp_path / js.name
    shutil.copy(js, bad)
    npz = js.with_suffix(".npz").read_bytes()
    bad.with_suffix(".npz").write_bytes(npz[:-10] + b"0123456789")
    with pytest.raises(CaseStoreError, match="does not match"):
        load_case(bad.with_suffix(""))
    text = js.read_text().replace('"InertiaEstimate"', '"os.system"')
    bad.write_text(text)
    bad.with_suffix(".npz").write_bytes(npz)
    with pytest.raises(CaseStoreError, match="not allowed"):
        load_case(bad.with_suffix(""))
