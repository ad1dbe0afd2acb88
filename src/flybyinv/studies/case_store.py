"""Pickle-free storage of finished reproduction cases: one JSON tree plus one NPZ of arrays.

A results folder received from someone else must never execute code when it is opened, so the
case cache holds no pickles: the structure (dataclass names, dicts, lists, tuples, scalars) goes
to ``<stem>.json``, every array to ``<stem>.npz`` (read with ``allow_pickle=False``). Only the
dataclasses in :data:`ALLOWED` are rebuilt, field by field, without running their constructors
(so a restored value is bit-for-bit the stored one even if a constructor's derived quantities
change in a later version; the settings digest guards against reusing stale cases).

The JSON is written last and names the NPZ's SHA-256: a case is complete only when both files
exist and match, so an interrupted write is simply recomputed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import math
import os
from pathlib import Path

import numpy as np

from ..body import MassModel
from ..body.mass_model import MassProperties
from ..dynamics import Perturbations
from ..errors import FlybyinvError
from ..invert import ComOffsetEstimate, InertiaEstimate

STORE_FORMAT = 1


def _options_classes() -> tuple:
    """The estimators' options classes (an estimate records its options object)."""
    from ..invert import COM_METHODS, INERTIA_METHODS
    from ..invert.registry import MEASURED_METHODS

    return tuple(sorted({spec.options for reg in (INERTIA_METHODS, COM_METHODS, MEASURED_METHODS)
                         for spec in reg.values()}, key=lambda c: c.__name__))


def _allowed(extra=()):
    return {cls.__name__: cls for cls in (MassModel, MassProperties, InertiaEstimate,
                                          ComOffsetEstimate, Perturbations, *_options_classes(),
                                          *extra)}


ALLOWED = ("CaseResult", "MassModel", "MassProperties", "InertiaEstimate", "ComOffsetEstimate",
           "Perturbations", *(cls.__name__ for cls in _options_classes()))
"""The only classes a stored case may name (the estimators' options classes among them)."""


class CaseStoreError(FlybyinvError, ValueError):
    """A stored case file is incomplete, corrupt or names something not allowed."""


def _encode(value, arrays: dict):
    if isinstance(value, np.ndarray):
        if value.dtype == object:
            raise TypeError("object arrays cannot be stored without pickle")
        key = f"a{len(arrays)}"
        arrays[key] = value
        return {"__npz__": key}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        name = type(value).__name__
        if name not in ALLOWED:
            raise TypeError(f"cannot store a {name} (not in case_store.ALLOWED)")
        return {"__dataclass__": name,
                "fields": {f.name: _encode(getattr(value, f.name), arrays)
                           for f in dataclasses.fields(value)}}
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            raise TypeError("only dicts with string keys can be stored")
        return {"__dict__": {k: _encode(v, arrays) for k, v in value.items()}}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v, arrays) for v in value]}
    if isinstance(value, list):
        return [_encode(v, arrays) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else {"__float__": repr(v)}
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot store a value of type {type(value).__name__}")


def _decode(node, arrays, classes):
    if isinstance(node, list):
        return [_decode(v, arrays, classes) for v in node]
    if not isinstance(node, dict):
        return node
    if "__npz__" in node:
        arr = np.array(arrays[node["__npz__"]])
        arr.setflags(write=False)
        return arr
    if "__float__" in node:
        return float(node["__float__"])
    if "__tuple__" in node:
        return tuple(_decode(v, arrays, classes) for v in node["__tuple__"])
    if "__dict__" in node:
        return {k: _decode(v, arrays, classes) for k, v in node["__dict__"].items()}
    if "__dataclass__" in node:
        cls = classes.get(node["__dataclass__"])
        if cls is None:
            raise CaseStoreError(f"names class {node['__dataclass__']!r}, which is not allowed")
        obj = object.__new__(cls)
        names = {f.name for f in dataclasses.fields(cls)}
        if set(node["fields"]) != names:
            raise CaseStoreError(f"{cls.__name__} fields differ from this version's")
        for k, v in node["fields"].items():
            object.__setattr__(obj, k, _decode(v, arrays, classes))
        return obj
    raise CaseStoreError("holds an untagged object")


def save_case(stem: str | Path, value) -> tuple[Path, Path]:
    """Write ``value`` (a case result) to ``<stem>.npz`` then ``<stem>.json``, each atomically."""
    stem = Path(stem)
    arrays: dict = {}
    tree = _encode(value, arrays)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    blob = buf.getvalue()
    npz, js = stem.with_suffix(".npz"), stem.with_suffix(".json")
    for path, data in ((npz, blob),
                       (js, json.dumps({"format": STORE_FORMAT,
                                        "npz_sha256": hashlib.sha256(blob).hexdigest(),
                                        "value": tree}).encode())):
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)  # atomic: a reader sees the old file or the new, never half
    return npz, js


def load_case(stem: str | Path, extra_classes: tuple = ()):
    """Read a case written by :func:`save_case`; no code is executed (no pickle).

    ``extra_classes``: further dataclasses (beyond the mass model and estimates) the case may
    name, e.g. ``(CaseResult,)`` from the caller that defines them.

    Raises :class:`CaseStoreError` naming the file when it is missing, incomplete or corrupt."""
    stem = Path(stem)
    npz, js = stem.with_suffix(".npz"), stem.with_suffix(".json")
    try:
        head = json.loads(js.read_text())
        blob = npz.read_bytes()
    except (OSError, ValueError) as exc:
        raise CaseStoreError(f"{js}: cannot read the stored case ({exc})") from None
    if head.get("format") != STORE_FORMAT:
        raise CaseStoreError(f"{js}: store format {head.get('format')!r}, expected "
                             f"{STORE_FORMAT}")
    if hashlib.sha256(blob).hexdigest() != head.get("npz_sha256"):
        raise CaseStoreError(f"{npz}: does not match {js.name} (interrupted or altered write)")
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        return _decode(head["value"], arrays, _allowed(extra_classes))
    except (KeyError, ValueError, TypeError) as exc:
        if isinstance(exc, CaseStoreError):
            raise CaseStoreError(f"{js}: {exc}") from None
        raise CaseStoreError(f"{js}: corrupt stored case ({exc})") from None
