"""Campaign throughput: end to end with the store, 1 vs 2 workers, Dask vs the local pool.

Measures, in one run and on one machine (ratios from the same run):

1. ``--draws`` (default 100) draws of the ``linear`` inertia estimator at the paper's baseline
   noise (rubble-pile Apophis, the paper's 40,000 s window, 5 s cadence) end to end: truth
   simulation, Cramér–Rao rows, the draws and the SQLite store, on ``--workers`` (default 2)
   local processes (issue 9 target: <= 30 s on 2 cores);
2. draws/s with 1 and 2 local workers on ``--scaling-draws`` draws (target >= 1.7x);
3. the Dask overhead per task: the same draws on a ``distributed.LocalCluster`` of 2
   single-threaded worker processes against the 2-process local pool (target <= 10 %), and of 1
   worker against the 1-process pool (a core left for the scheduler, nanny and client, as on a
   cluster whose scheduler has its own machine).

Worker start-up and the parent's fixed part (truth simulation, Cramér–Rao rows) are excluded
from 2 and 3: the pools are started and warmed (one draw per worker, so every numba kernel is
loaded) before timing, and the fixed part is measured alone and subtracted. Usage::

    FLYBYINV_NUM_THREADS=1 python bench/bench_campaign.py [--draws 100] [--scaling-draws 24]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from _common import paper_window_campaign


def _campaign(draws: int, tag: str):
    return paper_window_campaign(f"bench-{tag}", "linear", draws)


def _timed(campaign, store, **kw):
    from flybyinv.campaign.run import run_campaign

    t0 = time.perf_counter()
    r = run_campaign(campaign, store, progress=False, **kw)
    return r, time.perf_counter() - t0


def _warm_pool(n):
    """A spawn pool with the campaign initializer, its workers started and numba loaded."""
    import concurrent.futures as cf
    import multiprocessing

    from flybyinv._worker_env import init_worker
    pool = cf.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                  initializer=init_worker)
    list(pool.map(_load, range(n)))
    return pool


def _load(_):
    import flybyinv.invert.inertia.linear  # noqa: F401  (numba kernels from the cache)
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--scaling-draws", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-end-to-end", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    print(f"store folder {tmp}")
    if not args.skip_end_to_end:
        r, wall = _timed(_campaign(args.draws, "e2e"), tmp / "e2e.sqlite",
                         workers=args.workers)
        print(f"[1] {r.ran} draws of linear, baseline noise, end to end incl. simulation, "
              f"CRB and store, {args.workers} workers: {wall:.1f} s (target <= 30 s on 2 "
              f"cores); {r.ran / wall:.2f} draws/s")
    n = args.scaling_draws
    # the parent's fixed part (truth simulation, Cramér–Rao rows), subtracted below
    r, fixed = _timed(_campaign(n, "fixed"), tmp / "fixed.sqlite", max_draws=0)
    print(f"[2] fixed part (simulation + Cramér–Rao rows): {fixed:.1f} s")
    per = {}
    for w in (1, 2):
        pool = _warm_pool(w)
        # one draw per worker first: every numba kernel a draw uses loaded in every worker
        _timed(_campaign(2 * w, f"warm-pool{w}"), tmp / f"warm-pool{w}.sqlite", executor=pool)
        r, wall = _timed(_campaign(n, f"pool{w}"), tmp / f"pool{w}.sqlite", executor=pool)
        pool.shutdown()
        per[w] = (wall - fixed) / n
        print(f"[2] local pool, {w} worker(s): {n} draws, {1 / per[w]:.3f} draws/s "
              f"({per[w]:.2f} s per draw)")
    print(f"[2] scaling 2 vs 1 workers: {per[1] / per[2]:.2f}x (target >= 1.7x)")
    try:
        import distributed
    except ImportError:
        print("[3] Dask not installed: skipped")
        return
    for w in (2, 1):
        with distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            client.run(_load, 0)
            _timed(_campaign(2 * w, f"warm-dask{w}"), tmp / f"warm-dask{w}.sqlite",
                   executor=client)
            r, wall = _timed(_campaign(n, f"dask{w}"), tmp / f"dask{w}.sqlite", executor=client)
        dask = (wall - fixed) / n
        where = ("the scheduler, nannies and client share the 2 cores with the workers" if w == 2
                 else "a core left for the scheduler, nanny and client")
        print(f"[3] Dask LocalCluster, {w} worker(s): {1 / dask:.3f} draws/s ({dask:.2f} s per "
              f"draw); overhead per task vs the {w}-process pool "
              f"{100 * (dask - per[w]) / per[w]:+.1f} % (target <= 10 %; {where})")
    print("note: timings on a shared, loaded machine vary by tens of per cent between runs")


if __name__ == "__main__":
    main()
