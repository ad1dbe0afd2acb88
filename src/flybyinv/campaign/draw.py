"""One draw of a campaign: noisy observations of the shared truth, every estimator on them.

:func:`execute_chunk` is the task function every executor runs (module level, picklable; its
argument and result are plain dicts, lists and floats): a block of draws of one configuration
(:mod:`flybyinv.campaign.chunking`), each run by :func:`execute_draw`. The draw's random streams come from
``SeedSequence(entropy, spawn_key=(scenario, configuration, draw))``: child 0 draws the noise
(:func:`flybyinv.observe.observe`), child ``1 + k`` is the ``rng`` of estimator ``k``.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from .truth import load_truth_file, truth_trajectory

FAILED_STATUS = -99
"""Status stored when an estimator raised instead of returning (its message holds the error)."""

_TRAJ: dict = {}


def draw_seeds(entropy: int, key: tuple, n_estimators: int) -> list:
    """The draw's ``SeedSequence`` children: noise first, then one per estimator."""
    return np.random.SeedSequence(entropy, spawn_key=tuple(int(k) for k in key)).spawn(
        1 + n_estimators)


def _floats(a):
    if a is None:
        return None
    return [float(v) if math.isfinite(float(v)) else None for v in np.ravel(a)]


def _sigma(est):
    if est.covariance is not None:
        return np.sqrt(np.clip(np.diag(np.asarray(est.covariance)), 0.0, None))
    sig = est.meta.get("sigma") if isinstance(est.meta, dict) else None
    return None if sig is None else np.asarray(sig, dtype=float)


def _one_estimate(e, obs, truth, gen, measured=None):
    from ..invert import invert_com_offset, invert_inertia

    name, family, method, options = e
    if measured is None:   # the estimator's options object (checked when the file was read)
        from ..invert import COM_METHODS, INERTIA_METHODS

        registry = INERTIA_METHODS if family == "inertia" else COM_METHODS
        options = registry[method].options.from_mapping(options, source=f"estimator {name!r}")
        if hasattr(options, "for_body"):   # "linear": the body is known here, as in the CLI
            options = options.for_body(truth["bounds"], moments3_truth=truth.get("moments3"))
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if measured is not None:
                est = _measured_estimate(e, measured[0], obs, measured[1], truth)
            elif family == "inertia":
                est = invert_inertia(obs, method=method, truth=truth["ratios"], rng=gen,
                                     options=options)
            else:
                est = invert_com_offset(obs, method=method, bounds=truth["bounds"],
                                        truth=truth["com_offset"], rng=gen, options=options)
        except Exception as exc:  # noqa: BLE001 - stored as a failed draw, never silent
            est, err = None, f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    seen, warns = set(), []
    for w in caught:
        text = f"{w.category.__name__}: {w.message}"
        if text not in seen:
            seen.add(text)
            warns.append(text)
    dim = 5 if family == "inertia" else 3
    true = truth["ratios"] if family == "inertia" else truth["com_offset"]
    if est is None:
        return {"estimator": name, "family": family, "method": method,
                "status": FAILED_STATUS, "message": f"failed: {err}", "warnings": warns,
                "x": [None] * dim, "truth": _floats(true), "error": [None] * dim,
                "sigma": [None] * dim, "wall_s": wall}
    return {"estimator": name, "family": family, "method": method, "status": int(est.status),
            "message": str(est.message), "warnings": warns, "x": _floats(est.x),
            "truth": _floats(true),
            "error": _floats(np.asarray(est.x) - true),
            "sigma": _floats(_sigma(est)) or [None] * dim, "wall_s": wall}


_MEASURED: dict = {}


def _measurement_tracks(measured: dict):
    """``(tracks at the configuration's instrument levels, shape)`` of a payload's
    ``measured`` record (the scenario's ``[[tracking.measurement]]`` tables; cached per
    process)."""
    from dataclasses import replace

    from ..errors import CampaignError
    from ..observe.tracking_config import measurement_tracks_from_dict
    from ..scenarios import build_shape, load_scenario
    from .grid import INSTRUMENT_AXES
    from .spec import apply_overrides

    key = (measured["scenario"], repr(measured.get("overrides")))
    if key not in _MEASURED:
        sc = apply_overrides(load_scenario(measured["scenario"]), measured.get("overrides", {}))
        if sc.tracking is None or not sc.tracking.get("measurement"):
            raise CampaignError(f"scenario {measured['scenario']!r} has no "
                                "[[tracking.measurement]] tracks: instrument noise levels and "
                                "measured estimators need them")
        _MEASURED[key] = (measurement_tracks_from_dict(sc.tracking), build_shape(sc))
    tracks, shape = _MEASURED[key]
    out = []
    for t in tracks:
        fields = {INSTRUMENT_AXES[a][1]: v for a, v in measured["instruments"].items()
                  if INSTRUMENT_AXES[a][0] == t.kind}
        out.append(replace(t, noise=replace(t.noise, **fields)) if fields else t)
    return out, shape


