"""Blocks of draws as executor tasks (issue 23): fewer, longer tasks, the same store.

A task runs a *chunk*: consecutive draws of one (scenario, configuration), in one call of
:func:`flybyinv.campaign.draw.execute_chunk`. Each draw of a chunk is stored in its own
transaction when the chunk comes back, exactly as a one-draw task's would be: seeds come from
each draw's identity, so the store does not depend on the chunking (nor on the worker count or
the order in which chunks finish).

Size. ``chunk=None`` ("auto", the default) aims at :data:`CHUNK_TARGET_S` seconds per task from
the measured wall time of the draws already run with the same cost (same scenario, window,
cadence and estimators; :func:`cost_key`): the first draws of a cost are tasks of one draw,
then ``floor(target / mean draw time)`` draws, never more than a ``1 / (TAIL_SHARE x
workers)`` share of the draws still to run (so the last tasks finish together) nor than
:data:`CHUNK_MAX`. An integer fixes the size. An interrupted campaign loses at most the
chunks in flight (about ``target`` seconds of work per worker); a rerun runs only the draws
the store lacks, as before.
"""

from __future__ import annotations

import math
from collections import OrderedDict, deque

from ..errors import CampaignError

CHUNK_TARGET_S = 5.0
"""Default seconds of work per task: with a per-task overhead of ~10-50 ms (Dask's scheduler,
the transfer of the task and its results) this is ~1 % or less."""
CHUNK_MAX = 256
"""Most draws in one automatic chunk."""
TAIL_SHARE = 2
"""An automatic chunk holds at most ``remaining / (TAIL_SHARE x workers)`` draws."""


def check_chunk(chunk) -> int | None:
    """``chunk`` as given to ``run_campaign``: None/"auto" or an integer >= 1 (one-line error
    naming it otherwise)."""
    if chunk is None or chunk == "auto":
        return None
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise CampaignError(f"`chunk` must be 'auto' or an integer >= 1 (draws per task), got "
                            f"{chunk!r}")
    return chunk


def cost_key(payload: dict) -> tuple:
    """What decides a draw's cost: scenario, window, cadence and the estimators run."""
    return (payload["scenario"], tuple(payload["window"]), payload["cadence"],
            tuple((e[0], e[2]) for e in payload["estimators"]))


def chunk_task(chunk: list) -> dict:
    """The task of a chunk (payloads of one scenario and configuration): the first payload's
    fields with ``draws`` (the draw indices, in order) in place of ``draw``."""
    task = {k: v for k, v in chunk[0].items() if k != "draw"}
    task["draws"] = [p["draw"] for p in chunk]
    return task


class ChunkPlanner:
    """Hands out the chunks of ``payloads`` (in task order) and learns the draws' cost.

    Parameters
    ----------
    payloads : list of dict
        One per draw still to run (:func:`flybyinv.campaign.run._payloads`).
    workers : int
        Workers of the executor (caps the automatic size so the tail is shared).
    chunk : int or None
        Fixed draws per task, or None for the automatic size.
    target_s : float
        Seconds per task the automatic size aims at.
    """

    def __init__(self, payloads, workers: int, chunk: int | None = None,
                 target_s: float = CHUNK_TARGET_S):
        self.chunk, self.target_s, self.workers = check_chunk(chunk), float(target_s), workers
        self._groups: OrderedDict = OrderedDict()
        for p in payloads:
            self._groups.setdefault((p["scenario"], p["configuration"]), deque()).append(p)
        self.remaining = sum(len(g) for g in self._groups.values())
        self._cost: dict = {}  # cost key -> [draws, seconds]
        self.sizes: list = []

    def per_draw_s(self, payload) -> float | None:
        """Mean measured seconds of a draw of ``payload``'s cost, or None before the first."""
        n_s = self._cost.get(cost_key(payload))
        return None if not n_s else n_s[1] / n_s[0]

    def record(self, payload: dict, wall_s: float) -> None:
        """A draw of ``payload``'s cost took ``wall_s`` seconds."""
        n_s = self._cost.setdefault(cost_key(payload), [0, 0.0])
        n_s[0] += 1
        n_s[1] += max(float(wall_s), 0.0)

    def size(self, payload) -> int:
        if self.chunk is not None:
            return self.chunk
        per = self.per_draw_s(payload)
        if per is None:
            return 1
        n = int(self.target_s // max(per, 1e-6))
        share = math.ceil(self.remaining / (TAIL_SHARE * max(self.workers, 1)))
        return max(1, min(n, share, CHUNK_MAX))

    def next_chunk(self) -> list | None:
        """The next chunk (payloads of one configuration, in draw order), or None when every
        draw has been handed out."""
        while self._groups:
            key, group = next(iter(self._groups.items()))
            if not group:
                del self._groups[key]
                continue
            n = min(self.size(group[0]), len(group))
            chunk = [group.popleft() for _ in range(n)]
            self.remaining -= n
            self.sizes.append(n)
            return chunk
        return None
