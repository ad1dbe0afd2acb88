"""Front-end validation of the inversions: one rule per raise, naming the parameter or field.

The engines (``euler_pso.paper_pso``, ``kepler_fit.paper_pso``, later ones of issue 4) trust what
comes out of here: an :class:`ObservationWindow` of finite, shape-checked arrays with unit
quaternions, a positive ``gm``, a Generator and its recorded seed, truths of the right shape and
checked options.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ... import GM_EARTH
from ...body.mass_model import MassModel, normalised_ratios
from ...errors import EstimationError
from .options import perturbations_from  # noqa: F401  (callers import it here)
from .stencil import ORDERS, check_uniform

_FIELDS = {"t": (-1,), "r_o": (-1, 3), "v_o": (-1, 3), "q": (-1, 4), "omega": (-1, 3)}
_SIGMAS = ("sigma_r", "sigma_v", "sigma_att", "sigma_omega")
_VALUE_OF = {"sigma_r": "r_o", "sigma_v": "v_o", "sigma_att": "q", "sigma_omega": "omega"}


@dataclass(frozen=True)
class ObservationWindow:
    """The samples inside the window, as plain validated float64 arrays (SI, frames as in
    :class:`~flybyinv.observe.Observations`); ``q`` is renormalised to unit length. The values
    and sigmas of an observable the data do not record are NaN (any use shows at once); the
    front end has checked that the estimator does not need it (``model.require``).
    ``corr_r``/``corr_v`` are the line-of-sight correlations (None: uncorrelated) and ``model``
    the :class:`~flybyinv.observe.model.ObservationModel` (None for duck-typed data)."""

    t: np.ndarray
    r_o: np.ndarray
    v_o: np.ndarray
    q: np.ndarray
    omega: np.ndarray
    sigma_r: np.ndarray
    sigma_v: np.ndarray
    sigma_att: np.ndarray
    sigma_omega: np.ndarray
    window: tuple
    corr_r: np.ndarray | None = None
    corr_v: np.ndarray | None = None
    model: object = None

    @property
    def observables(self) -> tuple:
        from ...observe.model import OBSERVABLES
        return OBSERVABLES if self.model is None else self.model.observables

    def take(self, index, window=None) -> ObservationWindow:
        """The samples ``index`` (slice, stride or mask) of every array; ``window`` defaults to
        the span of the samples kept."""
        cut = {f: (None if getattr(self, f) is None
                   else np.ascontiguousarray(getattr(self, f)[index]))
               for f in ("t", "r_o", "v_o", "q", "omega", "sigma_r", "sigma_v", "sigma_att",
                         "sigma_omega", "corr_r", "corr_v")}
        t = cut["t"]
        return replace(self, **cut, window=(float(t[0]), float(t[-1])) if window is None
                       else window)


def observation_window(obs, window) -> ObservationWindow:
    """Check ``obs`` (duck-typed: fields t, r_o, v_o, q, omega, optional sigma_*) and cut
    ``window = (t_start, t_end)`` (s, inclusive; None = all samples). Fields of observables that
    ``obs.model`` does not record may be None: they become NaN."""
    arrays = {}
    model = getattr(obs, "model", None)
    if not hasattr(obs, "t"):
        raise EstimationError(f"`obs` has no field `t` (expected Observations-like data with "
                              f"fields {tuple(_FIELDS)})")
    for name, shape in _FIELDS.items():
        if not hasattr(obs, name):
            raise EstimationError(f"`obs` has no field `{name}` (expected Observations-like data "
                                  f"with fields {tuple(_FIELDS)})")
        value = getattr(obs, name)
        if value is None and name != "t" and model is not None:
            n = arrays["t"].shape[0]
            arrays[name] = np.full((n, shape[1]), np.nan)
            continue
        try:
            a = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise EstimationError(f"`obs.{name}` is not a float array: {exc}") from None
        n = arrays["t"].shape[0] if arrays else -1
        want = tuple(n if s == -1 else s for s in shape)
        if a.ndim != len(shape) or any(w != -1 and w != s for w, s in zip(want, a.shape)):
            raise EstimationError(f"`obs.{name}` must have shape {want}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise EstimationError(f"`obs.{name}` contains {np.count_nonzero(~np.isfinite(a))} "
                                  "non-finite value(s) (NaN or inf)")
        arrays[name] = a
    t = arrays["t"]
    n = t.shape[0]
    for name in _SIGMAS:
        value = getattr(obs, name, None)
        if value is None and model is not None and np.isnan(arrays[_VALUE_OF[name]]).all():
            arrays[name] = np.full((n, 3), np.nan)
            continue
        a = np.zeros((n, 3)) if value is None else np.asarray(value, dtype=np.float64)
        if a.shape != (n, 3) or not np.all(np.isfinite(a)) or np.any(a < 0):
            raise EstimationError(f"`obs.{name}` must be a finite, non-negative ({n}, 3) array")
        arrays[name] = a
    for name in ("corr_r", "corr_v"):
        value = getattr(obs, name, None)
        arrays[name] = None if value is None else np.asarray(value, dtype=np.float64)
    if n < 2:
        raise EstimationError(f"`obs.t` must hold at least 2 samples, got {n}")
    if not np.all(np.diff(t) > 0):
        raise EstimationError("`obs.t` must be strictly increasing")
    qn = np.linalg.norm(arrays["q"], axis=1)
    if np.any(qn == 0):
        raise EstimationError("`obs.q` holds a zero quaternion")
    arrays["q"] = arrays["q"] / qn[:, None]
    if window is None:
        lo, hi = float(t[0]), float(t[-1])
    else:
        try:
            lo, hi = (float(v) for v in window)
        except (TypeError, ValueError):
            raise EstimationError(f"`window` must be (t_start, t_end) in s, got "
                                  f"{window!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            raise EstimationError(f"`window` must be finite with t_end > t_start, got {window!r}")
        tol = 1e-9 * max(1.0, float(t[-1] - t[0]))
        if lo < t[0] - tol or hi > t[-1] + tol:
            raise EstimationError(f"`window` ({lo:g}, {hi:g}) s lies outside the data "
                                  f"[{t[0]:g}, {t[-1]:g}] s")
    keep = (t >= lo) & (t <= hi)
    if np.count_nonzero(keep) < 2:
        raise EstimationError(f"`window` ({lo:g}, {hi:g}) s holds fewer than 2 samples")
    cut = {k: (None if v is None else np.ascontiguousarray(v[keep])) for k, v in arrays.items()}
    return ObservationWindow(**cut, window=(lo, hi), model=model)


def check_stencil(win: ObservationWindow, order) -> int:
    """The window must be uniformly sampled and long enough for the stencil of ``order``."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order not in ORDERS:
        raise EstimationError(f"`order` must be one of {ORDERS}, got {order!r}")
    need = int(order) + 2  # order + 1 points, and at least 2 derivatives for 5 unknowns
    from .segments import segment_slices  # gaps: each segment uniform, the longest long enough

    parts = segment_slices(win.t)
    if len(parts) > 1:
        for sl in parts:
            if sl.stop - sl.start >= 2:
                check_uniform(win.t[sl])
        if max(sl.stop - sl.start for sl in parts) < need:
            raise EstimationError(f"no pass between the gaps of `window` holds the {need} "
                                  f"samples the {order + 1}-point stencil (order={order}) needs")
        return int(order)
    if win.t.size < need:
        raise EstimationError(f"`window` holds {win.t.size} samples; the {order + 1}-point "
                              f"stencil (order={order}) drops {order // 2} at each end and the "
                              f"inversion needs at least 2 left, so at least {need} samples")
    check_uniform(win.t)
    return int(order)