def _measured_estimate(e, values, obs, traj, truth):
    """One estimator of instrument measurements (:data:`~flybyinv.invert.registry.
    MEASURED_METHODS`): the attitude is the truth's (attitude known), the a-priori orbit and
    the attitude start the truth's at the first datum (the fits are least squares from there:
    what a real fit takes from an SPK kernel and a lightcurve spin solution)."""
    from ..invert.registry import MEASURED_METHODS

    _, family, method, options = e
    spec = MEASURED_METHODS[method]
    draw = {k: options[k] for k in spec.draw_options if k in options}
    opts = spec.options.from_mapping({k: v for k, v in options.items() if k not in draw},
                                     source=f"estimator {method!r}")
    data = [v for v in values if v.kind in spec.kinds]
    if not data:
        raise ValueError(f"{method}: no {' / '.join(spec.kinds)} measurements in this "
                         "scenario's tracks")
    if family == "com_offset":
        if draw.get("with_states", False):
            data = [obs, *data]
        t0 = min(float(np.min(d.t)) for d in data)
        k = int(np.argmin(np.abs(traj.t - t0)))
        from ..invert.orbit import kepler_states
        r, v = kepler_states(traj.r_c[k], traj.v_c[k], np.array([t0 - traj.t[k]]),
                             float(truth["gm"]))
        return spec.engine(data, attitude=traj, bounds=truth["bounds"], x0=np.r_[r[0], v[0]],
                           truth=truth["com_offset"], options=opts)
    att = obs if draw.get("with_attitude", False) else None
    t0 = min(float(np.min(d.t)) for d in data + ([att] if att is not None else []))
    k = int(np.searchsorted(traj.t, t0 - 1e-6))
    orbit = {"r0": traj.r_c[k], "v0": traj.v_c[k], "t0": float(traj.t[k]),
             "c": truth["com_offset"]}
    start = {"q0": traj.q[k], "omega0": traj.omega[k], "ratios": truth["ratios"]}
    return spec.engine(data, orbit=orbit, start=start, attitude=att, truth=truth["ratios"],
                       options=opts)


def execute_draw(payload: dict, truth: dict | None = None) -> dict:
    """Run one draw.

    Parameters
    ----------
    payload : dict
        ``scenario``, ``configuration``, ``draw`` (indices), ``entropy`` (campaign seed),
        ``noise`` (levels per source), ``kind``, optional ``angular_velocity_law`` (default
        "per-component"), ``cadence`` (s), ``window`` ((t0, t1) s),
        ``estimators`` (list of ``(name, family, method, options)``), ``truth_file``.
    truth : dict, optional
        The scenario's truth (Dask passes the scattered value); default read (once per
        process) from ``payload['truth_file']``.

    Returns
    -------
    dict
        ``key`` (scenario, configuration, draw), ``estimates`` (one dict per estimator:
        ``x``, ``truth``, ``error`` (``x - truth``, absolute), ``sigma``, ``status``, ``message``, ``warnings``,
        ``wall_s``) and ``wall_s`` of the whole draw.
    """
    from .._worker_env import tune_allocator
    from ..observe import observe
    from ..observe.noise_spec import noise_from_spec

    tune_allocator()  # once per process: a Dask worker's allocator settings cost 1.5x
    t_start = time.perf_counter()
    if truth is None:
        truth = load_truth_file(payload["truth_file"])
    key = (payload["scenario"], payload["configuration"], payload["draw"])
    tid = id(truth)
    if tid not in _TRAJ:
        if len(_TRAJ) >= 8:
            _TRAJ.pop(next(iter(_TRAJ)))
        _TRAJ[tid] = (truth, truth_trajectory(truth))
    traj = _TRAJ[tid][1]
    seeds = draw_seeds(payload["entropy"], key, len(payload["estimators"]))
    noise = noise_from_spec({**payload["noise"], "kind": payload["kind"], "name": "campaign",
                             "angular_velocity_law": payload.get("angular_velocity_law",
                                                                 "per-component")},
                            where="campaign configuration noise")
    obs = observe(traj, truth["com_offset"], cadence=payload["cadence"],
                  window=tuple(payload["window"]), noise=noise,
                  rng=np.random.default_rng(seeds[0]))
    values = ()
    if payload.get("measured"):  # the instruments' own stream: SeedSequence child of the noise
        from ..observe.measurements.base import join
        from ..observe.measurements.simulate import observe_measurements
        tracks, shape = _measurement_tracks(payload["measured"])
        out = observe_measurements(traj, truth["com_offset"], tracks,
                                   rng=np.random.default_rng(seeds[0].spawn(1)[0]),
                                   shape=shape)
        by_kind = {}
        for vs in out.values():
            for v in vs:
                by_kind.setdefault(v.kind, []).append(v)
        values = [join(vs) for vs in by_kind.values()]
    from ..invert.registry import MEASURED_METHODS
    estimates = [_one_estimate(e, obs, truth, np.random.default_rng(seeds[1 + k]),
                               measured=(values, traj) if e[2] in MEASURED_METHODS else None)
                 for k, e in enumerate(payload["estimators"])]
    return {"key": list(key), "estimates": estimates,
            "wall_s": time.perf_counter() - t_start}


def execute_chunk(task: dict, truth: dict | None = None) -> list:
    """Run the draws ``task['draws']`` of one configuration, one after another.

    ``task`` is a payload of :func:`execute_draw` with ``draws`` (list of draw indices) in place
    of ``draw`` (:func:`flybyinv.campaign.chunking.chunk_task`). Returns one result per draw, in
    order, each exactly what :func:`execute_draw` returns for that draw alone (its seeds come
    from its identity, not from its place in the chunk)."""
    base = {k: v for k, v in task.items() if k != "draws"}
    return [execute_draw({**base, "draw": d}, truth) for d in task["draws"]]
