"""Helpers for the immutable values handed between stages (frozen dataclasses of arrays)."""

from __future__ import annotations

import numpy as np


def frozen_array(name: str, value, shape: tuple, *, finite: bool = True) -> np.ndarray:
    """Return ``value`` as a read-only float64 array, checking its shape (``-1`` = any length).

    Raises ``ValueError`` naming ``name`` when the shape is wrong or a value is not finite.
    """
    arr = np.array(value, dtype=np.float64, copy=True)
    if arr.ndim != len(shape) or any(s != -1 and s != a for s, a in zip(shape, arr.shape)):
        want = "(" + ", ".join("n" if s == -1 else str(s) for s in shape) + ")"
        raise ValueError(f"`{name}` must have shape {want}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ValueError(f"`{name}` contains {bad} non-finite value(s) (NaN or inf)")
    arr.setflags(write=False)
    return arr


def json_default(x):
    """``default=`` for ``json.dumps``: numpy arrays and scalars to Python, anything else to str."""
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    return str(x)


def write_text_atomic(path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace`` (never half-written)."""
    import os
    from pathlib import Path

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
