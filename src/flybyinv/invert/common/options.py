"""Estimator options as objects (issue 19, item 4): one frozen dataclass per estimator.

Each estimator's options class holds its options, their defaults, their validation and their
documentation in one place; the engines take it (``engine(win, *, gm, truth, gen, seed,
options)``), the front ends, the CLI's ``--option KEY=VALUE`` and the campaign file parse into
it (:meth:`EstimatorOptions.from_mapping`), and every
estimate records it (``estimate.options``).

An options class is declared with :func:`options_class` and its fields with :func:`option`::

    @options_class
    class LinearOptions(EstimatorOptions):
        '''Options of ``invert_inertia(method="linear")``.'''
        order: int = option(4, "int", "stencil order of the central difference",
                            check=integer(2))

:func:`options_class` makes it a frozen dataclass and appends the numpydoc ``Parameters``
section generated from the fields, so the documentation cannot drift from the defaults. A
field's ``check(name, value)`` raises :class:`~flybyinv.errors.EstimationError` naming the
option; :meth:`EstimatorOptions.validate` holds the rules between options.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from ...dynamics.perturbations import Perturbations
from ...errors import EstimationError
from .estimate import _jsonable

_DOC, _TYPE, _CHECK = "flybyinv_doc", "flybyinv_type", "flybyinv_check"


def option(default, type_: str, doc: str, *, check: Callable | None = None):
    """A documented, checked option field (``default`` must be immutable or None)."""
    return dataclasses.field(default=default,
                             metadata={_DOC: doc, _TYPE: type_, _CHECK: check})


class EstimatorOptions:
    """Base of the options classes (see the module docstring)."""

    method: ClassVar[str] = ""
    """The ``method=`` name of the estimator these options belong to."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            check = f.metadata.get(_CHECK)
            if check is not None:
                check(f.name, getattr(self, f.name))
        self.validate()

    def validate(self) -> None:
        """Rules between options (the per-option checks ran already); raise EstimationError."""

    def check_truth(self, truth) -> None:
        """Rules that need the truth (e.g. a truth-centred start); raise EstimationError."""

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None = None, *,
                     source: str = "options"):
        """Options from a dict; an unknown key raises EstimationError naming it, ``source``
        (e.g. a file and its table) and the nearest known name."""
        mapping = dict(mapping or {})
        cls.check_keys(mapping, source)
        return cls(**mapping)

    @classmethod
    def check_keys(cls, mapping: Mapping[str, Any], source: str = "options") -> None:
        """Every key must be an option name (EstimationError naming the nearest one)."""
        known = cls.names()
        for key in mapping:
            if key not in known:
                near = difflib.get_close_matches(str(key), known, n=1)
                hint = f" (did you mean `{near[0]}`?)" if near else ""
                raise EstimationError(f"unknown option `{key}` for method={cls.method!r} in "
                                      f"{source}{hint}; allowed: {sorted(known)}")

    def replace(self, **changes):
        """A copy with ``changes`` (checked like the constructor)."""
        type(self).check_keys(changes, "replace()")
        return dataclasses.replace(self, **changes)

    def changed(self) -> dict:
        """The options that differ from their defaults, JSON-ready."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not _same(value, f.default):
                out[f.name] = jsonable_option(value)
        return out

    def to_dict(self) -> dict:
        """Every option, JSON-ready (arrays as lists, estimates and force models as records)."""
        return {f.name: jsonable_option(getattr(self, f.name)) for f in dataclasses.fields(self)}

    def __eq__(self, other) -> bool:
        return type(self) is type(other) and all(
            _same(getattr(self, n), getattr(other, n)) for n in self.names())

    __hash__ = None

    def __repr__(self) -> str:
        changed = ", ".join(f"{k}={v!r}" for k, v in self.changed().items())
        return f"{type(self).__name__}({changed})"


def _same(a, b) -> bool:
    if a is b:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        try:
            return bool(np.array_equal(np.asarray(a), np.asarray(b)))
        except (TypeError, ValueError):
            return False
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return False


def jsonable_option(value):
    """A JSON-ready record of an option value: a force model or an estimate given as an option
    by its record, the rest as the estimates' own records (:func:`.estimate._jsonable`; arrays
    -> lists, non-finite floats -> None), anything else by its ``repr``."""
    if hasattr(value, "to_meta"):          # Perturbations
        return value.to_meta()
    if hasattr(value, "x") and hasattr(value, "method"):   # an estimate given as start/orbit
        return {"estimate": type(value).__name__, "method": value.method,
                "x": _jsonable(np.asarray(value.x))}
    if isinstance(value, dict):
        return {str(k): jsonable_option(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable_option(v) for v in value]
    out = _jsonable(value)
    return out if out is None or isinstance(out, (bool, int, float, str, list)) else repr(value)


def options_class(cls):
    """Make ``cls`` a frozen options dataclass and document its fields (numpydoc)."""
    cls = dataclasses.dataclass(frozen=True, eq=False, repr=False)(cls)
    lines = ["", "", "Parameters", "----------"]
    for f in dataclasses.fields(cls):
        lines.append(f"{f.name} : {f.metadata.get(_TYPE, 'object')}, default "
                     f"{f.default!r}".replace("*", r"\*"))
        lines.append("    " + f.metadata.get(_DOC, "").replace("*", r"\*"))
    cls.__doc__ = (cls.__doc__ or "").rstrip() + "\n".join(lines) + "\n"
    return cls


# ---- per-option checks: ``check(name, value)`` raises EstimationError naming the option ----

def _fail(name, what, value):
    raise EstimationError(f"`{name}` must be {what}, got {value!r}")


def _is_int(v) -> bool:
    return not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, np.integer))


def _is_real(v) -> bool:
    return (not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, float, np.integer,
                                                                     np.floating))
            and math.isfinite(v))


def integer(minimum: int, *, even: bool = False, odd: bool = False, none: bool = False,
            auto: bool = False):
    """An integer >= ``minimum`` (optionally even / odd; None or "auto" allowed)."""
    parity = " even" if even else (" odd" if odd else "")
    alts = "".join([" or None" if none else "", " or 'auto'" if auto else ""])

    def check(name, v):
        if (none and v is None) or (auto and v == "auto" and isinstance(v, str)):
            return
        if (not _is_int(v) or v < minimum or (even and v % 2) or (odd and v % 2 == 0)):
            _fail(name, f"an{parity} integer >= {minimum}{alts}", v)
    return check


def real(*, positive: bool = False, nonneg: bool = False, none: bool = False):
    """A finite number (> 0 or >= 0; None allowed)."""
    what = "a finite number" + (" > 0" if positive else (" >= 0" if nonneg else ""))
    what += " or None" if none else ""

    def check(name, v):
        if none and v is None:
            return
        if not _is_real(v) or (positive and not v > 0) or (nonneg and not v >= 0):
            _fail(name, what, v)
    return check


def boolean(*, none: bool = False):
    """True or False (or None)."""
    def check(name, v):
        if none and v is None:
            return
        if not isinstance(v, (bool, np.bool_)):
            _fail(name, "True or False" + (" or None" if none else ""), v)
    return check


def choice(*values):
    """One of ``values`` (strings)."""
    def check(name, v):
        if not isinstance(v, str) or v not in values:
            _fail(name, "one of " + ", ".join(map(repr, values)), v)
    return check


def member(values: tuple):
    """One of ``values`` (integers: not booleans)."""
    def check(name, v):
        if isinstance(v, (bool, np.bool_)) or v not in values:
            _fail(name, f"one of {values}", v)
    return check


def vector3(*, none: bool = True, strings: tuple = ()):
    """A finite (3,) vector in B (m), or an estimate with ``x`` (3,) (or None / a string of
    ``strings``)."""
    def check(name, v):
        if (none and v is None) or (isinstance(v, str) and v in strings):
            return
        if isinstance(v, str):
            _fail(name, "one of " + ", ".join(map(repr, strings)) + " or a (3,) vector in B (m)",
                  v)
        try:
            x = np.asarray(getattr(v, "x", v), dtype=float)
        except (TypeError, ValueError):
            x = np.full(1, np.nan)
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            _fail(name, "a finite (3,) vector in B (m)"
                  + "".join(f" or {s!r}" for s in strings) + (" or None" if none else ""), v)
    return check


def check_force_model(name, v):
    """A force-model option: "data" (the observations' own), None (Kepler) or Perturbations."""
    if not (isinstance(v, str) and v == "data"):
        perturbations_from(v)


def force_model(value):
    """The force model an engine flies: "data" unresolved (no observations' model) -> None."""
    return None if isinstance(value, str) else perturbations_from(value)


def perturbations_from(spec) -> Perturbations | None:
    """``None`` / a :class:`Perturbations` -> Perturbations, or None for a Kepler orbit (no
    term). A force model travels between stages in the observations' model
    (``obs.model.perturbations``); records (dicts) are read by :mod:`flybyinv.observe.model`
    only, so a dict here is an error."""
    if spec is None or isinstance(spec, Perturbations):
        return spec if (spec is None or spec.names) else None
    raise EstimationError("`perturbations` must be None (Kepler) or Perturbations(...), got "
                          f"{type(spec).__name__} {spec!r:.80}; the data's own force model is "
                          "`obs.model.perturbations` (the default)")
