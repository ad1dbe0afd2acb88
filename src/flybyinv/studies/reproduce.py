"""The paper's Section 3 reproduced end to end: five cases, two windows, one report.

For each case (uniform and radial ellipsoid; homogeneous, bilobed and rubble-pile Apophis):
simulate the flyby without noise, invert the inertia ratios (Euler residual + PSO, Sec. 2.4.1) and
the centre-of-mass offset (Kepler fit + PSO, Sec. 2.4.2) on

* the paper's window: the first 40,000 s from the Table 2 state (beyond 3e8 m from Earth), and
* a window of the same length centred on perigee (3.8e7 m), where the torque is ~1000x stronger
  but three model errors of the paper's estimators show: the torque is evaluated at the tracked
  reference point instead of the unknown centre of mass (a ~15 m lever at 3.8e7 m), the
  second-degree torque model misses the asymmetric body's third-degree torque, and the body's
  quadrupole force moves the centre of mass off a pure Kepler orbit. A diagnostic fit with the
  torque at the true centre of mass, and the torque-model errors themselves along each window
  (:func:`torque_model_errors`), separate the first two.

Each finished case is stored at once (``cases/<name>-<digest>.json`` + ``.npz``, no pickle: see
:mod:`flybyinv.studies.case_store`), so an interrupted run resumes where it stopped.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..body import MassModel
from ..body.mass_model import ratio_errors
from ..dynamics import time_of_perigee
from ..invert import invert_com_offset, invert_inertia
from ..scenarios import load_scenario, simulate
from ..studies.case_store import CaseStoreError, load_case, save_case

PAPER_CASES = (
    ("paper-ellipsoid-uniform", "Ellipsoid, uniform"),
    ("paper-ellipsoid-radial", "Ellipsoid, radial"),
    ("paper-apophis-homogeneous", "Homogeneous"),
    ("paper-apophis-bilobed", "Bilobed"),
    ("paper-apophis-rubble-pile", "Rubble pile"),
)
PAPER_WINDOW = (0.0, 40_000.0)
"""The paper's data window (Sec. 3.1: "approximately 40,000 seconds ... starting from the initial
state")."""


CASE_FORMAT = 5
"""Version of the stored case files; part of the settings digest, so old files are not reused."""


@dataclass(frozen=True)
class ReproduceSettings:
    """Sizes of a reproduction run. ``quick()`` for the README's few-minute run, ``full()`` for
    the paper's sizes (2000 PSO iterations, 50 particles)."""

    n_points: int = 20_000
    max_iter: int = 2000
    n_particles: int = 50
    window_length: float = 40_000.0
    seed: int = 2029
    shape_file: str | None = None
    shape_units: str = "m"  # one default everywhere (issue 7 item 7): SI, as the CLI and TOML
    shape_scale_to: float | None = None
    cases: tuple = tuple(name for name, _ in PAPER_CASES)

    @classmethod
    def quick(cls, **kw) -> ReproduceSettings:
        return cls(**{"n_points": 8000, "max_iter": 1000, **kw})

    @classmethod
    def full(cls, **kw) -> ReproduceSettings:
        return cls(**kw)

    @property
    def digest(self) -> str:
        blob = json.dumps([CASE_FORMAT, asdict(self)], sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:12]


@dataclass(frozen=True)
class CaseResult:
    """One case: the true body, its perigee, and the estimates per window."""

    name: str
    label: str
    body: MassModel
    shape_vertices: np.ndarray | None
    shape_faces: np.ndarray | None
    perigee_time: float
    perigee_distance: float
    windows: dict            # window name -> (t_start, t_end)
    inertia: dict            # window name -> InertiaEstimate
    com_offset: dict         # window name -> ComOffsetEstimate
    inertia_true_arm: dict   # window name -> InertiaEstimate with the torque arm from the true c
    timings: dict = field(default_factory=dict)
    torque_model_error: dict = field(default_factory=dict)  # window -> {model: max rel. error}

    def to_dict(self) -> dict:
        return {"name": self.name, "label": self.label, "body": self.body.to_dict(),
                "perigee_time_s": self.perigee_time, "perigee_distance_m": self.perigee_distance,
                "windows": {k: list(v) for k, v in self.windows.items()},
                "inertia": {k: v.to_dict() for k, v in self.inertia.items()},
                "com_offset": {k: v.to_dict() for k, v in self.com_offset.items()},
                "inertia_true_arm": {k: v.to_dict() for k, v in self.inertia_true_arm.items()},
                "torque_model_error": self.torque_model_error, "timings_s": self.timings}


