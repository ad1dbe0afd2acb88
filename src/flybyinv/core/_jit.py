"""The one place where numba is configured for the whole package.

* ``cache=True`` everywhere, so a second process starts computing in about a second. The cache
  lives in ``~/.cache/flybyinv/numba-<hash of the kernel sources>`` (``NUMBA_CACHE_DIR``
  overrides it).
* ``fastmath`` off by default. Reduction kernels may ask for ``REDUCTION_FASTMATH`` (only
  re-association and contraction), and a test bounds their accuracy against a compensated sum.
* ``FLYBYINV_NUM_THREADS`` limits the threads used by parallel kernels.
* ``NUMBA_DISABLE_JIT=1`` runs the same code as plain Python (slow, for coverage/debugging).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

REDUCTION_FASTMATH = {"reassoc", "contract"}


def _kernel_cache_dir() -> str:
    """On-disk cache folder keyed by a hash of every kernel source file.

    numba invalidates a cached function only when *its own* file changes, not when a kernel it
    calls in another file does; a stale caller then runs against a changed callee and can crash.
    Keying the folder on all of ``core/`` makes any kernel edit (or upgrade) start a fresh cache.
    """
    digest = hashlib.sha256()
    for f in sorted(Path(__file__).parent.rglob("*.py")):
        digest.update(f.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "flybyinv"
    return str(base / f"numba-{digest.hexdigest()[:12]}")


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _kernel_cache_dir()

# Serial kernels that call a parallel one (the RK4 and DOP853 loops call the direct sum) crash
# when loaded from the on-disk cache before numba's threading layer has started (numba issue
# #8578: "Symbol not found: allocate_sched"). Starting it here, before any kernel loads, avoids it.
from numba.np.ufunc import parallel as _parallel

_parallel._launch_threads()

if "FLYBYINV_NUM_THREADS" in os.environ:  # pragma: no cover - environment override
    numba.set_num_threads(int(os.environ["FLYBYINV_NUM_THREADS"]))


def jit(*args, parallel: bool = False, fastmath=False, **kwargs):
    """``numba.njit`` with the package defaults (cached, no fastmath unless asked)."""
    options = {"cache": True, "parallel": parallel, "fastmath": fastmath,
               "error_model": "numpy"}
    options.update(kwargs)
    if args and callable(args[0]):
        return numba.njit(**options)(args[0])
    return numba.njit(*args, **options)


prange = numba.prange
