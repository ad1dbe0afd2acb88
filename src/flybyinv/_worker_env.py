"""Campaign worker-process set-up that runs before numba loads (standard library only).

It sits outside ``flybyinv.campaign`` because importing that package loads numba. A process-pool
worker gets one numba thread (``FLYBYINV_NUM_THREADS=1``, ``NUMBA_NUM_THREADS=1``): with one
worker per core, more threads would only oversubscribe the machine. The shared truth file is
read by the worker's first draw and kept for the rest (``flybyinv.campaign.truth``).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os

SINGLE_THREAD_ENV = {"FLYBYINV_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
                     "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1"}


def init_worker() -> None:
    """Process-pool initializer: one thread per worker (set before numba is imported)."""
    os.environ.update(SINGLE_THREAD_ENV)
    tune_allocator()


_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc mallopt parameters (malloc.h)
ALLOCATOR_THRESHOLDS = {"trim": 256 << 20, "mmap": 64 << 20}
"""Bytes: glibc's trim and mmap thresholds in a campaign worker (see :func:`tune_allocator`)."""
_TUNED = []


def tune_allocator() -> bool:
    """Let glibc keep freed memory for reuse in this process (once; True when applied).

    A Dask nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (distributed's
    ``nanny.pre-spawn-environ``), which also freezes glibc's mmap threshold at 128 KiB: every
    (n, 3, 3) temporary of the estimators is then mapped and unmapped afresh, and a draw ran
    1.5x slower in a Dask worker than in a pool process (measured, bench/bench_campaign.py).
    Fixed thresholds of 64 MiB (mmap) and 256 MiB (trim) restore the pool's speed; a worker keeps
    at most that much freed memory. A no-op where the C library is not glibc."""
    if _TUNED:
        return _TUNED[0]
    ok = False
    try:
        try:
            libc = ctypes.CDLL("libc.so.6")
        except OSError:
            libc = ctypes.CDLL(ctypes.util.find_library("c"))
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        pass
    else:
        ok = bool(mallopt(_M_MMAP_THRESHOLD, ALLOCATOR_THRESHOLDS["mmap"])
                  and mallopt(_M_TRIM_THRESHOLD, ALLOCATOR_THRESHOLDS["trim"]))
    _TUNED.append(ok)
    return ok
