"""Campaign throughput: one draw, end to end with the store, 1 vs 2 workers, Dask vs the local
pool, chunked tasks against one draw per task (issues 9 and 23).

Measures, in one run and on one machine (ratios from the same run):

0. one `linear` draw (observation + fit, :func:`flybyinv.campaign.draw.execute_draw`) on the
   paper window in this process, one thread (issue 23 target: <= 0.15 s);
1. ``--draws`` (default 100) draws of the ``linear`` inertia estimator at the paper's baseline
   noise (rubble-pile Apophis, the paper's 40,000 s window, 5 s cadence) end to end: truth
   simulation, Cramér–Rao rows, the draws and the SQLite store, on ``--workers`` (default 2)
   local processes, chunked tasks (the default) and one draw per task (``chunk=1``, the
   baseline) (issue 23 target: <= 15 s on 2 cores);
2. draws/s with 1 and 2 local workers on ``--scaling-draws`` draws, chunked and one draw per
   task;
3. the same on a ``distributed.LocalCluster`` of 1 and 2 single-threaded worker processes: the
   Dask overhead against the pool with the same workers (issue 23 target: <= 5 % with chunked
   tasks);
4. the per-task overhead of each executor, ``o = w (T_1 - T_auto) / (k_1 - k_auto)`` from the
   runs with ``k_1`` one-draw tasks and ``k_auto`` chunks, the parent's serial cost per draw
   (storing it), and the Amdahl-form projection of draws/s on N workers:
   ``rate(N) = 1 / (s + o_serial / c + t / N)`` with ``t`` the draw's time on one worker,
   ``s`` the parent's per-draw cost, ``c`` the draws per task and ``o_serial`` the per-task
   overhead taken as serial (an upper bound: a scheduler handles one task at a time).

Worker start-up and the parent's fixed part (truth simulation, Cramér–Rao rows) are excluded
from 2-4: the pools are started and warmed (one draw per worker, so every numba kernel is
loaded) before timing, and the fixed part is measured alone and subtracted. Print ``uptime``
beside the numbers: on a loaded machine every time is an upper bound. Usage::

    FLYBYINV_NUM_THREADS=1 python bench/bench_campaign.py [--draws 100] [--scaling-draws 40]
        [--skip-end-to-end] [--no-dask]
"""

from __future__ import annotations

import os

# one thread in this process too (numba and BLAS), as a campaign worker runs: before numpy loads
for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
           "FLYBYINV_NUM_THREADS"):
    os.environ.setdefault(_k, "1")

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


def _load_avg() -> str:
    try:
        one, five, fifteen = os.getloadavg()
        return f"load {one:.1f} {five:.1f} {fifteen:.1f}"
    except OSError:  # pragma: no cover - not Unix
        return "load ?"


def _one_draw(tmp: Path):
    """Best wall time of one linear draw (observation + fit) in this process, and the
    parent's cost of storing one draw."""
    from flybyinv.campaign.draw import execute_draw
    from flybyinv.campaign.run import _payloads
    from flybyinv.campaign.store import open_store
    from flybyinv.campaign.truth import simulate_truth, write_truth_file

    camp = _campaign(8, "one")
    truth, _, windows = simulate_truth(camp, 0)
    tf = str(write_truth_file(truth, tmp / "one.npz"))
    pls = list(_payloads(camp, {0: windows}, {0: tf}, set()))
    execute_draw(pls[0])  # numba kernels, the truth's trajectory
    best, results = float("inf"), []
    for p in pls[1:6]:
        t0 = time.perf_counter()
        results.append(execute_draw(p))
        best = min(best, time.perf_counter() - t0)
    db = open_store(tmp / "one.sqlite", camp)
    t0 = time.perf_counter()
    for r in results:
        db.save(r, entropy=camp.seed)
    store_s = (time.perf_counter() - t0) / len(results)
    db.close()
    return best, store_s


