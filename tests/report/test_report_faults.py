"""``flybyinv report`` under faults (issue 16, item 6): a store without draws is a one-line
error that writes nothing; a report folder never mixes two reports; an interrupted report
leaves no report.md that describes files which are not its own."""

from __future__ import annotations

import json
import shutil
import sqlite3

from flybyinv.cli import main


def _renamed(reference_store, tmp_path, scenario):
    """A copy of the store whose (only) scenario is called ``scenario`` in its definition."""
    copy = tmp_path / "renamed.sqlite"
    shutil.copy(reference_store, copy)
    con = sqlite3.connect(str(copy))
    definition = json.loads(con.execute("SELECT value FROM meta WHERE key = "
                                        "'campaign_json'").fetchone()[0])
    definition["scenarios"] = [scenario]
    with con:
        con.execute("UPDATE meta SET value = ? WHERE key = 'campaign_json'",
                    (json.dumps(definition, sort_keys=True),))
    con.close()
    return copy


def test_a_store_without_draws_is_a_one_line_error_and_writes_nothing(tiny, tmp_path, capsys):
    from flybyinv.campaign.executors import SequentialExecutor
    from flybyinv.campaign.run import run_campaign

    store = tmp_path / "none.sqlite"  # definitions and bounds stored, no draw finished yet
    run_campaign(tiny, store, executor=SequentialExecutor(), progress=False, max_draws=0)
    out = tmp_path / "rep"
    assert main(["report", str(store), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == (f"flybyinv report: error: {store}: no finished draw to report yet (the "
                   "campaign has stored none)")
    assert not out.exists()  # was: half the tables, then a matplotlib error


def test_a_report_into_a_used_folder_leaves_only_its_own_files(reference_store, tmp_path,
                                                                capsys):
    out = tmp_path / "rep"
    assert main(["report", str(reference_store), "--out", str(out)]) == 0
    first = {p.name for p in out.iterdir()}
    assert "fig10-paper-ellipsoid-uniform-inertia.png" in first
    (out / "notes.txt").write_text("the user's own file")
    # another store, whose scenario's name has a dot (a versioned file name)
    other = _renamed(reference_store, tmp_path, "apophis-v2.1.toml")
    assert main(["report", str(other), "--out", str(out)]) == 0
    capsys.readouterr()
    names = {p.name for p in out.iterdir()}
    assert not {n for n in names if "paper-ellipsoid-uniform" in n}  # the first report's
    assert "notes.txt" in names
    # both Fig. 10 panels: "apophis-v2.1-inertia" and "-offset" must not share "apophis-v2.png"
    for fam in ("inertia", "offset"):
        for ext in ("png", "pdf"):
            assert f"fig10-apophis-v2.1-{fam}.{ext}" in names
    linked = {n for n in names if n.endswith((".png", ".pdf"))}
    text = (out / "report.md").read_text()
    assert all(f"({n})" in text for n in linked)  # every figure there is this report's own
    assert len(names) == len(first) + 1


def test_an_interrupted_report_leaves_no_report_md(reference_store, tmp_path, capsys,
                                                   monkeypatch):
    out = tmp_path / "rep"
    assert main(["report", str(reference_store), "--out", str(out)]) == 0
    from flybyinv.report import campaign_figures

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt  # Ctrl-C while the figures are drawn

    monkeypatch.setattr(campaign_figures, "calibration_figure", interrupted)
    assert main(["report", str(reference_store), "--out", str(out)]) == 130
    assert capsys.readouterr().err.strip().endswith("flybyinv report: interrupted")
    assert not (out / "report.md").exists()  # no report.md vouching for a half-written folder
