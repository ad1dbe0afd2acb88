"""Campaign execution: identical stores whatever the executor; SIGKILL and resume; the store."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest
from _camp import SRC, TINY, store_content

from flybyinv.campaign.run import run_campaign
from flybyinv.campaign.store import open_store
from flybyinv.errors import CampaignError


def test_reference_store_is_complete(reference_store, tiny):
    content = store_content(reference_store)
    n_draws = len(list(tiny.tasks()))
    assert len(content["draws"]) == n_draws == 6
    assert len(content["results"]) == 2 * n_draws          # two estimators per draw
    assert len(content["estimates"]) == (5 + 3) * n_draws  # five ratios + three offsets
    assert len({r[:3] for r in content["draws"]}) == n_draws  # every draw exactly once
    assert reference_store.read_bytes()[:16] == b"SQLite format 3\x00"
    for f in reference_store.parent.glob("*.npz"):  # the shared truth: arrays, no pickles
        with np.load(f, allow_pickle=False) as z:
            assert z["t"].ndim == 1 and z["q"].shape[1] == 4


@pytest.mark.parametrize("workers", [1, 2])
def test_local_pool_gives_the_reference_store(reference_store, tiny, tmp_path, workers):
    r = run_campaign(tiny, tmp_path / "pool.sqlite", workers=workers, progress=False)
    assert (r.executor, r.workers, r.ran) == ("process", workers, 6)
    assert store_content(tmp_path / "pool.sqlite") == store_content(reference_store)


def test_dask_local_cluster_gives_the_reference_store(reference_store, tiny, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        r = run_campaign(tiny, tmp_path / "dask.sqlite", executor=client, progress=False)
        # every worker that ran a draw has glibc's thresholds back (the nanny's
        # MALLOC_TRIM_THRESHOLD_ froze them: 1.5x slower draws, bench/bench_campaign.py)
        tuned = client.run(_allocator_tuned)
    assert (r.executor, r.ran) == ("dask", 6)
    assert store_content(tmp_path / "dask.sqlite") == store_content(reference_store)
    assert any(tuned.values()) and all(v in (True, None) for v in tuned.values()), tuned


def _allocator_tuned():
    from flybyinv import _worker_env
    return _worker_env._TUNED[0] if _worker_env._TUNED else None


def test_sigkill_partway_then_resume_matches_an_uninterrupted_run(tiny, tmp_path):
    from flybyinv.campaign.executors import SequentialExecutor

    draws = 10
    ref = tmp_path / "ref.sqlite"
    run_campaign(tiny.replace(draws=draws), ref, executor=SequentialExecutor(), progress=False)
    total = 2 * draws
    store = tmp_path / "killed.sqlite"
    env = {**os.environ, "PYTHONPATH": str(SRC), "FLYBYINV_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    code = "import sys; from flybyinv.cli import main; sys.exit(main(sys.argv[1:]))"
    args = [sys.executable, "-c", code, "campaign", str(TINY), "--store", str(store),
            "--workers", "1", "--draws", str(draws), "--quiet"]
    proc = subprocess.Popen(args, env=env, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    stored, deadline = 0, time.monotonic() + 240
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if store.exists():
                try:
                    con = sqlite3.connect(str(store), timeout=1)
                    stored = con.execute("SELECT COUNT(*) FROM draws").fetchone()[0]
                    con.close()
                except sqlite3.OperationalError:  # tables not created yet
                    stored = 0
                if stored >= 3:
                    break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)   # the campaign and its pool worker
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    db = open_store(store, readonly=True)
    kept = len(db.done_ids())
    db.verify()                               # only whole draws were stored
    db.close()
    assert 3 <= kept < total, "the kill must land partway through the campaign"
    out = subprocess.run(args, env=env, capture_output=True, text=True, timeout=240, check=False)
    assert out.returncode == 0, out.stderr
    assert f"{total - kept} draws run, {kept} already stored" in out.stdout
    content = store_content(store)
    assert len(content["draws"]) == total
    assert content == store_content(ref)      # bitwise: floats compared as stored


def test_rerun_of_a_finished_store_runs_nothing(reference_store, tiny, tmp_path):
    import shutil
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    r = run_campaign(tiny, copy, progress=False)
    assert (r.ran, r.skipped) == (0, 6)


def test_store_refuses_another_campaign_unless_forced(reference_store, tiny, tmp_path):
    import shutil
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    other = tiny.replace(draws=2)
    with pytest.raises(CampaignError, match=r"refusing to mix results: it holds campaign "
                       r"'tiny' \(definition [0-9a-f]+\), not 'tiny'"):
        open_store(copy, other)
    assert store_content(copy) == store_content(reference_store)  # untouched
    open_store(copy, other, force=True).close()
    assert store_content(copy)["draws"] == []


def test_store_refuses_another_code_version(reference_store, tiny, tmp_path):
    import shutil
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    con = sqlite3.connect(str(copy))
    with con:
        con.execute("UPDATE meta SET value = '0.0.1' WHERE key = 'flybyinv_version'")
    con.close()
    with pytest.raises(CampaignError, match=r"written by flybyinv 0\.0\.1"):
        open_store(copy, tiny)


@pytest.mark.parametrize("sql, match", [
    ("UPDATE estimates SET value = 'abc' WHERE rowid = 1", r"corrupt row in `estimates`"),
    ("DELETE FROM estimates WHERE rowid = 2", (r"corrupt row in `results`.*expected 5|"
     r"corrupt row in `results`.*expected 3")),
    ("DELETE FROM results WHERE rowid = 1", r"corrupt row in `draws`"),
    ("UPDATE results SET status = 'ok' WHERE rowid = 1", (r"status or wall_s has the wrong "
     "type")),
])
def test_corrupt_rows_are_named(reference_store, tiny, tmp_path, sql, match):
    import shutil
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    con = sqlite3.connect(str(copy))
    with con:
        con.execute(sql)
    con.close()
    with pytest.raises(CampaignError, match=match):
        run_campaign(tiny, copy, progress=False)


def test_not_a_store(tmp_path, tiny):
    junk = tmp_path / "junk.sqlite"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(CampaignError, match="not a flybyinv campaign store"):
        open_store(junk, tiny)
    with pytest.raises(CampaignError, match="no such campaign store"):
        open_store(tmp_path / "absent.sqlite", readonly=True)


def test_store_refuses_draws_from_edited_code(reference_store, tiny, tmp_path):
    import shutil
    copy = tmp_path / "copy.sqlite"
    shutil.copy(reference_store, copy)
    con = sqlite3.connect(str(copy))
    with con:
        con.execute("UPDATE meta SET value = 'feedfacecafe' WHERE key = 'code_digest'")
    con.close()
    with pytest.raises(CampaignError, match=r"other flybyinv code \(source digest "
                       r"feedfacecafe"):
        open_store(copy, tiny)


def test_linear_in_a_campaign_bounds_the_octupole_by_the_body(monkeypatch):
    """The campaign knows the body (its truth's octupole and bounding box): `linear` gets
    octupole_bound = |u| of the truth + a 50 % density contrast's octupole (5/32 x 0.5 x the
    largest half-extent), the rule `flybyinv invert --body` uses, unless the campaign file
    sets it or fits the moments."""
    import flybyinv.invert as inv
    from flybyinv.campaign import draw

    seen = []

    def fake(obs, **kw):
        seen.append(kw)
        raise RuntimeError("stop here")  # stored as a failed draw; the options are what matter

    monkeypatch.setattr(inv, "invert_inertia", fake)
    truth = {"ratios": np.ones(5), "bounds": np.array([[-120.0, 110.0], [-250.0, 240.0],
                                                       [-170.0, 160.0]])}
    draw._one_estimate(("lin", "inertia", "linear", {}), None, truth, None)
    draw._one_estimate(("lin", "inertia", "linear", {"octupole_bound": 5.0}), None, truth, None)
    draw._one_estimate(("lin", "inertia", "linear", {"moments3": True}), None, truth, None)
    m3 = np.zeros(10)
    m3[0] = 12.0    # T_xxx / Ixx = 12 m: the observable part of that moment adds to the bound
    from flybyinv.invert.common.moments3 import observable_basis
    draw._one_estimate(("lin", "inertia", "linear", {}), None, {**truth, "moments3": m3}, None)
    margin = 0.5 * 5.0 / 32.0 * 250.0
    assert seen[0]["options"].octupole_bound == pytest.approx(margin, rel=1e-15)
    assert seen[1]["options"].octupole_bound == 5.0
    assert seen[2]["options"].octupole_bound is None
    own = np.linalg.norm(observable_basis().T @ m3)
    assert 0 < own < 12.0
    assert seen[3]["options"].octupole_bound == pytest.approx(own + margin, rel=1e-12)


def test_pool_initializer_limits_libraries_loaded_before_it():
    """A spawned worker re-imports the caller's main module first, so numpy's BLAS (and numba)
    may be loaded before the initializer sets the environment: it must still end with one
    thread each (measured: 0.94 s instead of 0.42 s per draw with two oversubscribed workers)."""
    code = ("import numpy, numba\n"
            "from flybyinv._worker_env import init_worker\n"
            "init_worker()\n"
            "from threadpoolctl import threadpool_info\n"
            "n = [i['num_threads'] for i in threadpool_info()]\n"
            "assert n and all(k == 1 for k in n), n\n"
            "assert numba.get_num_threads() == 1\n")
    env = {k: v for k, v in os.environ.items()
           if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                        "NUMBA_NUM_THREADS", "FLYBYINV_NUM_THREADS")}
    env["PYTHONPATH"] = str(SRC)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=False,
                         timeout=120)
    assert out.returncode == 0, out.stderr
