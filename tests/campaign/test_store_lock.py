"""One writer per store (issue 16, item 6): a second campaign on a store gets a one-line error
naming the store and the holder; a report reads while the campaign writes; a killed
campaign's lock does not block the next one."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from _camp import SRC, TINY, cli, stored_draws

from flybyinv.campaign.analysis import summarise
from flybyinv.campaign.store import open_store
from flybyinv.errors import CampaignError


def lock_path(store):
    """``<store>.lock`` (flybyinv.campaign.store_lock.lock_path; spelled out so that this file
    also runs, and fails, on code without locks)."""
    return store.with_name(store.name + ".lock")


def test_a_second_writer_is_refused_naming_the_store_and_the_holder(tiny, tmp_path):
    store = tmp_path / "s.sqlite"
    first = open_store(store, tiny)
    try:
        with pytest.raises(CampaignError, match=rf"{store}: in use by another campaign \(pid "
                           rf"{os.getpid()} on .*, since \d{{4}}-.*lock file {store}\.lock\)"):
            open_store(store, tiny)
        with pytest.raises(CampaignError, match="in use by another campaign"):
            open_store(store, tiny.replace(seed=8), force=True)  # --force does not get past it
        summarise_ok = open_store(store, readonly=True)  # readers take no lock
        summarise_ok.close()
    finally:
        first.close()
    assert not lock_path(store).exists()  # removed by its holder
    open_store(store, tiny).close()  # free again




def test_two_campaigns_on_one_store_a_report_meanwhile_and_a_killed_holder(tiny, tmp_path):
    store = tmp_path / "s.sqlite"
    env = {**os.environ, "PYTHONPATH": str(SRC), "FLYBYINV_NUM_THREADS": "1",
           "NUMBA_NUM_THREADS": "1"}
    code = "import sys; from flybyinv.cli import main; sys.exit(main(sys.argv[1:]))"
    # 2000 draws (~minutes): the first campaign is still writing when the second comes (with 20
    # it finished in the gap on an idle machine and the second found a complete store)
    args = ["campaign", str(TINY), "--store", str(store), "--workers", "1", "--draws", "2000",
            "--quiet"]
    first = subprocess.Popen([sys.executable, "-c", code, *args], env=env,
                             start_new_session=True, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and first.poll() is None and stored_draws(store) < 1:
            time.sleep(0.05)
        assert first.poll() is None and stored_draws(store) >= 1, "the first campaign must be writing"
        second = cli(*args)
        assert second.returncode == 2, (second.stdout, second.stderr)
        err = second.stderr.strip()
        assert "\n" not in err and "Traceback" not in err, err
        assert f"{store}: in use by another campaign (pid {first.pid} on " in err, err
        # the report opens the store read-only: it reads while the campaign writes
        assert summarise(store).stats
        assert first.poll() is None  # still running: the second one changed nothing
    finally:
        os.killpg(first.pid, signal.SIGKILL)  # the campaign and its pool worker
        first.wait(timeout=30)
    # the killed holder's lock file is left behind, naming it; the kernel dropped its lock
    assert f"pid {first.pid} on " in lock_path(store).read_text()
    db = open_store(store, tiny.replace(draws=2000))  # not blocked by the dead holder
    try:
        assert f"pid {os.getpid()} on " in lock_path(store).read_text()
        db.verify()  # only whole draws were stored by either
    finally:
        db.close()