def _scenario(name: str, settings: ReproduceSettings, duration: float):
    s = load_scenario(name)
    body = {"n_points": settings.n_points}
    if settings.shape_file and s.body["shape"] == "apophis-like":
        body.update(shape="file", file=str(Path(settings.shape_file).resolve()),
                    units=settings.shape_units)
        if settings.shape_scale_to is not None:
            body["scale_to"] = settings.shape_scale_to
    return s.replace(body=body, propagation={"duration": duration},
                     observation={"window": [0.0, duration], "noise": "none"})


TORQUE_MODELS = {
    "degree 2 at the reference point (paper)": (2, "reference"),
    "degree 2 at the true centre of mass": (2, "com"),
    "degree 3 at the true centre of mass": (3, "com"),
}
"""Torque models compared with the simulation's (degree 4 at the centre of mass)."""


def torque_model_errors(sim, window, n_states: int = 201) -> dict:
    """Torque-model error over ``window`` for each of :data:`TORQUE_MODELS`:
    ``max_k |tau_model(t_k) - tau(t_k)| / max_k |tau(t_k)|`` over ``n_states`` states, ``tau`` the
    simulated degree-4 torque (Eq. 6). Relative to the window's largest torque, not state by
    state: the torque passes near zero when r_B nears a principal axis, where a state-by-state
    ratio measures rounding, not the model.

    The paper's Euler residual uses the second-degree (MacCullagh) torque at the tracked
    reference point ``r_o = r_c - R c``; the other rows move it to the true centre of mass and
    add the third-degree term, so the floor each model error sets can be read off directly."""
    from .. import GM_EARTH
    from ..dynamics import MassMomentGravity, gravity_force_torque, rotation_matrices

    traj, body = sim.trajectory, sim.body
    t = np.asarray(traj.t)
    idx = np.unique(np.searchsorted(t, np.linspace(window[0], window[1], n_states))
                    .clip(0, t.size - 1))
    gm = float(traj.meta.get("gm", GM_EARTH))
    r_c, q = np.asarray(traj.r_c)[idx], np.asarray(traj.q)[idx]
    r_o = r_c - rotation_matrices(q) @ np.asarray(body.com_offset)
    tau = gravity_force_torque(body, r_c, q, gravity=MassMomentGravity(4), gm=gm)[1]
    tau_max = float(np.linalg.norm(tau, axis=1).max())
    worst = {}
    for name, (degree, where) in TORQUE_MODELS.items():
        tm = gravity_force_torque(body, r_o if where == "reference" else r_c, q,
                                  gravity=MassMomentGravity(degree), gm=gm)[1]
        worst[name] = float(np.linalg.norm(tm - tau, axis=1).max())
    return {name: v / tau_max for name, v in worst.items()}


