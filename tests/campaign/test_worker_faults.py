"""Campaign workers under faults (issue 16, item 6): local pool workers die with a killed
campaign; a Dask worker lost mid-campaign (with the scattered truth it held) is replaced and
the campaign finishes with the store it would have had."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import psutil
import pytest
from _camp import SRC, TINY, store_content, stored_draws

from flybyinv.campaign.run import run_campaign


def test_pool_workers_die_with_a_killed_campaign(tmp_path):
    store = tmp_path / "s.sqlite"
    env = {**os.environ, "PYTHONPATH": str(SRC), "FLYBYINV_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    code = "import sys; from flybyinv.cli import main; sys.exit(main(sys.argv[1:]))"
    proc = subprocess.Popen([sys.executable, "-c", code, "campaign", str(TINY), "--store",
                             str(store), "--workers", "2", "--draws", "20", "--quiet"],
                            env=env, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    kids = []
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and stored_draws(store) < 1:
            time.sleep(0.05)
        kids = psutil.Process(proc.pid).children(recursive=True)
        assert proc.poll() is None and len(kids) >= 2, "the pool must be working"
        os.kill(proc.pid, signal.SIGKILL)  # the campaign only, not its process group
        proc.wait(timeout=30)
        # each worker looks at its parent every 0.5 s (flybyinv._worker_env.PARENT_POLL_S);
        # 20 s leaves room for a loaded machine, not for a worker that never notices
        _gone, alive = psutil.wait_procs(kids, timeout=20)
        assert not alive, f"{len(alive)} of {len(kids)} children outlived the campaign"
    finally:
        for k in kids:  # on failure: leave nothing running
            try:
                k.kill()
            except psutil.NoSuchProcess:
                pass
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)


def test_a_lost_dask_worker_and_its_scattered_truth_are_replaced(reference_store, tiny,
                                                                 tmp_path):
    # One worker: it holds the only copy of the scattered truth, so killing it loses that too
    # (with two, Dask recovers from the other copy by itself). Its nanny starts a new worker;
    # the campaign scatters the truth again, resubmits the cancelled draws and finishes with
    # the store an uninterrupted run gives (seeds come from each draw's identity).
    distributed = pytest.importorskip("distributed")
    store = tmp_path / "dask.sqlite"
    out: dict = {}
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        victim = next(iter(client.run(os.getpid).values()))

        def campaign():
            try:
                out["run"] = run_campaign(tiny, store, executor=client, progress=False)
            except BaseException as exc:  # noqa: BLE001 - re-raised in the test thread
                out["error"] = exc

        thread = threading.Thread(target=campaign)
        thread.start()
        deadline = time.monotonic() + 120
        while thread.is_alive() and time.monotonic() < deadline and stored_draws(store) < 1:
            time.sleep(0.02)
        at_kill = stored_draws(store)
        os.kill(victim, signal.SIGKILL)
        thread.join(timeout=240)
        assert not thread.is_alive()
    if "error" in out:
        raise out["error"]
    assert 1 <= at_kill < 6, "the kill must land partway through the campaign"
    assert (out["run"].ran, out["run"].total) == (6, 6)
    assert store_content(store) == store_content(reference_store)


def test_two_scenarios_on_dask_each_use_their_own_truth(tiny, tmp_path):
    # a scattered dict was scattered value by value under its own keys ("t", "q", ...): the
    # second scenario's draws ran on the first one's truth (a wrong store, no error)
    distributed = pytest.importorskip("distributed")
    from flybyinv.campaign.executors import SequentialExecutor

    two = tiny.replace(scenarios=tiny.scenarios + ("paper-ellipsoid-radial",), draws=1,
                       configurations=tiny.configurations[:1])
    run_campaign(two, tmp_path / "seq.sqlite", executor=SequentialExecutor(), progress=False)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run_campaign(two, tmp_path / "dask.sqlite", executor=client, progress=False)
    assert store_content(tmp_path / "dask.sqlite") == store_content(tmp_path / "seq.sqlite")
