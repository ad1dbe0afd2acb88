"""``flybyinv campaign`` / ``report`` / ``campaigns``: exit codes, one-line errors, files."""

from __future__ import annotations

import shutil
import sqlite3

import pytest
from _camp import TINY, cli, store_content


def _one_line_error(out, *needles):
    assert out.returncode == 2, (out.stdout, out.stderr)
    err = out.stderr.strip()
    assert "\n" not in err and "Traceback" not in err, err
    for n in needles:
        assert n in err, err


def test_campaigns_lists_the_builtins():
    out = cli("campaigns")
    assert out.returncode == 0
    assert "paper-section-3.3" in out.stdout and "quick" in out.stdout


def test_malformed_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[campaign]\nname = 'x'\ndraws = 'many'\nscenarios = ['paper-ellipsoid-"
                   "uniform']\n")
    out = cli("campaign", bad, "--store", tmp_path / "s.sqlite")
    _one_line_error(out, "`campaign.draws` must be an integer")
    assert not (tmp_path / "s.sqlite").exists()


@pytest.mark.parametrize("old, new, needle", [
    ('method = "joint"', 'method = "kalman"', "`estimator[1].method` must be a registered"),
    ('options = { max_iter = 300, n_particles = 30 }', 'options = { iterations = 3 }',
     "has unknown option 'iterations'"),
])
def test_unknown_estimator_or_option(tmp_path, old, new, needle):
    text = TINY.read_text()
    assert old in text
    f = tmp_path / "c.toml"
    f.write_text(text.replace(old, new))
    out = cli("campaign", f, "--store", tmp_path / "s.sqlite")
    _one_line_error(out, needle)
    assert not (tmp_path / "s.sqlite").exists()


def test_empty_grid(tmp_path):
    text = TINY.read_text()
    cut = text[:text.index("[[configuration]]")] + text[text.index("[accuracy]"):]
    f = tmp_path / "c.toml"
    f.write_text(cut)
    _one_line_error(cli("campaign", f, "--store", tmp_path / "s.sqlite"), "grid is empty")


def test_store_of_another_campaign_then_force(reference_store, tmp_path):
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    before = store_content(copy)
    out = cli("campaign", TINY, "--store", copy, "--draws", "1", "--quiet")
    _one_line_error(out, "refusing to mix results", "--force")
    assert store_content(copy) == before
    out = cli("campaign", TINY, "--store", copy, "--draws", "1", "--quiet", "--force",
              "--workers", "1")
    assert out.returncode == 0, out.stderr
    assert "2 draws run, 0 already stored" in out.stdout


def test_corrupt_row(reference_store, tmp_path):
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    con = sqlite3.connect(str(copy))
    with con:
        con.execute("UPDATE estimates SET sigma = 'x' WHERE rowid = 3")
    con.close()
    _one_line_error(cli("report", copy, "--out", tmp_path / "rep"), "corrupt row in "
                    "`estimates`")
    _one_line_error(cli("campaign", TINY, "--store", copy, "--quiet"), "corrupt row")


def test_unreachable_scheduler_leaves_no_store(tmp_path):
    store = tmp_path / "s.sqlite"
    out = cli("campaign", TINY, "--store", store, "--scheduler", "tcp://127.0.0.1:9",
              "--scheduler-timeout", "2", "--quiet")
    _one_line_error(out, "cannot reach the Dask scheduler at tcp://127.0.0.1:9")
    assert not store.exists()


def test_report_of_a_missing_store(tmp_path):
    _one_line_error(cli("report", tmp_path / "none.sqlite", "--out", tmp_path / "r"),
                    "no such campaign store")


def test_bad_chunk_is_a_one_line_error(tmp_path):
    out = cli("campaign", TINY, "--store", tmp_path / "s.sqlite", "--chunk", "seven")
    _one_line_error(out, "`--chunk` must be 'auto' or an integer >= 1")
    out = cli("campaign", TINY, "--store", tmp_path / "s.sqlite", "--chunk", "0")
    _one_line_error(out, "`chunk` must be 'auto' or an integer >= 1")
    assert not (tmp_path / "s.sqlite").exists()
