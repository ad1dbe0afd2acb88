"""Executors for campaigns, normalised once (style.md item 15; python-adaptive's ``Runner``).

:func:`get_executor` turns what the caller gives into a :class:`Runner` with ``submit(chunk)``
(a block of draws of one configuration, :mod:`flybyinv.campaign.chunking`), ``wait_first``,
``resubmit`` and ``close()``:

* ``None``: a local :class:`~concurrent.futures.ProcessPoolExecutor` (``workers`` processes,
  default all cores; started with ``spawn`` and an initializer that sets one numba thread before
  numba loads; each worker reads the shared truth file once, at its first draw);
* ``scheduler="tcp://HOST:PORT"``: a Dask ``distributed.Client`` on that scheduler (a cluster
  started with ``dask scheduler`` / ``dask worker``); the truth is scattered to every worker once
  (scattered again, and the draws that needed it resubmitted, when a lost worker held the last
  copy: :meth:`Runner.resubmit`);
* a ``distributed.Client`` or any ``concurrent.futures.Executor`` (e.g.
  :class:`SequentialExecutor`); executors the caller made are never shut down here.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from importlib.util import find_spec

from .._worker_env import init_worker
from ..errors import CampaignError
from .chunking import chunk_task
from .draw import execute_chunk


class SequentialExecutor(cf.Executor):
    """Runs each task at ``submit`` in this process (tests, debugging)."""

    def submit(self, fn, /, *args, **kwargs):
        fut = cf.Future()
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            fut.set_exception(exc)
        return fut


def _is_dask_client(obj) -> bool:
    return type(obj).__module__.startswith("distributed") and hasattr(obj, "scatter")


MAX_RESUBMITS = 3
"""Times one draw is resubmitted after its Dask worker (or its scattered truth) was lost."""
WORKER_WAIT_S = 60.0
"""Seconds to wait for a Dask worker to come back (a nanny restarts a killed one) before a
lost truth is scattered again."""


class Runner:
    """A normalised executor: ``submit(chunk) -> future``, ``wait_first``, ``resubmit``,
    ``close``."""

    def __init__(self, executor, *, kind: str, owned: bool, workers: int, truths=None,
                 truth_values=None):
        self.executor, self.kind, self.owned, self.workers = executor, kind, owned, workers
        self._truths = truths  # Dask: scenario index -> scattered future
        self._truth_values = truth_values or {}  # Dask: scenario index -> truth dict
        self._payloads: dict = {}  # Dask: future key -> chunk, for resubmission
        self._tries: dict = {}

    def submit(self, chunk: list):
        """A future for the chunk ``chunk`` (payloads of one scenario and configuration, see
        :mod:`flybyinv.campaign.chunking`); its result is the list of the draws' results."""
        task = chunk_task(chunk)
        if self._truths is not None:
            fut = self.executor.submit(execute_chunk, task, self._truths[task["scenario"]],
                                       pure=False)
            self._payloads[fut.key] = chunk
            return fut
        return self.executor.submit(execute_chunk, task)

    def wait_first(self, futures):
        """``(done, not_done)``: wait until at least one of ``futures`` has finished."""
        if self.kind == "dask":
            from distributed import wait
            try:
                res = wait(list(futures), return_when="FIRST_COMPLETED")
            except Exception:  # cancelled futures (a truth lost with its worker) raise here
                done = {f for f in futures if f.status in ("cancelled", "lost")}
                if not done:
                    raise
                return done, set(futures) - done  # their .result() goes to resubmit()
            return set(res.done), set(res.not_done)
        done, not_done = cf.wait(futures, return_when=cf.FIRST_COMPLETED)
        return done, not_done

    def forget(self, future) -> None:
        """``future`` came back whole: nothing to resubmit."""
        self._payloads.pop(getattr(future, "key", None), None)

    def current_workers(self) -> int:
        """Workers now (a Dask cluster may grow or shrink while a campaign runs)."""
        if self.kind == "dask":
            try:
                return len(self.executor.scheduler_info().get("workers", {})) or self.workers
            except Exception:  # noqa: BLE001 - a count for sizing only; keep the last one
                return self.workers
        return self.workers

    def resubmit(self, future, exc: BaseException):
        """A new future for a Dask draw lost with its worker, or None when ``exc`` is not such
        a loss (the caller then raises it).

        A worker's death loses the draws it was running (Dask reruns those itself) and the
        scattered truth when no other worker held a copy: the draws that need it are then
        cancelled ("already forgotten"). The truth is scattered again (once a worker is back)
        and each cancelled draw resubmitted, at most :data:`MAX_RESUBMITS` times. A draw that
        killed its workers again and again (Dask's ``KilledWorker``: out of memory?) is a
        CampaignError naming it. Seeds come from the draw's identity, so a resubmitted draw
        gives the numbers it would have given the first time.
        """
        if self.kind != "dask":
            return None
        from distributed.client import FutureCancelledError
        from distributed.scheduler import KilledWorker

        chunk = self._payloads.pop(future.key, None)
        if chunk is None:
            return None
        draws = [p["draw"] for p in chunk]
        key = (chunk[0]["scenario"], chunk[0]["configuration"], tuple(draws))
        what = (f"draw{'s' if len(draws) > 1 else ''} (scenario {key[0]}, configuration "
                f"{key[1]}, draw{'s' if len(draws) > 1 else ''} "
                f"{', '.join(map(str, draws))})")
        if isinstance(exc, KilledWorker):
            raise CampaignError(f"{what} killed every Dask worker that ran it ({exc}): out "
                                "of memory? The finished draws are stored; rerun to continue"
                                ) from None
        if not isinstance(exc, FutureCancelledError):
            return None
        tries = self._tries[key] = self._tries.get(key, 0) + 1
        if tries > MAX_RESUBMITS:
            raise CampaignError(f"{what} was lost {tries} times with its Dask workers "
                                f"({exc}); the finished draws are stored, rerun to continue"
                                ) from None
        s = chunk[0]["scenario"]
        if tries > 1 or self._truths[s].status != "finished":
            self._truths[s] = self._rescatter(s)
        return self.submit(chunk)

    def _rescatter(self, s: int):
        try:
            self.executor.wait_for_workers(1, timeout=WORKER_WAIT_S)
        except TimeoutError:
            raise CampaignError(f"no Dask worker came back within {WORKER_WAIT_S:g} s after "
                                "one was lost; the finished draws are stored, rerun to "
                                "continue") from None
        return scatter_truth(self.executor, self._truth_values[s])

    def cancel(self, futures) -> None:
        for f in futures:
            f.cancel()

    def close(self) -> None:
        if self.owned:
            if self.kind == "dask":
                self.executor.close()
            else:
                self.executor.shutdown(wait=True, cancel_futures=True)


