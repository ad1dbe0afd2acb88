"""``run_campaign``: every missing draw of a campaign, on any executor, stored as it arrives."""

from __future__ import annotations

import time
from concurrent.futures import BrokenExecutor
from dataclasses import dataclass
from pathlib import Path

from .._progress import progress_bar
from ..errors import CampaignError
from ..invert.registry import MEASURED_METHODS
from .chunking import CHUNK_TARGET_S, ChunkPlanner, check_chunk
from .executors import get_executor
from .spec import Campaign, load_campaign
from .store import expected_from_definition, open_store
from .truth import campaign_scenario, simulate_truth, write_truth_file


@dataclass(frozen=True)
class CampaignRun:
    """What :func:`run_campaign` did: draws in the campaign, already stored, run now, failed
    estimator fits among them (status -99), wall time (s), executor kind, worker count and the
    draws per task."""

    store: str
    total: int
    skipped: int
    ran: int
    failed_fits: int
    wall_s: float
    executor: str
    workers: int
    chunks: tuple = ()
    """Draws per task, in the order the tasks were handed out."""


IN_FLIGHT_PER_WORKER = 2
"""Tasks handed to the executor per worker at a time: one running, one queued (chunks are
sized from the draws already measured, so they are made as workers free up)."""


def _fill(runner, planner, pending: set) -> None:
    """Hand out chunks until ``IN_FLIGHT_PER_WORKER`` per worker are in flight."""
    limit = IN_FLIGHT_PER_WORKER * max(1, runner.current_workers())
    planner.workers = limit // IN_FLIGHT_PER_WORKER
    while len(pending) < limit:
        chunk = planner.next_chunk()
        if chunk is None:
            return
        pending.add(runner.submit(chunk))


def _payloads(campaign: Campaign, windows: dict, truth_files: dict, done: set):
    for s, c, d in campaign.tasks():
        if (s, c, d) in done:
            continue
        conf = campaign.configurations[c]
        payload = {"scenario": s, "configuration": c, "draw": d, "entropy": campaign.seed,
                   "noise": dict(conf.noise), "kind": conf.kind, "cadence": conf.cadence,
                   "window": list(windows[s][c]), "truth_file": truth_files[s],
                   "estimators": [(e.name, e.family, e.method, e.options)
                                  for e in campaign.estimators_for(conf.name)]}
        if conf.angular_velocity_law != "per-component":
            payload["angular_velocity_law"] = conf.angular_velocity_law
        if conf.instruments or any(e[2] in MEASURED_METHODS for e in payload["estimators"]):
            # instrument measurements (issue 17): the scenario's [[tracking.measurement]]
            # tracks at the configuration's instrument levels
            payload["measured"] = {"scenario": campaign.scenarios[s],
                                   "overrides": campaign.overrides,
                                   "instruments": dict(conf.instruments or {})}
        yield payload


def truth_file_of(store, scenario: int) -> Path:
    """The truth file of scenario ``scenario`` next to ``store``: the store's whole name, so
    that "a.sqlite" and "a.db" in one folder never share one."""
    store = Path(store)
    return store.with_name(f"{store.name}.truth-{scenario}.npz")


def expected_estimators(campaign: Campaign) -> dict:
    """``(scenario, configuration) -> estimator names``: the rule the store checks with."""
    return expected_from_definition(campaign.to_dict())


