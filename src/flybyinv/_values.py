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
