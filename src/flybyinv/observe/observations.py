"""The observed data handed from observe/ to invert/."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from .._values import frozen_array
from .model import FIELDS, FRAME_PAPER, ObservationModel

QUAT_NORM_TOL = 1e-6
"""Largest accepted ``| |q| - 1 |`` of an observed quaternion."""

DEFAULT_FRAME = FRAME_PAPER


LEGACY_META_KEYS = ("noise", "gm", "perturbations", "epoch_tdb", "epoch", "frame", "observables")
"""Keys of the loose metadata that :class:`ObservationModel` replaced (moved into the model)."""

_VALUES = ("r_o", "v_o", "q", "omega")
_SIGMAS = ("sigma_r", "sigma_v", "sigma_att", "sigma_omega")
_CORRS = ("corr_r", "corr_v")


@dataclass(frozen=True, slots=True)
class Observations:
    """Sampled observables of the reference point and attitude (docs/design.md §8).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time since the model's epoch (s), strictly increasing.
    r_o : ndarray, shape (n, 3), or None
        Reference-point position in N (m): ``r_o = r_c - R(q) c``.
    v_o : ndarray, shape (n, 3), or None
        Reference-point velocity in N (m/s): ``v_o = v_c - R(q) (omega × c)``.
    q : ndarray, shape (n, 4), or None
        Attitude quaternion, scalar first, rotating B into N; unit norm within 1e-6.
    omega : ndarray, shape (n, 3), or None
        Angular velocity of B relative to N, in B (rad/s).
    sigma_r, sigma_v : ndarray, shape (n, 3), optional
        1-sigma of each N component of ``r_o`` (m) and ``v_o`` (m/s). Zeros (the default) mean
        noise-free.
    sigma_att : ndarray, shape (n, 3), optional
        1-sigma of the body-frame attitude-error rotation vector (rad); see
        :class:`~flybyinv.observe.NoiseModel`.
    sigma_omega : ndarray, shape (n, 3), optional
        1-sigma of each component of ``omega`` (rad/s).
    corr_r, corr_v : ndarray, shape (n, 3), optional
        Correlation coefficients ``(xy, xz, yz)`` of the errors of ``r_o`` and ``v_o`` (line-of-
        sight noise); None: uncorrelated. The covariance is
        ``C_ij = sigma_i sigma_j corr_ij`` (:mod:`flybyinv.observe.whitening`).
    model : ObservationModel, optional
        How the data were made: observables, noise law, force model, GM, epoch, frame
        (:mod:`flybyinv.observe.model`). Default: built from the legacy keys of ``meta``
        (``noise``, ``gm``, ``perturbations``, ``epoch_tdb``/``epoch``, ``frame``,
        ``observables``), which are then removed from ``meta``. The values of an observable the
        model does not record are absent (None), whatever was passed.
    meta : dict
        Provenance: ``reference_point``, ``seed``, ``scenario``, ``cadence``, ``window``,
        ``track``, ``segments``, ``flybyinv_version``, ``unit_conversions`` (file readers) ...

    Raises
    ------
    ValueError
        Wrong shape or a non-finite value (naming the field), ``t`` not strictly increasing,
        a quaternion off unit norm by more than 1e-6, a negative sigma, an observable the model
        records but whose values are missing.
    TypeError
        ``meta`` not a dict, ``model`` not an ObservationModel.

    Examples
    --------
    >>> import numpy as np
    >>> n = 5
    >>> obs = Observations(t=np.arange(n) * 10.0, r_o=np.tile([4e7, 0, 0], (n, 1)),
    ...                    v_o=np.tile([0, 3e3, 0], (n, 1)), q=np.tile([1.0, 0, 0, 0], (n, 1)),
    ...                    omega=np.tile([0, 0, 1e-4], (n, 1)))
    >>> len(obs), len(obs.window(10.0, 30.0)), len(obs.subsample(2))
    (5, 3, 3)
    >>> obs.with_meta(scenario="demo").meta["scenario"]
    'demo'
    """

    t: np.ndarray
    r_o: np.ndarray | None = None
    v_o: np.ndarray | None = None
    q: np.ndarray | None = None
    omega: np.ndarray | None = None
    sigma_r: np.ndarray | None = None
    sigma_v: np.ndarray | None = None
    sigma_att: np.ndarray | None = None
    sigma_omega: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    model: ObservationModel | None = None
    corr_r: np.ndarray | None = None
    corr_v: np.ndarray | None = None

    def __post_init__(self):
        t = frozen_array("t", self.t, (-1,))
        n = t.shape[0]
        if n > 1 and not np.all(np.diff(t) > 0):
            first = int(np.argmax(np.diff(t) <= 0)) + 1
            raise ValueError(f"`t` must be strictly increasing (sample {first} is not later "
                             "than the one before)")
        set_ = object.__setattr__
        set_(self, "t", t)
        if not isinstance(self.meta, dict):
            raise TypeError(f"`meta` must be a dict, got {type(self.meta).__name__}")
        meta = copy.deepcopy(self.meta)
        model = self.model
        if model is None:
            model = ObservationModel.from_legacy_meta(meta)
        elif not isinstance(model, ObservationModel):
            raise TypeError(f"`model` must be an ObservationModel, got {type(model).__name__}")
        for key in LEGACY_META_KEYS:
            meta.pop(key, None)
        set_(self, "meta", meta)
        set_(self, "model", model)
        for kind, (value, sigma) in FIELDS.items():
            if not model.observes(kind):
                set_(self, value, None)
                set_(self, sigma, None)
                continue
            arr = getattr(self, value)
            if arr is None:
                raise ValueError(f"`{value}` is missing: the observation model records "
                                 f"{kind}")
            shape = (n, 4) if value == "q" else (n, 3)
            arr = frozen_array(value, arr, shape)
            if value == "q" and n:
                dev = np.abs(np.sqrt(np.einsum("ij,ij->i", arr, arr)) - 1.0)
                if np.any(dev > QUAT_NORM_TOL):
                    first = int(np.argmax(dev > QUAT_NORM_TOL))
                    raise ValueError(f"`q` must hold unit quaternions (| |q| - 1 | <= "
                                     f"{QUAT_NORM_TOL:g}); sample {first} is off by "
                                     f"{dev[first]:.3g}")
            set_(self, value, arr)
            sig = getattr(self, sigma)
            sig = frozen_array(sigma, np.zeros((n, 3)) if sig is None else sig, (n, 3))
            if np.any(sig < 0.0):
                raise ValueError(f"`{sigma}` must be >= 0 (a 1-sigma)")
            set_(self, sigma, sig)
        for name, kind in zip(_CORRS, ("position", "velocity"), strict=True):
            corr = getattr(self, name)
            if corr is None or not model.observes(kind):
                set_(self, name, None)
                continue
            corr = frozen_array(name, corr, (n, 3))
            if np.any(np.abs(corr) > 1.0):
                raise ValueError(f"`{name}` holds correlation coefficients, |rho| <= 1")
            set_(self, name, None if not np.any(corr) else corr)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        """One line: samples, time span, each recorded observable with its shape and unit, the
        noise law, force model and track (no array dump)."""
        n = len(self)
        span = (f"t {self.t[0]:.6g}..{self.t[-1]:.6g} s" if n else "empty")
        units = {"r_o": "m", "v_o": "m/s", "q": "B->N", "omega": "rad/s"}
        arrays = ", ".join(f"{name} {tuple(getattr(self, name).shape)} {units[name]}"
                           for name in _VALUES if getattr(self, name) is not None)
        noise = "none" if self.is_noise_free else self.model.noise.to_dict()["kind"]
        return (f"<Observations: {n} samples, {span}; {arrays or 'no state observables'}; "
                f"noise {noise}; force model {self.model.force_model[:40]}; "
                f"track {str(self.meta.get('track') or '-')[:30]}>")

    @property
    def observables(self) -> tuple:
        """The observable kinds these data record (``model.observables``)."""
        return self.model.observables

    @property
    def is_noise_free(self) -> bool:
        """True when every recorded sigma is zero (the data are the true states)."""
        return not any(np.any(getattr(self, s)) for s in _SIGMAS
                       if getattr(self, s) is not None)

    def _take(self, index) -> Observations:
        arrays = {name: (None if getattr(self, name) is None else getattr(self, name)[index])
                  for name in ("t", *_VALUES, *_SIGMAS, *_CORRS)}
        return Observations(**arrays, meta=self.meta, model=self.model)

    def window(self, t_start: float, t_end: float) -> Observations:
        """The samples with ``t_start <= t <= t_end`` (s, inclusive), metadata unchanged.

        Raises
        ------
        ValueError
            ``t_start`` or ``t_end`` not finite, or ``t_end < t_start``.
        """
        t_start, t_end = float(t_start), float(t_end)
        if not (np.isfinite(t_start) and np.isfinite(t_end)):
            raise ValueError(f"`t_start` and `t_end` must be finite, got {t_start}, {t_end}")
        if t_end < t_start:
            raise ValueError(f"`t_end` ({t_end}) must be >= `t_start` ({t_start})")
        return self._take((self.t >= t_start) & (self.t <= t_end))

    def subsample(self, every: int) -> Observations:
        """Every ``every``-th sample, starting with the first; metadata unchanged.

        Raises
        ------
        ValueError
            ``every`` not an integer >= 1.
        """
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ValueError(f"`every` must be an integer >= 1, got {every!r}")
        return self._take(slice(None, None, int(every)))

    def with_meta(self, updates: dict | None = None, /, **kwargs) -> Observations:
        """A copy whose ``meta`` is updated with ``updates`` and the keyword arguments."""
        meta = copy.deepcopy(self.meta)
        meta.update(updates or {})
        meta.update(kwargs)
        return replace(self, meta=meta)

    def with_model(self, model: ObservationModel) -> Observations:
        """A copy with another observation model (e.g. fewer observables)."""
        return replace(self, model=model)