def run_campaign(campaign, store, *, executor=None, workers: int | None = None,
                 scheduler: str | None = None, force: bool = False, progress=True,
                 max_draws: int | None = None, scheduler_timeout: float = 10.0,
                 chunk: int | str | None = None, chunk_target_s: float = CHUNK_TARGET_S
                 ) -> CampaignRun:
    """Run the draws of ``campaign`` that ``store`` lacks; write each one as it finishes.

    Parameters
    ----------
    campaign : Campaign, str or path
        A :class:`Campaign`, a built-in name or a campaign TOML file.
    store : path
        SQLite result store (created if absent; the truth NPZ files go beside it).
    executor : None, concurrent.futures.Executor or distributed.Client
        See :func:`flybyinv.campaign.executors.get_executor`.
    workers : int, optional
        Local pool size (default all cores).
    scheduler : str, optional
        Dask scheduler address ``tcp://HOST:PORT``.
    scheduler_timeout : float
        Seconds to wait for the scheduler before giving up.
    force : bool
        Start afresh a store that belongs to another campaign definition or code version.
    progress : bool or str
        Progress bar (rate and ETA).
    max_draws : int, optional
        Stop after this many new draws (the rest stay missing; a rerun continues).
    chunk : int or "auto", optional
        Draws of one configuration per executor task. "auto": about ``chunk_target_s``
        seconds of work per task from the draws' measured time. Default (None): one draw per task on
        the local pool (its per-task cost is < 0.5 % of a draw, and a finished draw is stored
        at once), "auto" on Dask (the draws of a
        chunk reach the store when it returns: ``--chunk 1`` there if an interrupt must lose
        nothing); :mod:`flybyinv.campaign.chunking`. The store is the same for any chunking.
    chunk_target_s : float
        Seconds per task the automatic chunk size aims at.

    Returns
    -------
    CampaignRun

    Raises
    ------
    CampaignError
        Bad campaign, store of another campaign/version (without ``force``), corrupt store,
        unreachable scheduler. The store is left consistent: every stored draw is complete.
    """
    from .crb_scan import crb_rows

    t_start = time.perf_counter()
    by_executor = chunk is None     # the default: chosen by the executor below
    chunk = check_chunk(chunk)
    if not (isinstance(chunk_target_s, (int, float)) and not isinstance(chunk_target_s, bool)
            and chunk_target_s > 0):
        raise CampaignError(f"`chunk_target_s` must be a number > 0 (s), got "
                            f"{chunk_target_s!r}")
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    store_path = Path(store)
    runner = None
    for s in range(len(campaign.scenarios)):  # windows and memory checked before any store
        campaign_scenario(campaign, s)
    if scheduler is not None:  # connect before touching the store: no store for a bad address
        runner = get_executor(scheduler=scheduler, scheduler_timeout=scheduler_timeout)
    db = open_store(store_path, campaign, force=force)
    try:
        db.verify(expected_estimators(campaign))
        done = db.done_ids()
        tasks = list(campaign.tasks())
        missing = [t for t in tasks if t not in done]
        truths, windows, truth_files = {}, {}, {}
        need = sorted({t[0] for t in missing}) if db.has_definitions() else \
            range(len(campaign.scenarios))
        conf_rows, crb, scan = [], [], []
        for s in need:
            truth, sim, windows[s] = simulate_truth(campaign, s)
            truths[s] = truth
            path = truth_file_of(store_path, s)
            truth_files[s] = str(write_truth_file(truth, path))
            if not db.has_definitions():
                r = crb_rows(campaign, s, sim, windows[s])
                conf_rows += r[0]
                crb += r[1]
                scan += r[2]
        if not db.has_definitions():
            db.save_definitions(conf_rows, crb, scan)
        payloads = list(_payloads(campaign, windows, truth_files, done))
        if max_draws is not None:
            payloads = payloads[:max_draws]
        failed = ran = 0
        chunks: list = []
        payload_of = {(p["scenario"], p["configuration"], p["draw"]): p for p in payloads}
        if payloads:
            if runner is None:
                runner = get_executor(executor, workers=workers, truths=truths,
                                      truth_files=tuple(truth_files.values()))
            elif truths:
                runner = get_executor(runner.executor, truths=truths)
                runner.owned = True
            if by_executor and runner.kind != "dask":
                # a local pool costs ~0.5 ms a task (< 0.5 % of a draw): one draw per task,
                # so an interrupt loses no finished draw; Dask (~10 ms a task) chunks
                chunk = 1
            planner = ChunkPlanner(payloads, runner.workers, chunk, chunk_target_s)
            pending: set = set()
            label = progress if isinstance(progress, str) else f"campaign {campaign.name}"
            try:
                with progress_bar(progress and label, total=len(tasks), initial=len(done),
                                  unit="draw", smoothing=0.1) as bar:
                    _fill(runner, planner, pending)
                    while pending:
                        finished, _ = runner.wait_first(pending)
                        for fut in finished:
                            pending.discard(fut)
                            try:
                                results = fut.result()
                            except Exception as exc:  # a Dask chunk lost with its worker
                                again = runner.resubmit(fut, exc)
                                if again is None:
                                    raise
                                pending.add(again)
                                continue
                            runner.forget(fut)
                            for result in results:  # one transaction per draw, as it came
                                db.save(result, entropy=campaign.seed)
                                planner.record(payload_of[tuple(result["key"])],
                                               result["wall_s"])
                                failed += sum(e["status"] == -99 for e in result["estimates"])
                                ran += 1
                                bar.update(1)
                        _fill(runner, planner, pending)
            except BaseException:
                runner.cancel(pending)
                raise
            chunks = planner.sizes
        return CampaignRun(store=str(store_path), total=len(tasks), skipped=len(done), ran=ran,
                           failed_fits=failed, wall_s=time.perf_counter() - t_start,
                           executor=runner.kind if runner else "none",
                           workers=runner.workers if runner else 0, chunks=tuple(chunks))
    except CampaignError:
        raise
    except BrokenExecutor as exc:
        raise CampaignError(f"campaign {campaign.name!r}: a worker process died ({exc}); "
                            "killed, out of memory, or a script that starts a campaign without "
                            "`if __name__ == '__main__':` (the local pool uses spawn). The "
                            "finished draws are stored; rerun to continue") from None
    except OSError as exc:
        raise CampaignError(f"campaign {campaign.name!r}: {exc}") from None
    finally:
        if runner is not None:
            runner.close()
        db.close()
