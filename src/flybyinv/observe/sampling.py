"""``observe``: from a propagated Trajectory to what an observer records."""

from __future__ import annotations

import math

import numpy as np

from .. import __version__
from ..core.observe.observables import reference_point_state
from ..dynamics.trajectory import Trajectory
from .model import OBSERVABLES, ObservationModel
from .noise import NoiseModel, apply_noise
from .observations import LEGACY_META_KEYS, QUAT_NORM_TOL, Observations

TIME_TOL = 1e-9
"""Absolute tolerance (s) for matching sample times to the cadence grid and window edges."""

_NO_NOISE = NoiseModel.none()

REFERENCE_POINT = "origin of the body frame B (the shape model's reference point)"


def _time_tol(t: np.ndarray) -> float:
    # 1e-9 s, widened to 1e-12 relative for time stamps large enough that accumulated
    # rounding in t = t0 + k*h could exceed it (|t| > 1e3 s).
    return max(TIME_TOL, 1e-12 * float(np.max(np.abs(t))) if t.size else TIME_TOL)


def _normalise_rng(rng):
    """Return ``(generator, seed)``; ``seed`` is recorded in the observations' metadata."""
    if isinstance(rng, np.random.Generator):
        return rng, None
    if rng is None:
        seed = np.random.SeedSequence().entropy  # fresh, but recorded: reproducible
        return np.random.default_rng(seed), seed
    if isinstance(rng, bool) or not isinstance(rng, (int, np.integer)):
        raise TypeError(f"`rng` must be a numpy Generator, an int seed or None, got {rng!r}")
    if rng < 0:
        raise ValueError(f"`rng` seed must be >= 0, got {rng}")
    return np.random.default_rng(int(rng)), int(rng)


