"""Issue 23: chunked tasks (a block of draws of one configuration per task) give the store a
one-draw-per-task run gives, on the local pool and on Dask, for any chunk size."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing

import pytest
from _camp import store_content

from flybyinv.campaign.chunking import CHUNK_MAX, ChunkPlanner, chunk_task
from flybyinv.campaign.executors import SequentialExecutor
from flybyinv.campaign.run import run_campaign
from flybyinv.campaign.spec import parse_campaign
from flybyinv.errors import CampaignError

DRAWS = 9
"""Per configuration: more than the fixed chunk of 7, so a configuration spans two chunks."""


@pytest.fixture(scope="module")
def cheap():
    """Two configurations x 9 draws of the cheapest estimator (the joint orbit + offset fit,
    ~0.05 s a draw) on the 1000-point ellipsoid; no Cramér-Rao rows (seconds saved, not what is
    tested)."""
    return parse_campaign({
        "campaign": {"name": "chunks", "scenarios": ["paper-ellipsoid-uniform"], "seed": 5,
                     "draws": DRAWS},
        "scenario": {"overrides": {"body": {"n_points": 1000},
                                   "propagation": {"duration": 20000.0, "dt": 10.0,
                                                   "output_step": 10.0}}},
        "observation": {"cadence": 20.0, "window": [0.0, 20000.0]},
        "estimator": [{"name": "joint", "family": "com_offset", "method": "joint"}],
        "configuration": [{"name": "baseline"}],
        "sweep": [{"name": "pos", "sources": ["position"], "factors": [10]}],
        "crb": {"enabled": False},
    }, source="test")


@pytest.fixture(scope="module")
def one_per_task(cheap, tmp_path_factory):
    path = tmp_path_factory.mktemp("chunk1") / "seq.sqlite"
    r = run_campaign(cheap, path, executor=SequentialExecutor(), progress=False, chunk=1)
    assert r.chunks == (1,) * (2 * DRAWS)
    return store_content(path)


def _check(run, path, reference, chunk):
    assert run.ran == 2 * DRAWS and sum(run.chunks) == 2 * DRAWS
    if chunk == 7:  # 9 draws per configuration: 7 + 2, never across configurations
        assert run.chunks == (7, 2, 7, 2)
    if chunk == "auto":  # one-draw probes first, then blocks from the measured time
        assert run.chunks[0] == 1 and max(run.chunks) > 1, run.chunks
    if chunk is None and run.executor != "dask":  # the pool's default: a draw per task, so
        assert run.chunks == (1,) * (2 * DRAWS)     # an interrupt loses no finished draw
    if chunk is None and run.executor == "dask":  # Dask's default: "auto"
        assert run.chunks[0] == 1 and max(run.chunks) > 1, run.chunks
    assert store_content(path) == reference  # every column but wall_s / finished_utc


@pytest.mark.parametrize("chunk", [1, 7, "auto", None])
def test_pool_store_is_the_same_for_any_chunk(cheap, one_per_task, tmp_path, chunk, pool):
    run = run_campaign(cheap, tmp_path / "pool.sqlite", executor=pool, progress=False,
                       chunk=chunk)
    _check(run, tmp_path / "pool.sqlite", one_per_task, chunk)


@pytest.fixture(scope="module")
def pool():
    """Two spawned workers with the campaign's initializer, shared by the chunk sizes (a pool
    start costs seconds; `workers=2` builds this same pool)."""
    from flybyinv._worker_env import init_worker
    with cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"),
                                initializer=init_worker) as p:
        yield p


def test_owned_pool_with_the_default_chunk(cheap, one_per_task, tmp_path):
    run = run_campaign(cheap, tmp_path / "own.sqlite", workers=2, progress=False)
    assert (run.executor, run.workers) == ("process", 2)
    _check(run, tmp_path / "own.sqlite", one_per_task, None)


def test_dask_store_is_the_same_for_any_chunk(cheap, one_per_task, tmp_path):
    distributed = pytest.importorskip("distributed")
    # an in-process worker (a thread): seconds to start; the scattered truth and the chunk
    # tasks go through the scheduler as on a cluster. One: two worker threads in one process
    # mix up the warnings each draw records (warnings.catch_warnings is process-wide)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        for chunk in (1, 7, None):   # None: the default, auto on Dask
            path = tmp_path / f"dask-{chunk}.sqlite"
            run = run_campaign(cheap, path, executor=client, progress=False, chunk=chunk)
            assert run.executor == "dask"
            _check(run, path, one_per_task, chunk)


def test_resume_after_a_partial_chunked_run(cheap, one_per_task, tmp_path):
    path = tmp_path / "part.sqlite"
    first = run_campaign(cheap, path, executor=SequentialExecutor(), progress=False, chunk=4,
                         max_draws=5)
    assert (first.ran, first.chunks) == (5, (4, 1))
    rest = run_campaign(cheap, path, executor=SequentialExecutor(), progress=False, chunk=4)
    assert (rest.skipped, rest.ran) == (5, 2 * DRAWS - 5)
    assert store_content(path) == one_per_task


def _payloads(n_conf, n_draws):
    return [{"scenario": 0, "configuration": c, "draw": d, "window": [0.0, 1.0],
             "cadence": 1.0, "estimators": [("e", "inertia", "linear", {})]}
            for c in range(n_conf) for d in range(n_draws)]


def test_planner_sizes_from_the_measured_draw_time():
    plan = ChunkPlanner(_payloads(2, 100), workers=2, target_s=5.0)
    first = plan.next_chunk()
    assert len(first) == 1  # nothing measured yet
    plan.record(first[0], 0.5)
    # 5 s / 0.5 s = 10 draws (the tail cap, 199 / 4 = 50, does not bite yet)
    assert len(plan.next_chunk()) == 10
    plan.record(first[0], 0.0)  # mean now 0.25 s -> 20 draws
    assert len(plan.next_chunk()) == 20
    sizes, seen = [], []
    while (ch := plan.next_chunk()) is not None:
        assert len({p["configuration"] for p in ch}) == 1  # one configuration per task
        sizes.append(len(ch))
        seen += [(p["configuration"], p["draw"]) for p in ch]
    assert len(seen) == len(set(seen)) == 200 - 31  # every draw once
    assert sizes[-1] <= 2  # the tail: at most remaining / (2 x workers), rounded up
    fast = ChunkPlanner(_payloads(1, 5000), workers=1)
    fast.record(fast.next_chunk()[0], 1e-9)
    assert len(fast.next_chunk()) == CHUNK_MAX


def test_chunk_task_and_bad_chunk(cheap, tmp_path):
    task = chunk_task(_payloads(1, 3))
    assert task["draws"] == [0, 1, 2] and "draw" not in task
    for bad in (0, -1, 2.5, True, "seven"):
        with pytest.raises(CampaignError, match="`chunk` must be"):
            run_campaign(cheap, tmp_path / "bad.sqlite", progress=False, chunk=bad)
    assert not (tmp_path / "bad.sqlite").exists()  # refused before any store is made