def scatter_truth(client, truth: dict):
    """One future holding the whole truth dict on every worker, under a key of its own.

    As one value (a list of one), not the dict itself: a scattered dict is scattered value by
    value under its own keys ("t", "q", ...), so the truths of two scenarios shared one set of
    keys and the second scenario's draws ran on the first one's truth. ``hash=False``: a fresh
    key each time, also when a lost truth is scattered again."""
    return client.scatter([truth], broadcast=True, hash=False)[0]


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def connect_scheduler(address: str, timeout: float = 10.0):
    """A ``distributed.Client`` on ``address``; CampaignError (one line) when unreachable."""
    if find_spec("distributed") is None:
        raise CampaignError("`--scheduler` needs Dask distributed: pip install "
                            "'dask[distributed]'")
    if not isinstance(address, str) or "://" not in address:
        raise CampaignError(f"`scheduler` must be an address like tcp://HOST:PORT, got "
                            f"{address!r}")
    from distributed import Client
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise CampaignError(f"cannot reach the Dask scheduler at {address} within "
                            f"{timeout:g} s ({type(exc).__name__}: {exc})") from None


def get_executor(executor=None, *, workers: int | None = None, scheduler: str | None = None,
                 truths: dict | None = None, truth_files: tuple = (),
                 scheduler_timeout: float = 10.0) -> Runner:
    """Normalise ``executor`` / ``workers`` / ``scheduler`` into a :class:`Runner`.

    Parameters
    ----------
    executor : None, concurrent.futures.Executor or distributed.Client
    workers : int, optional
        Processes of the local pool (default: all cores). Ignored for a given executor.
    scheduler : str, optional
        Dask scheduler address (``tcp://HOST:PORT``); cannot be combined with ``executor``.
    truths : dict, optional
        Scenario index -> truth dict (scattered to Dask workers once).
    truth_files : tuple of str
        The truth NPZ files (each local worker reads them once; kept for the record).
    scheduler_timeout : float
        Seconds to wait for ``scheduler``.
    """
    if scheduler is not None and executor is not None:
        raise CampaignError("give `executor` or `scheduler`, not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise CampaignError(f"`workers` must be an integer >= 1, got {workers!r}")
    owned = executor is None
    if scheduler is not None:
        executor, owned = connect_scheduler(scheduler, scheduler_timeout), True
    if executor is None:
        n = workers or default_workers()
        pool = cf.ProcessPoolExecutor(max_workers=n,
                                      mp_context=multiprocessing.get_context("spawn"),
                                      initializer=init_worker)
        return Runner(pool, kind="process", owned=True, workers=n)
    if _is_dask_client(executor):
        scattered = {k: scatter_truth(executor, v) for k, v in (truths or {}).items()}
        n = len(executor.scheduler_info().get("workers", {})) or 1
        return Runner(executor, kind="dask", owned=owned, workers=n, truths=scattered,
                      truth_values=dict(truths or {}))
    if isinstance(executor, cf.Executor):
        n = getattr(executor, "_max_workers", 1)
        return Runner(executor, kind="executor", owned=False, workers=n)
    raise CampaignError(f"`executor` must be None, a concurrent.futures.Executor or a "
                        f"distributed.Client, got {type(executor).__name__}")