def _com_offset(com_offset) -> np.ndarray:
    value = getattr(com_offset, "com_offset", com_offset)  # a MassModel or a (3,) vector
    try:
        c = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`com_offset` must be a (3,) array in B (m): {exc}") from None
    if c.shape != (3,):
        raise ValueError(f"`com_offset` must have shape (3,), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("`com_offset` must be finite")
    return c


def _select(t: np.ndarray, cadence, window) -> np.ndarray:
    """Indices of the samples inside ``window`` and on the ``cadence`` grid."""
    tol = _time_tol(t)
    keep = np.ones(t.shape[0], dtype=bool)
    if window is not None:
        try:
            t_start, t_end = (float(x) for x in window)
        except (TypeError, ValueError):
            raise ValueError(f"`window` must be a pair (t_start, t_end) in s, got {window!r}") \
                from None
        if not (math.isfinite(t_start) and math.isfinite(t_end)):
            raise ValueError(f"`window` must be finite, got {window!r}")
        if t_end < t_start:
            raise ValueError(f"`window` end {t_end} s must be >= its start {t_start} s")
        keep = (t >= t_start - tol) & (t <= t_end + tol)
        if not np.any(keep):
            raise ValueError(f"`window` ({t_start}, {t_end}) s holds no sample; the trajectory "
                             f"spans [{t[0]}, {t[-1]}] s")
    idx = np.flatnonzero(keep)
    if cadence is None:
        return idx
    if isinstance(cadence, bool) or not isinstance(cadence, (int, float, np.integer,
                                                             np.floating)):
        raise TypeError(f"`cadence` must be a number of seconds, got {cadence!r}")
    cadence = float(cadence)
    if not math.isfinite(cadence) or cadence <= 0.0:
        raise ValueError(f"`cadence` must be finite and > 0 s, got {cadence}")
    ts = t[idx]
    t0 = ts[0]  # the grid starts at the first sample inside the window
    k = np.rint((ts - t0) / cadence)
    on_grid = np.abs(ts - (t0 + k * cadence)) <= tol
    n_grid = math.floor((ts[-1] - t0 + tol) / cadence) + 1
    if np.count_nonzero(on_grid) != n_grid:
        steps = np.diff(ts)
        spacing = (f"{steps.min():.12g} s" if steps.size and np.ptp(steps) <= tol
                   else f"between {steps.min():.6g} and {steps.max():.6g} s" if steps.size
                   else "undefined (one sample)")
        raise ValueError(f"`cadence` {cadence:.12g} s is not a multiple of the trajectory's "
                         f"sample spacing ({spacing}): {n_grid - np.count_nonzero(on_grid)} of "
                         f"{n_grid} grid times have no sample. Propagate with an output step "
                         "that divides the cadence.")
    return idx[on_grid]


def observe(trajectory: Trajectory, com_offset, *, cadence: float | None = None,
            window: tuple[float, float] | None = None, noise: NoiseModel = _NO_NOISE,
            rng=None, meta: dict | None = None,
            observables: tuple = OBSERVABLES) -> Observations:
    """Sample what an observer records of a propagated trajectory (docs/design.md §8).

    ``r_o = r_c - R(q) c`` (paper Eq. 13), ``v_o = v_c - R(q) (omega × c)``, ``q`` and
    ``omega``, optionally noisy (:class:`NoiseModel`).

    Parameters
    ----------
    trajectory : Trajectory
        Centre-of-mass state in N and attitude (B -> N), omega in B.
    com_offset : array_like, shape (3,), or MassModel
        Centre-of-mass offset ``c`` from the reference point, in B (m); an object with a
        ``com_offset`` attribute (a :class:`~flybyinv.body.mass_model.MassModel`) is accepted.
    cadence : float, optional
        Observation interval (s). Keeps the samples at ``t0 + k·cadence`` (within 1e-9 s, or
        1e-12·``|t|`` for large times), ``t0`` being the first sample inside ``window``. The
        trajectory's output step must divide the cadence. Default: every sample.
    window : (float, float), optional
        ``(t_start, t_end)`` (s), inclusive. Default: the whole trajectory.
    noise : NoiseModel, optional
        Default :meth:`NoiseModel.none` (noise-free, all sigmas zero); ``None`` means the same.
    rng : numpy.random.Generator, int or None
        Random stream. An int is a seed (``np.random.default_rng``) and is recorded in
        ``meta["seed"]``; ``None`` draws a fresh seed from OS entropy and records it too, so
        every run can be repeated; a Generator is used as given (``meta["seed"] = None``).
    meta : dict, optional
        Extra metadata, merged last (overrides the defaults below). Keys of the observation
        model (``gm``, ``perturbations``, ``epoch_tdb``, ``epoch``, ``frame``) given here
        override the trajectory's in the model.
    observables : tuple of str
        The kinds measured (default all four); the others are absent from the result.

    Returns
    -------
    Observations
        ``model`` (:class:`~flybyinv.observe.model.ObservationModel`) records the observables,
        the noise law, the trajectory's force model and GM, its TDB epoch and frame (from the
        trajectory's metadata: :func:`flybyinv.dynamics.propagate` writes them; else Kepler,
        Earth's GM, no epoch, docs/design.md §3's frame N). ``meta`` holds ``scenario``,
        ``reference_point``, ``seed``, ``cadence``, ``window``, ``flybyinv_version``.
        The true ``com_offset`` is deliberately *not* recorded: it is what invert/ estimates.

    Raises
    ------
    TypeError
        ``trajectory`` not a Trajectory, ``noise`` not a NoiseModel, ``rng`` of a wrong type,
        ``cadence`` not a number, ``meta`` not a dict.
    ValueError
        Bad ``com_offset``, ``window`` or ``cadence`` (including a cadence the trajectory's
        output step does not divide), or trajectory quaternions off unit norm.

    Examples
    --------
    >>> obs = observe(traj, [1.0, -2.0, 0.5], cadence=60.0,
    ...               noise=NoiseModel.paper_baseline(), rng=42)  # doctest: +SKIP
    """
    if not isinstance(trajectory, Trajectory):
        raise TypeError(f"`trajectory` must be a Trajectory, got {type(trajectory).__name__}")
    noise = NoiseModel.none() if noise is None else noise
    if not isinstance(noise, NoiseModel):
        raise TypeError(f"`noise` must be a NoiseModel, got {type(noise).__name__}")
    if meta is not None and not isinstance(meta, dict):
        raise TypeError(f"`meta` must be a dict, got {type(meta).__name__}")
    c = _com_offset(com_offset)
    if len(trajectory) == 0:
        raise ValueError("`trajectory` holds no samples")
    idx = _select(trajectory.t, cadence, window)
    gen, seed = _normalise_rng(rng)

    t = trajectory.t[idx]
    q = trajectory.q[idx]
    dev = np.abs(np.sqrt(np.einsum("ij,ij->i", q, q)) - 1.0)
    if np.any(dev > QUAT_NORM_TOL):
        first = int(idx[np.argmax(dev > QUAT_NORM_TOL)])
        raise ValueError(f"`trajectory.q` must hold unit quaternions: sample {first} is off "
                         f"unit norm by {dev.max():.3g} (> {QUAT_NORM_TOL:g}); renormalise it")
    omega = trajectory.omega[idx]
    r_o, v_o = reference_point_state(trajectory.r_c[idx], trajectory.v_c[idx], q, omega, c)
    (r_o, v_o, q, omega), (s_r, s_v, s_a, s_w) = apply_noise(noise, r_o, v_o, q, omega, gen, t=t)

    tm = dict(trajectory.meta)
    extra = dict(meta or {})
    for key in LEGACY_META_KEYS:
        if key in extra and key != "noise":
            tm[key] = extra.pop(key)
    extra.pop("noise", None)
    model = ObservationModel.from_trajectory_meta(tm, noise=noise, observables=observables)
    out_meta = {
        "reference_point": REFERENCE_POINT,
        "seed": None if (rng is None and noise.is_none) else seed,
        "scenario": tm.get("scenario"),
        "cadence": None if cadence is None else float(cadence),
        "window": None if window is None else [float(window[0]), float(window[1])],
        "flybyinv_version": __version__,
    }
    out_meta.update(extra)
    return Observations(t=t, r_o=r_o, v_o=v_o, q=q, omega=omega, sigma_r=s_r, sigma_v=s_v,
                        sigma_att=s_a, sigma_omega=s_w, meta=out_meta, model=model)