def resolve_gm(gm, obs) -> tuple[float, str]:
    """``gm`` argument, else the data's (``obs.model.gm``), else Earth's GM; finite and > 0."""
    source = "argument"
    if gm is None:
        model = getattr(obs, "model", None)
        gm, source = (model.gm, "observation model") if model is not None else (GM_EARTH,
                                                                              "default")
    try:
        gm = float(gm)
    except (TypeError, ValueError):
        raise EstimationError(f"`gm` must be a number (m^3/s^2), got {gm!r}") from None
    if not (math.isfinite(gm) and gm > 0):
        raise EstimationError(f"`gm` must be finite and > 0 (m^3/s^2), got {gm}")
    return gm, source


def normalise_rng(rng):
    """``(Generator, seed)``: an int seed is recorded; None draws a fresh recorded seed; a
    Generator is used as is (seed None)."""
    if isinstance(rng, np.random.Generator):
        return rng, None
    if rng is None:
        seed = int(np.random.SeedSequence().entropy)
        return np.random.default_rng(seed), seed
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)) or rng < 0:
        raise EstimationError(f"`rng` must be a numpy Generator, an int seed >= 0 or None, "
                              f"got {rng!r}")
    return np.random.default_rng(int(rng)), int(rng)


def inertia_truth(truth):
    """(5,) ratios from a MassModel, a (3, 3) tensor or (5,) ratios; None stays None."""
    if truth is None:
        return None
    if isinstance(truth, MassModel):
        return np.array(truth.normalised_ratios)
    a = np.asarray(truth, dtype=np.float64)
    if a.shape == (3, 3):
        a = normalised_ratios(a)
    if a.shape != (5,) or not np.all(np.isfinite(a)):
        raise EstimationError(f"`truth` must be a MassModel, a (3, 3) inertia tensor or the five "
                              f"ratios (5,), finite; got shape {a.shape}")
    return a


