"""The one place where numba is configured for the whole package.

* ``cache=True`` everywhere, so a second process starts computing in about a second.
* ``fastmath`` off by default. Reduction kernels may ask for ``REDUCTION_FASTMATH`` (only
  re-association and contraction), and a test bounds their accuracy against a compensated sum.
* ``FLYBYINV_NUM_THREADS`` limits the threads used by parallel kernels.
* ``NUMBA_DISABLE_JIT=1`` runs the same code as plain Python (slow, for coverage/debugging).
"""

from __future__ import annotations

import os

import numba

REDUCTION_FASTMATH = {"reassoc", "contract"}

if "FLYBYINV_NUM_THREADS" in os.environ:  # pragma: no cover - environment override
    numba.set_num_threads(int(os.environ["FLYBYINV_NUM_THREADS"]))


def jit(*args, parallel: bool = False, fastmath=False, **kwargs):
    """``numba.njit`` with the package defaults (cached, no fastmath unless asked)."""
    options = dict(cache=True, parallel=parallel, fastmath=fastmath, error_model="numpy")
    options.update(kwargs)
    if args and callable(args[0]):
        return numba.njit(**options)(args[0])
    return numba.njit(*args, **options)


prange = numba.prange