def _rate(run, wall, fixed, n):
    return (wall - fixed) / n, len(run.chunks)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--scaling-draws", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-end-to-end", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench-campaign-"))
    print(f"store folder {tmp}; {_load_avg()}")
    one, store_s = _one_draw(tmp)
    print(f"[0] one linear draw (observe + fit), one thread, this process: {one:.3f} s (target "
          f"<= 0.15 s); storing a draw in the parent: {1e3 * store_s:.1f} ms; {_load_avg()}")
    if not args.skip_end_to_end:
        for chunk in (1, None):
            r, wall = _timed(_campaign(args.draws, f"e2e-{chunk}"),
                             tmp / f"e2e-{chunk}.sqlite", workers=args.workers, chunk=chunk)
            print(f"[1] {r.ran} draws of linear, baseline noise, end to end incl. simulation, "
                  f"CRB, pool start and store, {args.workers} workers, "
                  f"{'one draw per task' if chunk == 1 else f'{len(r.chunks)} chunked tasks'}"
                  f": {wall:.1f} s ({r.ran / wall:.2f} draws/s; target <= 15 s on 2 cores); "
                  f"{_load_avg()}", flush=True)
    n = args.scaling_draws
    # the parent's fixed part (truth simulation, Cramér–Rao rows), subtracted below
    r, fixed = _timed(_campaign(n, "fixed"), tmp / "fixed.sqlite", max_draws=0)
    print(f"[2] fixed part (simulation + Cramér–Rao rows): {fixed:.1f} s")
    per: dict = {}
    for w in (1, 2):
        pool = _warm_pool(w)
        # one draw per worker first: every numba kernel a draw uses loaded in every worker
        _timed(_campaign(2 * w, f"warm-pool{w}"), tmp / f"warm-pool{w}.sqlite", executor=pool)
        for chunk in (1, None):
            r, wall = _timed(_campaign(n, f"pool{w}-{chunk}"), tmp / f"pool{w}-{chunk}.sqlite",
                             executor=pool, chunk=chunk)
            per["pool", w, chunk] = _rate(r, wall, fixed, n)
            t, k = per["pool", w, chunk]
            print(f"[2] local pool, {w} worker(s), {k} tasks ({'chunk 1' if chunk else 'auto'})"
                  f": {n} draws, {1 / t:.3f} draws/s ({t:.3f} s per draw); {_load_avg()}",
                  flush=True)
        pool.shutdown()
    for chunk in (1, None):
        print(f"[2] scaling 2 vs 1 workers ({'chunk 1' if chunk else 'auto'}): "
              f"{per['pool', 1, chunk][0] / per['pool', 2, chunk][0]:.2f}x")
    if not args.no_dask:
        _dask(args, tmp, n, fixed, per)
    _amdahl(per, n, one, store_s)
    print("note: timings on a shared, loaded machine vary by tens of per cent between runs")


def _dask(args, tmp, n, fixed, per):
    try:
        import distributed
    except ImportError:
        print("[3] Dask not installed: skipped")
        return
    for w in (1, 2):
        with distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            client.run(_load, 0)
            _timed(_campaign(2 * w, f"warm-dask{w}"), tmp / f"warm-dask{w}.sqlite",
                   executor=client)
            for chunk in (1, None):
                r, wall = _timed(_campaign(n, f"dask{w}-{chunk}"),
                                 tmp / f"dask{w}-{chunk}.sqlite", executor=client, chunk=chunk)
                per["dask", w, chunk] = _rate(r, wall, fixed, n)
                t, k = per["dask", w, chunk]
                pool = per["pool", w, chunk][0]
                where = ("the scheduler, nannies and client share the cores with the workers"
                         if w == 2 else "a core left for the scheduler, nanny and client")
                print(f"[3] Dask LocalCluster, {w} worker(s), {k} tasks "
                      f"({'chunk 1' if chunk else 'auto'}): {1 / t:.3f} draws/s ({t:.3f} s per "
                      f"draw); vs the {w}-process pool {100 * (t - pool) / pool:+.1f} % "
                      f"(target <= 5 % chunked; {where}); {_load_avg()}", flush=True)


def _amdahl(per, n, one, store_s):
    """Per-task overhead of each executor and the Amdahl-form projection (module docstring)."""
    print("[4] per-task overhead o = w (T_chunk1 - T_auto) / (k_1 - k_auto), per task:")
    for (kind, w, chunk), (t_auto, k_auto) in sorted(per.items(), key=str):
        if chunk is not None:
            continue
        t_1, k_1 = per[kind, w, 1]
        if k_1 <= k_auto:
            continue
        o = w * n * (t_1 - t_auto) / (k_1 - k_auto)
        c = n / k_auto
        print(f"    {kind} x{w}: o = {1e3 * o:.1f} ms per task ({100 * o / one:.1f} % of a "
              f"draw); chunks of {c:.1f} draws")
        if w != 2:
            continue
        t = t_auto * w  # a draw's time on one worker, in the campaign
        for label, cc in (("one draw per task", 1.0), (f"chunks of {c:.0f}", c)):
            rates = [1.0 / (store_s + max(o, 0.0) / cc + t / N) for N in (1, 2, 8, 32, 128)]
            print(f"    projection, {kind}, {label}: draws/s on N = 1, 2, 8, 32, 128 workers: "
                  + ", ".join(f"{v:.1f}" for v in rates)
                  + f" (limit {1.0 / (store_s + max(o, 0.0) / cc):.0f} draws/s)")


if __name__ == "__main__":
    main()