def com_truth(truth):
    """(3,) offset (m, B) from a MassModel or a vector; None stays None."""
    if truth is None:
        return None
    a = np.asarray(truth.com_offset if isinstance(truth, MassModel) else truth, dtype=np.float64)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise EstimationError(f"`truth` must be a MassModel or a finite (3,) offset in B (m), "
                              f"got shape {a.shape}")
    return a


def com_bounds(bounds) -> np.ndarray:
    """(3, 2) box in B (m): a MassModel's point bounding box or ``[[lo, hi]] * 3``."""
    if bounds is None:
        raise EstimationError("`bounds` is required: a MassModel (its bounding box) or a (3, 2) "
                              "array [[lo, hi], ...] in B (m)")
    if isinstance(bounds, MassModel):
        p = np.asarray(bounds.points)
        return np.stack([p.min(axis=0), p.max(axis=0)], axis=1)
    b = np.asarray(bounds, dtype=np.float64)
    if b.shape != (3, 2) or not np.all(np.isfinite(b)) or not np.all(b[:, 1] > b[:, 0]):
        raise EstimationError(f"`bounds` must be a finite (3, 2) array with hi > lo (m), got "
                              f"{b.tolist() if b.size <= 12 else b.shape}")
    return b


SEARCHES = ("pso", "exact")
"""``search`` of ``method="paper-pso"``: the paper's swarm, or the fitness' exact minimiser."""


def stencil_spacing(win: ObservationWindow, diff_step) -> int:
    """Samples between the stencil's points for ``diff_step`` (s; None: 1, adjacent samples).

    Raises
    ------
    EstimationError
        ``diff_step`` is not a whole multiple of the window's cadence (to 1e-9 relative).
    """
    if diff_step is None:
        return 1
    h = float(np.min(np.diff(win.t)))
    k = round(float(diff_step) / h)
    if k < 1 or abs(k * h - float(diff_step)) > 1e-9 * float(diff_step):
        raise EstimationError(f"`diff_step` ({diff_step:g} s) must be a whole multiple of the "
                              f"cadence of the data ({h:g} s)")
    return k


def check_reading_span(win: ObservationWindow, order: int, spacing: int,
                       savgol_window) -> None:
    """The reading's filter (``order * spacing + savgol_window`` samples, plus one) and at least
    two derivatives must fit in the window, or in its longest pass between gaps."""
    from .segments import segment_slices

    span = int(order) * int(spacing) + (0 if savgol_window is None else int(savgol_window) - 1)
    longest = max(sl.stop - sl.start for sl in segment_slices(win.t))
    if longest < span + 2:
        raise EstimationError(f"the reading's filter spans {span + 1} samples (`order`={order}, "
                              f"`diff_step` = {spacing} samples, `savgol_window`="
                              f"{savgol_window}) and needs {span + 2}; the window's longest "
                              f"pass holds {longest}")
