"""The observed data handed from observe/ to invert/."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, replace

import numpy as np

from .._values import frozen_array

QUAT_NORM_TOL = 1e-6
"""Largest accepted ``| |q| - 1 |`` of an observed quaternion."""

DEFAULT_FRAME = "N: geocentric inertial, X toward initial position, Z along initial orbit normal"


@dataclass(frozen=True, slots=True)
class Observations:
    """Sampled observables of the reference point and attitude (design.md "Observables").

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time since the epoch (s), strictly increasing.
    r_o : ndarray, shape (n, 3)
        Reference-point position in N (m): ``r_o = r_c - R(q) c``.
    v_o : ndarray, shape (n, 3)
        Reference-point velocity in N (m/s): ``v_o = v_c - R(q) (omega × c)``.
    q : ndarray, shape (n, 4)
        Attitude quaternion, scalar first, rotating B into N; unit norm within 1e-6.
    omega : ndarray, shape (n, 3)
        Angular velocity of B relative to N, in B (rad/s).
    sigma_r, sigma_v : ndarray, shape (n, 3), optional
        1-sigma of each component of ``r_o`` (m) and ``v_o`` (m/s) used when the data were
        generated. Zeros (the default) mean noise-free.
    sigma_att : ndarray, shape (n, 3), optional
        1-sigma of the body-frame attitude-error rotation vector (rad); see
        :class:`~flybyinv.observe.NoiseModel`.
    sigma_omega : ndarray, shape (n, 3), optional
        1-sigma of each component of ``omega`` (rad/s).
    meta : dict
        ``frame`` (description of N, or "ICRF"), ``epoch`` (ISO string or None), ``gm``
        (m^3/s^2), ``reference_point`` (description), ``noise`` (``NoiseModel.to_dict()``),
        ``seed`` (int or None), ``scenario``, ``flybyinv_version``, and optionally ``cadence``,
        ``window``, ``unit_conversions`` (set by the file readers).

    Raises
    ------
    ValueError
        Wrong shape or a non-finite value (naming the field), ``t`` not strictly increasing,
        a quaternion off unit norm by more than 1e-6, or a negative sigma.
    TypeError
        ``meta`` not a dict.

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
    r_o: np.ndarray
    v_o: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    sigma_r: np.ndarray | None = None
    sigma_v: np.ndarray | None = None
    sigma_att: np.ndarray | None = None
    sigma_omega: np.ndarray | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        t = frozen_array("t", self.t, (-1,))
        n = t.shape[0]
        if n > 1 and not np.all(np.diff(t) > 0):
            first = int(np.argmax(np.diff(t) <= 0)) + 1
            raise ValueError(f"`t` must be strictly increasing (sample {first} is not later "
                             "than the one before)")
        set_ = object.__setattr__
        set_(self, "t", t)
        for name in ("r_o", "v_o", "omega"):
            set_(self, name, frozen_array(name, getattr(self, name), (n, 3)))
        q = frozen_array("q", self.q, (n, 4))
        if n:
            dev = np.abs(np.sqrt(np.einsum("ij,ij->i", q, q)) - 1.0)
            if np.any(dev > QUAT_NORM_TOL):
                first = int(np.argmax(dev > QUAT_NORM_TOL))
                raise ValueError(f"`q` must hold unit quaternions (| |q| - 1 | <= "
                                 f"{QUAT_NORM_TOL:g}); sample {first} is off by {dev[first]:.3g}")
        set_(self, "q", q)
        for name in ("sigma_r", "sigma_v", "sigma_att", "sigma_omega"):
            value = getattr(self, name)
            arr = frozen_array(name, np.zeros((n, 3)) if value is None else value, (n, 3))
            if np.any(arr < 0.0):
                raise ValueError(f"`{name}` must be >= 0 (a 1-sigma)")
            set_(self, name, arr)
        if not isinstance(self.meta, dict):
            raise TypeError(f"`meta` must be a dict, got {type(self.meta).__name__}")
        set_(self, "meta", copy.deepcopy(self.meta))

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def is_noise_free(self) -> bool:
        """True when every sigma is zero (the data are the true states)."""
        return not any(np.any(getattr(self, s)) for s in
                       ("sigma_r", "sigma_v", "sigma_att", "sigma_omega"))

    def _take(self, index) -> Observations:
        arrays = {name: getattr(self, name)[index] for name in
                  ("t", "r_o", "v_o", "q", "omega", "sigma_r", "sigma_v", "sigma_att",
                   "sigma_omega")}
        return Observations(**arrays, meta=self.meta)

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