def run_case(name: str, label: str, settings: ReproduceSettings) -> CaseResult:
    """Simulate one case (noise-free) and invert it on the paper's and the perigee window."""
    timings = {}
    t0 = time.perf_counter()
    probe = _scenario(name, settings, 1.0)
    from ..scenarios import initial_state

    ini = initial_state(probe)
    tp = time_of_perigee(np.array(ini.r_c), np.array(ini.v_c), probe.orbit["gm"])
    half = 0.5 * settings.window_length
    duration = float(np.ceil((tp + half) / 5.0) * 5.0 + 10.0)
    sim = simulate(_scenario(name, settings, duration))
    timings["simulate"] = time.perf_counter() - t0
    t_peri = float(np.round((tp - half) / 5.0) * 5.0)
    windows = {"paper": PAPER_WINDOW, "perigee": (t_peri, t_peri + settings.window_length)}
    pso = {"max_iter": settings.max_iter, "n_particles": settings.n_particles}
    inertia, com, true_arm, torque_err = {}, {}, {}, {}
    for k, (wname, window) in enumerate(windows.items()):
        torque_err[wname] = torque_model_errors(sim, window)
        t1 = time.perf_counter()
        inertia[wname] = invert_inertia(sim.observations, method="paper-pso", window=window,
                                        truth=sim.body, rng=settings.seed + 2 * k, **pso)
        # Diagnostic, not the paper's procedure: the same fit with the torque evaluated at the
        # true centre of mass instead of the tracked reference point. What error remains is the
        # floor of the second-degree torque model itself (the missing third-degree torque).
        true_arm[wname] = invert_inertia(sim.observations, method="paper-pso", window=window,
                                         truth=sim.body, rng=settings.seed + 2 * k,
                                         com_offset=np.array(sim.body.com_offset), **pso)
        t2 = time.perf_counter()
        com[wname] = invert_com_offset(sim.observations, bounds=sim.body,
                                       inertia=inertia[wname], method="paper-pso",
                                       window=window, truth=sim.body,
                                       rng=settings.seed + 2 * k + 1, **pso)
        timings[f"inertia_{wname}"] = t2 - t1
        timings[f"com_{wname}"] = time.perf_counter() - t2
    mesh = None
    from ..scenarios import build_shape

    shape = build_shape(sim.scenario)
    mesh = getattr(shape, "mesh", None)
    verts = None if mesh is None else np.asarray(mesh.vertices)
    faces = None if mesh is None else np.asarray(mesh.faces)
    return CaseResult(name=name, label=label, body=sim.body, shape_vertices=verts,
                      shape_faces=faces, perigee_time=float(tp),
                      perigee_distance=float(sim.trajectory.distance.min()), windows=windows,
                      inertia=inertia, com_offset=com, inertia_true_arm=true_arm,
                      timings=timings, torque_model_error=torque_err)


def reproduce(out_dir: str | Path, settings: ReproduceSettings | None = None, *,
              progress: bool = True) -> list[CaseResult]:
    """Run every case of ``settings``, storing each in ``out_dir/cases`` as it finishes and
    loading those finished by an earlier (interrupted) run with the same settings.

    Draw the report with :func:`flybyinv.report.write_reproduction_report`."""
    settings = ReproduceSettings.quick() if settings is None else settings
    out = Path(out_dir)
    store = out / "cases"
    store.mkdir(parents=True, exist_ok=True)
    labels = dict(PAPER_CASES)
    results = []
    for i, name in enumerate(settings.cases, 1):
        stem = store / f"{name}-{settings.digest}"
        if stem.with_suffix(".json").exists():
            try:
                results.append(load_case(stem, (CaseResult,)))
                if progress:
                    print(f"[{i}/{len(settings.cases)}] {name}: finished earlier, loaded "
                          f"{stem.name}.json")
                continue
            except CaseStoreError as exc:  # incomplete or altered: recompute, say so
                print(f"[{i}/{len(settings.cases)}] {name}: stored case unusable, "
                      f"recomputing ({exc})", flush=True)
        if progress:
            print(f"[{i}/{len(settings.cases)}] {name}: simulating and inverting ...", flush=True)
        res = run_case(name, labels.get(name, name), settings)
        save_case(stem, res)  # atomic: an interrupted run never leaves a half-written case
        results.append(res)
        if progress:
            e = res.inertia["paper"]
            c = res.com_offset["paper"]
            err = np.max(np.abs(ratio_errors(e.x, e.truth)[0]))
            print(f"    paper window: max |ratio error| {err:.2e}, "
                  f"max |offset error| {np.max(np.abs(c.errors)):.2e} m  "
                  f"({sum(res.timings.values()):.1f} s)", flush=True)
    if set(settings.cases) == {n for n, _ in PAPER_CASES}:  # whole Sec. 3: add 3.3 (issue 9)
        from ..studies.section33 import run_section33
        run_section33(out / "section-3.3", full=settings.max_iter >= 2000, progress=progress)
    return results
