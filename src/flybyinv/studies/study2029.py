"""The 2029 Apophis study from one call (issue 8 item 7): spin change, inversion accuracy, orbit.

:func:`~flybyinv.studies.spin_change.spin_study` — how the encounter changes the tumbling spin
over what is not known of it (phases uniform in time, the published uncertainties), with Earth
J2, Moon and Sun, from a start 32 h before perigee, compared mode by mode, and checked against a
start a day earlier (:mod:`flybyinv.studies.spin_change`, issue 16 item 5).

:func:`inversion_study` — on the tracked scenario (Goldstone passes, baseline noise) the joint
centre-of-mass fit and the batch attitude fit with the matched force model and with each term
left out (bias in units of the matched fit's formal sigma), on the arc that ends before the lunar
pass and the one that includes it (formal sigma ratio: what the second encounter adds).

:func:`run_study` — both, plus the force-model departures of the truth, written as JSON (every
number) and a Markdown report with figures (:mod:`flybyinv.report.study2029`).
"""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path

import numpy as np

from .._progress import progress_bar
from .._values import json_default, write_text_atomic
from ..dynamics import Perturbations
from ..errors import ScenarioError
from ..invert import invert_com_offset, invert_inertia
from ..invert.common import moments3 as M3
from ..invert.shape_error import ShapeModelPrior, consider_analysis
from ..scenarios import load_scenario, parse_scenario, simulate
from ..studies.spin_change import SPIN_SETS, spin_change_sweep, spin_study

__all__ = ["SPIN_SETS", "calibration", "inversion_study", "run_study", "spin_change_sweep",
           "spin_study", "tracked_scenario"]

DEFAULT_DRAWS = 1000
"""Spin states per set and sweep of the default study (binomial sigma ~1.2 % on a 18 %
fraction)."""
LUNAR_PASS_S = 90_000.0
"""Time (s after the start) of the closest approach to the Moon (~+25 h, 96 000 km)."""


def tracked_scenario(name: str = "apophis-2029", *, quick: bool = False, seed: int = 1,
                     n_points: int | None = None):
    """The scenario with Goldstone tracking at baseline noise: ``name`` itself when it has a
    ``[tracking]`` table, else ``name`` with the plan of ``apophis-2029-goldstone``. ``quick``:
    a small, coarse run (60 s output, rtol 1e-10, degree 2, 1000 points) for tests."""
    s = load_scenario(name)
    raw = {k: (dict(v) if isinstance(v, dict) else v) for k, v in s.raw.items()}
    if s.tracking is None:
        raw["tracking"] = load_scenario("apophis-2029-goldstone").raw["tracking"]
    if "epoch" not in s.orbit:
        raise ScenarioError(f"scenario {name!r} is not a real-date scenario (no `orbit.epoch`): "
                            "the 2029 study needs the EME2000 start state")
    raw["observation"].update(noise="paper-baseline", seed=seed, cadence=60.0)
    raw["propagation"].update(output_step=60.0)
    raw["body"].update(n_points=n_points or (1000 if quick else 4000))
    raw["body"].pop("spacing", None)
    if quick:
        raw["propagation"].update(rtol=1e-10, degree=2)
    return parse_scenario(raw, source=s.source)


def _combined(tracks: dict):
    """One Observations with the radar track's positions/velocities and the attitude track's
    attitude/omega (the two tracks share their samples in the Goldstone plan)."""
    from ..errors import ObservationFileError
    from ..observe.merge import merge_tracks

    try:
        return merge_tracks(list(tracks.values()), labels=list(tracks))
    except ObservationFileError as exc:
        raise ScenarioError(f"the study needs the tracks on the same samples: {exc}") from None


def _models(pert: Perturbations) -> dict:
    """Inversion force models: matched, each term left out, and none (Kepler)."""
    names = list(pert.names)
    out = {"matched": pert}
    for n in names:
        rest = [m for m in names if m != n]
        out[f"without-{n}"] = (Perturbations.from_names(rest, epoch=pert.epoch) if rest
                               else None)
    out["two-body"] = None
    return out


