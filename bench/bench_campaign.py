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
   task, and the same on a ``distributed.LocalCluster`` of 1 and 2 single-threaded worker
   processes: the Dask overhead against the pool with the same workers (issue 23 target:
   <= 5 % with chunked tasks). All executors are started and warmed first and the runs
   interleaved ``--repeat`` times (best kept), so that they share the machine's conditions;
3. (merged into 2)
4. the per-task overhead ``o`` of each executor (empty tasks with a draw-sized result), the
   parent's serial cost per draw ``s`` (storing it), and the Amdahl-form projection of draws/s
   on N workers, ``rate(N) = 1 / (s + o / c + t / N)``, with ``t`` one draw's time and ``c``
   the draws per task, ``o`` taken as serial (an upper bound: a Dask scheduler handles one task
   at a time; a pool's feeder thread too).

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
import contextlib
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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=100)
    ap.add_argument("--scaling-draws", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--skip-end-to-end", action="store_true")
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--repeat", type=int, default=2, help="interleaved repeats (best kept)")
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
    with contextlib.ExitStack() as stack:
        executors = _executors(stack, not args.no_dask)
        for name, ex in executors.items():  # every numba kernel loaded in every worker
            _timed(_campaign(2 * name[1], f"warm-{name[0]}{name[1]}"),
                   tmp / f"warm-{name[0]}{name[1]}.sqlite", executor=ex)
        per: dict = {}
        # interleaved repeats, best of each: every contender sees the same machine conditions
        for rep in range(args.repeat):
            for name, ex in executors.items():
                for chunk in (1, None):
                    tag = f"{name[0]}{name[1]}-{chunk}-{rep}"
                    r, wall = _timed(_campaign(n, tag), tmp / f"{tag}.sqlite", executor=ex,
                                     chunk=chunk)
                    t = (wall - fixed) / n
                    if (*name, chunk) not in per or t < per[(*name, chunk)][0]:
                        per[(*name, chunk)] = (t, len(r.chunks))
            print(f"    repeat {rep + 1}/{args.repeat} done; {_load_avg()}", flush=True)
        overhead = {name: _task_overhead(ex, name) for name, ex in executors.items()}
    for (kind, w, chunk), (t, k) in sorted(per.items(), key=str):
        line = (f"[2] {kind}, {w} worker(s), {k} tasks ({'chunk 1' if chunk else 'auto'}): "
                f"{n} draws, {1 / t:.3f} draws/s ({t:.3f} s per draw, best of {args.repeat})")
        if kind == "dask":
            pool = per["pool", w, chunk][0]
            line += f"; vs the {w}-process pool {100 * (t - pool) / pool:+.1f} % (target <= 5 %)"
        print(line)
    for kind in ("pool", "dask"):
        for chunk in (1, None):
            if (kind, 2, chunk) in per:
                print(f"[2] scaling 2 vs 1 workers, {kind} ({'chunk 1' if chunk else 'auto'}): "
                      f"{per[kind, 1, chunk][0] / per[kind, 2, chunk][0]:.2f}x")
    _amdahl(per, overhead, one, store_s)
    print(f"note: timings on a shared, loaded machine vary by tens of per cent between runs; "
          f"{_load_avg()}")


def _executors(stack, dask: bool) -> dict:
    """Warm local pools of 1 and 2 processes and Dask LocalClusters of 1 and 2 single-threaded
    worker processes, all started before any timing."""
    out = {}
    for w in (1, 2):
        out["pool", w] = stack.enter_context(_warm_pool(w))
    if not dask:
        return out
    try:
        import distributed
    except ImportError:
        print("[3] Dask not installed: skipped")
        return out
    for w in (1, 2):
        cluster = stack.enter_context(distributed.LocalCluster(
            n_workers=w, threads_per_worker=1, processes=True, dashboard_address=None))
        client = stack.enter_context(distributed.Client(cluster))
        client.run(_load, 0)
        out["dask", w] = client
    return out


def _noop(i):
    """A task that does nothing but return a draw-sized result."""
    return [{"key": [0, 0, i], "wall_s": 0.0, "estimates": [
        {"x": [0.0] * 5, "sigma": [0.0] * 5, "error": [0.0] * 5, "truth": [0.0] * 5,
         "message": "m" * 60, "warnings": [], "status": 1}]}]


def _task_overhead(ex, name, tasks=200) -> float:
    """Seconds per task of the executor alone: ``tasks`` empty tasks with a draw-sized result,
    through the executor's own futures (the campaign's submit/collect pattern)."""
    import concurrent.futures as cf
    t0 = time.perf_counter()
    if name[0] == "dask":
        import distributed
        futs = [ex.submit(_noop, i, pure=False) for i in range(tasks)]
        distributed.wait(futs)
        [f.result() for f in futs]
    else:
        futs = [ex.submit(_noop, i) for i in range(tasks)]
        [f.result() for f in cf.as_completed(futs)]
    return (time.perf_counter() - t0) / tasks


def _amdahl(per, overhead, one, store_s):
    """Per-task overhead of each executor and the Amdahl-form projection (module docstring)."""
    print("[4] per-task overhead o (empty tasks with a draw-sized result, 200 in flight):")
    for (kind, w), o in overhead.items():
        print(f"    {kind} x{w}: o = {1e3 * o:.1f} ms per task ({100 * o / one:.1f} % of a "
              f"{one:.3f} s draw)")
    print(f"    the parent stores a draw in {1e3 * store_s:.1f} ms (serial)")
    for kind in ("pool", "dask"):
        if (kind, 1) not in overhead:
            continue
        o = overhead[kind, 1]  # taken as serial: an upper bound (the scheduler is one thread)
        c_auto = 5.0 / one
        for label, c in (("one draw per task", 1.0), (f"chunks of {c_auto:.0f} (5 s)", c_auto)):
            rates = [1.0 / (store_s + o / c + one / N) for N in (1, 2, 8, 32, 128, 512)]
            print(f"    projection, {kind}, {label}: draws/s on N = 1, 2, 8, 32, 128, 512 "
                  "workers: " + ", ".join(f"{v:.1f}" for v in rates)
                  + f" (limit {1.0 / (store_s + o / c):.0f} draws/s; efficiency at 128: "
                  f"{100 * rates[4] * one / 128:.0f} %)")


if __name__ == "__main__":
    main()
