"""Result types of the inverse problems: one frozen dataclass and one status table per family.

``InertiaEstimate``: the five normalised inertia ratios ``Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx,
Iyz/Ixx`` (paper Sec. 2.4.1; dimensionless, body frame B). ``ComOffsetEstimate``: the centre-of-
mass offset ``rho_c`` from the reference point, in B (m) (paper Sec. 2.4.2). ``success`` is
``status > 0``; negative codes mean "do not trust the number" and come with an
:class:`~flybyinv.errors.ObservabilityWarning`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..._values import frozen_array
from ...body.mass_model import RATIO_NAMES, inertia_from_ratios
from .trust import TRUST_STATUS

INERTIA_STATUS = {
    1: "converged: relative improvement of the global best below `ftol` for `patience` iterations",
    2: "converged: swarm diameter below `xtol` (relative to the box width)",
    3: "maximum number of iterations reached (the paper's stop)",
    4: "exact: the closed-form minimiser of the same Euler-residual fitness (search='exact', "
       "no swarm)",
    -1: "not observable: the observed angular acceleration is below the noise/rounding floor "
        "(no measurable dynamical response, e.g. an isotropic body or a principal-axis spin "
        "far from Earth)",
    -2: "not observable: the Euler residual is ill-conditioned in the ratios (predicted "
        "1-sigma wider than `std_max_frac` of the search box)",
}
INERTIA_STATUS.update(TRUST_STATUS)
"""Status -> message of :class:`InertiaEstimate` (-4, -5, -6: the shared trust checks of
:mod:`flybyinv.invert.common.trust`)."""

COM_STATUS = {
    1: "converged: relative improvement of the global best below `ftol` for `patience` iterations",
    2: "converged: swarm diameter below `xtol` (relative to the box width)",
    3: "maximum number of iterations reached (the paper's stop)",
    -2: "not observable: the Kepler-fit residual is insensitive to the offset in some direction "
        "(predicted 1-sigma wider than `std_max_frac` of the bounding box)",
}
COM_STATUS.update(TRUST_STATUS)
"""Status -> message of :class:`ComOffsetEstimate` (-4, -5, -6 as :data:`INERTIA_STATUS`)."""


def _jsonable(value):
    """Plain-Python, JSON-ready copy: arrays -> lists, non-finite floats -> None."""
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _optional(name, value, shape):
    return None if value is None else frozen_array(name, value, shape, finite=False)


@dataclass(frozen=True, slots=True)
class _Common:
    fitness: float
    nit: int
    nfev: int
    wall_time: float
    method: str
    seed: int | None
    status: int
    message: str
    history_x: np.ndarray
    history_f: np.ndarray
    covariance: np.ndarray | None = None
    covariance_reason: str = ""
    meta: dict = field(default_factory=dict)
    flags: tuple = ()
    torque_degree: int | None = None
    force_model: str | None = None
    options: object = None

    @property
    def success(self) -> bool:
        """True when ``status > 0`` (an answer the estimator stands behind)."""
        return self.status > 0

    @property
    def sigma(self) -> np.ndarray | None:
        """Formal 1-sigma of ``x`` (square roots of the covariance's diagonal), None without a
        covariance."""
        return _sigmas(self)


def _freeze_common(obj, dim):
    """Freeze the arrays and lift the typed fields out of the builder's ``meta``: ``flags`` (the
    checks that fired, appended to the given ones), ``torque_degree`` and ``force_model``."""
    set_ = object.__setattr__
    set_(obj, "history_x", frozen_array("history_x", obj.history_x, (-1, dim), finite=False))
    set_(obj, "history_f", frozen_array("history_f", obj.history_f, (-1,), finite=False))
    set_(obj, "covariance", _optional("covariance", obj.covariance, (dim, dim)))
    meta = dict(obj.meta)
    flags = tuple(dict(f) for f in obj.flags) + tuple(dict(f) for f in meta.pop("flags", ()))
    set_(obj, "flags", flags)
    degree = meta.pop("torque_degree", None)
    if obj.torque_degree is None and degree is not None:
        set_(obj, "torque_degree", int(degree))
    model = meta.pop("force_model", None)
    if obj.force_model is None and model is not None:
        set_(obj, "force_model", str(model))
    set_(obj, "meta", meta)


def _common_dict(obj) -> dict:
    return {
        "fitness": obj.fitness, "nit": obj.nit, "nfev": obj.nfev, "wall_time_s": obj.wall_time,
        "method": obj.method, "seed": obj.seed, "status": obj.status, "message": obj.message,
        "success": obj.success, "covariance": obj.covariance,
        "covariance_reason": obj.covariance_reason, "history_f": obj.history_f,
        "sigma": obj.sigma, "flags": list(obj.flags), "torque_degree": obj.torque_degree,
        "force_model": obj.force_model,
        "options": None if obj.options is None else obj.options.to_dict(),
        "options_class": None if obj.options is None else type(obj.options).__name__,
        "meta": obj.meta,
    }


def _sigmas(obj):
    if obj.covariance is None:
        return None
    return np.sqrt(np.clip(np.diag(obj.covariance), 0.0, None))


def _short_repr(obj, unit: str) -> str:
    """``<InertiaEstimate batch: Iyy/Ixx=1.29812±3e-08, ...; status 1>`` (no array dump)."""
    sig = _sigmas(obj)
    vals = ", ".join(f"{n}={v:.6g}" + ("" if sig is None else f"±{s:.1g}")
                     for n, v, s in zip(obj.names, obj.x,
                                        sig if sig is not None else obj.x, strict=True))
    extra = "" if sig is not None else "; no covariance"
    return (f"<{type(obj).__name__} {obj.method}: x ({obj.x.size},) {unit}: {vals}{extra}; "
            f"status {obj.status}{'' if obj.success else ' (not trusted)'}>")


def _html_table(obj, unit: str) -> str:
    """An HTML table (parameter, estimate, sigma, truth, error) for notebooks."""
    from html import escape

    sig = _sigmas(obj)
    head = ["parameter", f"estimate ({unit})", "σ"]
    if obj.truth is not None:
        head += ["truth", "error"]
    rows = []
    for i, name in enumerate(obj.names):
        cells = [escape(str(name)), f"{obj.x[i]:.10g}",
                 "—" if sig is None else f"{sig[i]:.3g}"]
        if obj.truth is not None:
            cells += [f"{obj.truth[i]:.10g}",
                      "—" if obj.errors is None else f"{obj.errors[i]:.3g}"]
        rows.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + "</tr>")
    caption = (f"{escape(type(obj).__name__)} <code>{escape(obj.method)}</code>: status "
               f"{obj.status} — {escape(obj.message)}"
               + ("" if sig is not None else f" (no covariance: {escape(obj.covariance_reason)})"))
    return ("<table><caption>" + caption + "</caption><thead><tr>"
            + "".join(f"<th>{h}</th>" for h in head) + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table>")


@dataclass(frozen=True, slots=True)
class InertiaEstimate(_Common):
    """Normalised inertia tensor from the Euler residual (paper Sec. 2.4.1).

    Attributes
    ----------
    x : ndarray, shape (5,)
        Ratios ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` about the centre of mass in B axes
        (:data:`~flybyinv.body.mass_model.RATIO_NAMES`).
    names : tuple of str
        ``RATIO_NAMES``.
    truth : ndarray, shape (5,) or None
        True ratios when known (synthetic data).
    errors : ndarray, shape (5,) or None
        Relative errors ``(x - truth) / |truth|``, absolute ``x - truth`` where
        ``|truth| < ZERO_RATIO`` (:func:`~flybyinv.body.mass_model.ratio_errors`; which ones in
        ``meta['errors_absolute']``).
    covariance : ndarray, shape (5, 5) or None
        Formal covariance of ``x``; None with ``covariance_reason`` saying why.
    fitness : float
        Euler-residual sum of squares at ``x`` (rad^2/s^4 for the tensor normalised to Ixx = 1).
    nit, nfev : int
        PSO iterations and particle evaluations.
    wall_time : float
        Seconds for the whole estimate (preparation, optimiser, checks).
    method : str
        Estimator name (``"paper-pso"``, ``"paper-pso+polish"``).
    seed : int or None
        Seed of the random stream (None when a Generator was passed).
    status : int
        Key of :data:`INERTIA_STATUS`; ``message`` its text.
    history_x, history_f : ndarray, shapes (nit+1, 5) and (nit+1,)
        Global best at every iteration (the paper's Figs. 2, 4, 8).
    flags : tuple of dict
        Every trust check that fired, ``{"status": code, "message": text}`` (status 0: a note
        that does not change the status).
    torque_degree : int or None
        Degree of the gravity-gradient torque fitted (2: MacCullagh; 3: with the degree-3
        moments).
    force_model : str or None
        Force model the estimator flew ("kepler" or the perturbation terms joined by "+"),
        recorded by the front end.
    options : EstimatorOptions or None
        The estimator's options (:mod:`flybyinv.invert.common.options`), as run.
    sigma : ndarray, shape (5,) or None
        Formal 1-sigma of ``x`` (property, from ``covariance``).
    meta : dict
        Diagnostics (window, samples used, stencil, GM, search box, ...): for reading, not a
        contract; what callers rely on is in the fields above.
    """

    x: np.ndarray = None
    names: tuple = RATIO_NAMES
    truth: np.ndarray | None = None
    errors: np.ndarray | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "x", frozen_array("x", self.x, (5,), finite=False))
        set_(self, "truth", _optional("truth", self.truth, (5,)))
        set_(self, "errors", _optional("errors", self.errors, (5,)))
        set_(self, "names", tuple(self.names))
        _freeze_common(self, 5)

    def __repr__(self) -> str:
        return _short_repr(self, "ratios to Ixx")

    def _repr_html_(self) -> str:
        return _html_table(self, "ratio to Ixx")

    @property
    def inertia_tensor(self) -> np.ndarray:
        """The estimated tensor (3, 3) normalised to ``Ixx = 1`` (B axes)."""
        return inertia_from_ratios(self.x)

    def to_dict(self) -> dict:
        """JSON-ready dict (lists, plain floats; NaN/inf as None)."""
        return _jsonable({"family": "inertia", "names": list(self.names), "x": self.x,
                          "truth": self.truth, "errors": self.errors,
                          **_common_dict(self),
                          "history_x": self.history_x})


@dataclass(frozen=True, slots=True)
class ComOffsetEstimate(_Common):
    """Centre-of-mass offset from the Kepler fit (paper Sec. 2.4.2).

    Attributes
    ----------
    x : ndarray, shape (3,)
        Offset ``rho_c`` of the centre of mass from the reference point, in B (m).
    names : tuple of str
        ``("rho_x", "rho_y", "rho_z")``.
    truth : ndarray, shape (3,) or None
        True offset (m) when known.
    errors : ndarray, shape (3,) or None
        Absolute errors ``x - truth`` (m).
    fitness : float
        ``J`` of Eq. 16 at ``x`` (m^2).

    The other fields are as in :class:`InertiaEstimate`; ``status`` keys :data:`COM_STATUS`.
    """

    x: np.ndarray = None
    names: tuple = ("rho_x", "rho_y", "rho_z")
    truth: np.ndarray | None = None
    errors: np.ndarray | None = None

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "x", frozen_array("x", self.x, (3,), finite=False))
        set_(self, "truth", _optional("truth", self.truth, (3,)))
        set_(self, "errors", _optional("errors", self.errors, (3,)))
        set_(self, "names", tuple(self.names))
        _freeze_common(self, 3)

    def __repr__(self) -> str:
        return _short_repr(self, "m in B")

    def _repr_html_(self) -> str:
        return _html_table(self, "m, B")

    def to_dict(self) -> dict:
        """JSON-ready dict (lists, plain floats; NaN/inf as None)."""
        return _jsonable({"family": "com_offset", "names": list(self.names), "units": "m",
                          "x": self.x, "truth": self.truth, "errors": self.errors,
                          **_common_dict(self), "history_x": self.history_x})


@dataclass(frozen=True, slots=True)
class InversionResult:
    """Both estimates of :func:`flybyinv.invert.invert` (inertia first, then the offset, as in
    the paper's Sec. 2.5)."""

    inertia: InertiaEstimate
    com_offset: ComOffsetEstimate

    def __repr__(self) -> str:
        return f"<InversionResult:\n  {self.inertia!r}\n  {self.com_offset!r}>"

    def _repr_html_(self) -> str:
        return self.inertia._repr_html_() + self.com_offset._repr_html_()

    @property
    def success(self) -> bool:
        """True when both estimates are trusted."""
        return self.inertia.success and self.com_offset.success

    def to_dict(self) -> dict:
        return {"inertia": self.inertia.to_dict(), "com_offset": self.com_offset.to_dict()}