def inversion_study(sim, *, quick: bool = False, batch: bool = True, seed: int = 0,
                    progress: bool = False) -> dict:
    """Offset and inertia from the tracked passes (module docstring).

    Arcs: ``before`` = the passes that end before the lunar pass (:data:`LUNAR_PASS_S`),
    ``after`` = all passes. For each arc the joint offset fit with every model of
    :func:`_models`; the batch attitude fit (ratios, degree-3 moments) with the matched model on
    both arcs and with each term left out (``batch=False`` or ``quick``: none).
    """
    obs = _combined(sim.tracks)
    segs = obs.meta["segments"]
    before = [s for s in segs if s[1] < LUNAR_PASS_S]
    if not before:
        raise ScenarioError("no tracking pass ends before the lunar pass: cannot compare arcs")
    arcs = {"before": (segs[0][0], before[-1][1]), "after": (segs[0][0], segs[-1][1])}
    pert = obs.model.perturbations   # the data's force model (the matched fits fly it)
    body = sim.body
    c_true = np.asarray(body.com_offset)
    ratios_true = np.asarray(body.normalised_ratios)
    m3_true = M3.normalised_moments3(body)
    box = np.array([[-300.0, 300.0]] * 3)
    result = {"arcs": {k: list(v) for k, v in arcs.items()}, "segments": segs,
              "samples": {k: int(np.sum((obs.t >= a) & (obs.t <= b))) for k, (a, b) in
                          arcs.items()},
              "truth": {"com_offset_m": c_true.tolist(), "ratios": ratios_true.tolist(),
                        "moments3_over_ixx_m": np.asarray(m3_true).tolist()},
              "offset": {}, "inertia": {}}
    models = _models(pert)
    jobs = len(arcs) * len(models) + (0 if quick or not batch else 2 * (1 + len(pert.names)))
    with progress_bar(progress, total=jobs, desc="inversions") as bar:
        for arc, win in arcs.items():
            res = {}
            for label, model in models.items():
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    est = invert_com_offset(obs, bounds=box, method="joint", window=win,
                                            perturbations=model, truth=body)
                res[label] = _offset_record(est, c_true, caught)
                bar.update(1)
            sig = np.asarray(res["matched"]["sigma_m"])
            for label, r in res.items():
                r["bias_sigma"] = ((np.asarray(r["x_m"]) - np.asarray(res["matched"]["x_m"]))
                                   / sig).tolist()
            result["offset"][arc] = res
        if quick or not batch:
            result["inertia"] = {"skipped": "quick run" if quick else "batch=False"}
        else:
            result["inertia"] = _inertia_runs(obs, arcs, models, result, ratios_true, m3_true,
                                              bar, body)
    result["shape_model_error"] = shape_model_consider(obs, arcs["after"], pert, box, body)
    so = {arc: np.asarray(result["offset"][arc]["matched"]["sigma_m"]) for arc in arcs}
    result["offset_sigma_ratio_after_over_before"] = (so["after"] / so["before"]).tolist()
    return result


def shape_model_consider(obs, window, pert, box, body, prior: ShapeModelPrior | None = None
                         ) -> dict:
    """Consider covariance of the matched joint offset fit on ``window`` for the shape-model
    registration error (:mod:`flybyinv.invert.shape_error`, default prior)."""
    def offset(o):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            est = invert_com_offset(o, bounds=box, method="joint", window=window,
                                    perturbations=pert, truth=body)
        return est.x, est.covariance

    res = consider_analysis(offset, obs, prior, length_power=[1, 1, 1],
                            names=("rho_x", "rho_y", "rho_z"))
    return {"window": list(window), **res.to_dict()}


def _offset_record(est, c_true, caught) -> dict:
    return {"x_m": est.x.tolist(), "error_m": (est.x - c_true).tolist(),
            "sigma_m": np.sqrt(np.diag(est.covariance)).tolist(), "status": int(est.status),
            "message": est.message, "warnings": sorted({type(w.message).__name__ for w in caught}),
            "wall_time_s": float(est.wall_time)}


def _inertia_runs(obs, arcs, models, result, ratios_true, m3_true, bar, body) -> dict:
    out = {}
    start = None
    for arc in ("before", "after"):
        labels = ["matched"] + [m for m in models if m.startswith("without-")]
        res = {}
        for label in labels:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                est = invert_inertia(obs, method="batch", window=arcs[arc],
                                     perturbations=models[label], moments3=True, max_step=30.0,
                                     start=start, truth=body)
            sig = np.sqrt(np.diag(est.covariance))
            res[label] = {"x": est.x.tolist(), "sigma": sig.tolist(),
                          "error": (est.x - ratios_true).tolist(),
                          "error_sigma": ((est.x - ratios_true) / sig).tolist(),
                          "status": int(est.status), "message": est.message,
                          "warnings": sorted({type(w.message).__name__ for w in caught}),
                          "wall_time_s": float(est.wall_time),
                          "moments3": _moments3_record(est, m3_true)}
            if label == "matched" and arc == "before":
                start = est.x
            bar.update(1)
        sig = np.asarray(res["matched"]["sigma"])
        for r in res.values():
            r["bias_sigma"] = ((np.asarray(r["x"]) - np.asarray(res["matched"]["x"]))
                               / sig).tolist()
        out[arc] = res
    out["sigma_ratio_after_over_before"] = (np.asarray(out["after"]["matched"]["sigma"])
                                            / np.asarray(out["before"]["matched"]["sigma"])
                                            ).tolist()
    return out


def _moments3_record(est, m3_true) -> dict:
    """The seven observable degree-3 coordinates (m, ``T3 / Ixx`` projected on
    :func:`~flybyinv.invert.common.moments3.observable_basis`), their truth, sigma and error in
    sigma."""
    m3 = est.meta.get("moments3") or {}
    if "coordinates" not in m3 or "covariance_coordinates" not in m3:
        return {}
    u = np.asarray(m3["coordinates"], dtype=float)
    sig = np.sqrt(np.diag(np.asarray(m3["covariance_coordinates"], dtype=float)))
    u_true = M3.observable_basis().T @ np.asarray(m3_true, dtype=float)
    return {"coordinates_m": u.tolist(), "truth_m": u_true.tolist(), "sigma_m": sig.tolist(),
            "error_sigma": ((u - u_true) / sig).tolist()}


def calibration(sim, arcs: dict, pert, draws: int, seed: int, *, batch: bool = True,
                progress: bool = False) -> dict:
    """Is the matched fits' formal sigma the scatter? ``draws`` re-observations of the same
    truth (noise streams ``seed + 1 + k``), the joint offset and (``batch``) batch ratio fits on
    each arc; per component the mean and std of ``error / sigma`` (std of a unit std from
    ``draws`` draws: ~``1/sqrt(2 draws)``)."""
    from ..scenarios.simulate import observe_tracking

    meta = {"scenario": sim.scenario.name}
    box = np.array([[-300.0, 300.0]] * 3)
    c_true, r_true = np.asarray(sim.body.com_offset), np.asarray(sim.body.normalised_ratios)
    z = {f"{kind}_{arc}": [] for kind in ("offset", "ratios") for arc in arcs}
    with progress_bar(progress, total=draws, desc="calibration") as bar, \
            warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(draws):
            obs = _combined(observe_tracking(sim.scenario, sim.trajectory, c_true, meta,
                                             rng=seed + 1 + k))
            start = None
            for arc, win in arcs.items():
                e = invert_com_offset(obs, bounds=box, method="joint", window=win,
                                      perturbations=pert)
                z[f"offset_{arc}"].append((e.x - c_true) / np.sqrt(np.diag(e.covariance)))
                if batch:
                    i = invert_inertia(obs, method="batch", window=win, perturbations=pert,
                                       moments3=True, max_step=30.0, start=start)
                    start = i.x
                    z[f"ratios_{arc}"].append((i.x - r_true) / np.sqrt(np.diag(i.covariance)))
            bar.update(1)
    return {"draws": draws, "std_of_unit_std": float(1 / np.sqrt(2 * draws)),
            **{key: {"mean_z": np.mean(v, axis=0).tolist(),
                     "std_z": np.std(v, axis=0, ddof=1).tolist()}
               for key, v in z.items() if len(v) > 1}}


def run_study(scenario: str = "apophis-2029", out_dir=None, *, draws: int = DEFAULT_DRAWS,
              seed: int = 2029, quick: bool = False, batch: bool = True, calibrate: int = 0,
              progress: bool = False) -> dict:
    """The whole study; writes ``study.json`` to ``out_dir`` (the Markdown report and figures:
    :func:`flybyinv.report.study2029.write_report`, as ``flybyinv study`` does).

    ``draws``: spin states per set and sweep (:func:`~flybyinv.studies.spin_change.
    spin_study`). ``quick``: 6 coarse spin draws, a small coarse truth and no batch fits
    (seconds; for tests). ``calibrate``: that many re-observations to check the formal sigmas
    (:func:`calibration`).
    """
    t0 = time.perf_counter()
    draws = 6 if quick and draws == DEFAULT_DRAWS else draws
    spin = spin_study(draws, seed, quick=quick, progress=progress)
    sc = tracked_scenario(scenario, quick=quick, seed=seed)
    sim = simulate(sc, progress=progress)
    inv = inversion_study(sim, quick=quick, batch=batch, seed=seed, progress=progress)
    if calibrate:
        inv["calibration"] = calibration(
            sim, {k: tuple(v) for k, v in inv["arcs"].items()},
            sim.observations.model.perturbations,
            calibrate, seed, batch=batch and not quick, progress=progress)
    from .. import __version__

    results = {"scenario": sc.name, "scenario_digest": sc.digest, "seed": seed, "quick": quick,
               "flybyinv_version": __version__, "spin_change": spin, "inversion": inv,
               "force_model_departures": sim.departures,
               "perigee": sim.truth()["perigee"],
               "tracking": sim.truth().get("tracks"),
               "noise": "paper-baseline (relative 1e-7 position/velocity/omega, 1e-4 rad)",
               "wall_time_s": time.perf_counter() - t0}
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        write_text_atomic(out / "study.json", json.dumps(results, indent=2, default=json_default))
    return results
