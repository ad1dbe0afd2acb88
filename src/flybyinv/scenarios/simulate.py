"""From a :class:`Scenario` to a body, a trajectory and observations (the forward pipeline)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..body import (
    Ellipsoid,
    MassModel,
    apophis_like,
    build_body,
    density_from_name,
    load_shape,
    scale_to_extent,
)
from ..body.summary import BodySummary, summarise, warn_if_implausible
from ..dynamics import (
    DOP853,
    RK4,
    InitialState,
    MassMomentGravity,
    Perturbations,
    Trajectory,
    flyby_initial_orbit,
    force_model_departures,
    gravity_from_name,
    perigee,
    propagate,
    shift_start,
    time_of_perigee,
)
from ..errors import NoiseSpecError, ScenarioError
from ..observe import NoiseModel, Observations, observe
from ..observe.noise_spec import noise_from_spec
from .memory import check_run_memory
from .outputs import FILES, check_output_folder, write_simulation  # noqa: F401
from .schema import Scenario, track_file_name  # noqa: F401 - re-exported
from .window import parse_time


@dataclass(frozen=True)
class Simulation:
    """Everything a forward run produced: the scenario, the true body, trajectory, observations."""

    scenario: Scenario
    body: MassModel
    trajectory: Trajectory
    observations: Observations
    departures: dict | None = None
    tracks: dict | None = None
    """``{track name: Observations}`` of the scenario's ``[tracking]`` plan (passes in
    ``meta["segments"]``), or None without one."""
    measurements: dict | None = None
    """``{kind: value}`` of its ``[[tracking.measurement]]`` tables (:mod:`.measured`)."""

    def truth(self) -> dict:
        """The body's true mass properties and the run's provenance (``truth.json``)."""
        return {"scenario": self.scenario.to_dict(), "flybyinv_version": __version__,
                "body": self.body.to_dict(),
                "perigee": self.perigee(),
                "closest_approach": self.closest_approach(),
                "trajectory_meta": self.trajectory.meta,
                **self._real_date(),
                **({"tracks": {k: {"samples": len(o), "segments": o.meta["segments"],
                                   "dropped_passes": o.meta["dropped_passes"],
                                   "observables": list(o.observables)}
                               for k, o in self.tracks.items()}} if self.tracks else {})}

    def perigee(self) -> dict:
        """The perigee, from one source: the propagated trajectory when the run passes it (the
        root of ``r . v`` on its Hermite interpolant, the force model's own), else the Kepler
        perigee of the initial state (outside the run). ``time_s`` (s of the run), ``distance_m``,
        ``in_run``, ``source`` and, for a real date, ``time_tdb``."""
        tr = self.trajectory
        if self.passes_perigee:
            t_p, r_p = perigee(tr)
            source = "propagated trajectory (full force model)"
        else:
            gm = self.scenario.orbit["gm"]
            r0, v0 = np.array(tr.r_c[0]), np.array(tr.v_c[0])
            t_p = float(time_of_perigee(r0, v0, gm)) + float(tr.t[0])
            h = np.cross(r0, v0)      # q = p / (1 + e), p = h^2 / GM (conic)
            e = np.linalg.norm(np.cross(v0, h) / gm - r0 / np.linalg.norm(r0))
            r_p = float(h @ h / gm / (1.0 + e))
            source = "Kepler orbit of the initial state (the run does not reach perigee)"
        out = {"time_s": float(t_p), "distance_m": float(r_p), "in_run": self.passes_perigee,
               "source": source}
        epoch = tr.meta.get("epoch_tdb")
        if epoch is not None:
            from astropy.time import Time, TimeDelta
            out["time_tdb"] = (Time(epoch, scale="tdb") + TimeDelta(t_p, format="sec")).isot
        return out

    def _real_date(self) -> dict:
        """Epoch and force-model departures of a real-date scenario."""
        epoch = self.trajectory.meta.get("epoch_tdb")
        if epoch is None:
            return {}
        return {"epoch_tdb": epoch, "force_model_departures": self.departures}

    @property
    def passes_perigee(self) -> bool:
        """Whether the run passes perigee (the distance has its minimum inside the run, not at
        either end)."""
        k = int(np.argmin(self.trajectory.distance))
        return 0 < k < len(self.trajectory.distance) - 1

    def closest_approach(self) -> dict:
        """Closest distance of the run (m), its time (s) and whether it is the perigee."""
        d = self.trajectory.distance
        k = int(np.argmin(d))
        return {"distance_m": float(d[k]), "time_s": float(self.trajectory.t[k]),
                "is_perigee": self.passes_perigee}


def build_shape(scenario: Scenario):
    """The scenario's shape in B (m)."""
    b = scenario.body
    if b["shape"] == "inertia":
        raise ScenarioError(f"{scenario.source}: `body.shape` = 'inertia' has no shape model "
                            f"(the body is given by its inertia numbers)")
    if b["shape"] == "ellipsoid":
        shape = Ellipsoid(*b["semi_axes"])
    elif b["shape"] == "apophis-like":
        shape = apophis_like()
    else:
        shape = load_shape(b["file"], units=b["units"], reference=b["reference"])
    if b["scale_to"] is not None:
        shape = scale_to_extent(shape, b["scale_to"])
    return shape


def build_scenario_body(scenario: Scenario, shape=None) -> MassModel:
    """The scenario's :class:`MassModel` (shape × density, normalised to the total mass);
    ``shape``: the scenario's shape when already built (:func:`build_shape`)."""
    b = scenario.body
    if b["shape"] == "inertia":
        from ..body import body_from_inertia
        tensor = {"inertia": b["inertia"]} if "inertia" in b else {
            "principal_moments": b["principal_moments"]}
        return body_from_inertia(**tensor, total_mass=b["total_mass"],
                                 com_offset=b["com_offset"], name=scenario.name)
    density = density_from_name(b["density"], **b["density_params"])
    # The direct sum flies the cloud itself; the mass-moment model the exact solid (uniform).
    moments = "cloud" if scenario.propagation["gravity"] == "direct-sum" else "exact"
    return build_body(build_shape(scenario) if shape is None else shape, density,
                      n_points=b["n_points"],
                      spacing=b["spacing"], total_mass=b["total_mass"],
                      name=f"{scenario.name}", moments=moments)


def initial_state(scenario: Scenario, body: MassModel | None = None) -> InitialState:
    """Initial centre-of-mass state (paper frame, or EME2000 at the epoch) and attitude.

    With ``attitude.spin`` set, the attitude is that published tumbling state (SAM, phases
    ``attitude.phi0``/``psi0`` in deg) for ``body``'s inertia tensor (the set's own ratios in
    B's axes when no body is given). The periods and pole are kept; E/E0 follows from them and
    the body's ratios (a mass-point cloud's ratios differ from the published ones by its
    discretisation, ~1e-2 at 2000 points, which moves E/E0 by a few 1e-3)."""
    o, a = scenario.orbit, scenario.attitude
    if "r_c" in o:
        r_c, v_c = np.array(o["r_c"]), np.array(o["v_c"])
    elif "e" in o:
        from ..dynamics import hyperbola_state
        angles = {} if o["frame"] != "eme2000" else {
            "inclination": math.radians(o["inclination_deg"]),
            "raan": math.radians(o["raan_deg"]), "arg_perigee": math.radians(o["arg_perigee_deg"])}
        r_c, v_c = hyperbola_state(o["q"], o["e"], distance=o["distance"],
                                   time_to_perigee=o["time_to_perigee"], frame=o["frame"],
                                   gm=o["gm"], **angles)
    else:
        r_c, v_c = flyby_initial_orbit(o["distance"], o["speed"], o["perigee"], o["gm"])
    if "spin" in a:
        from ..dynamics.spin import PUBLISHED_SPINS
        st = PUBLISHED_SPINS[a["spin"]].state(
            np.radians(a["phi0"]), np.radians(a["psi0"]),
            inertia=None if body is None else np.array(body.inertia_tensor),
            energy_tolerance=1e-3 if body is None else np.inf)
        return InitialState(r_c, v_c, st.q, st.omega)
    axis = np.array(a["spin_axis"]) / np.linalg.norm(a["spin_axis"])
    q0 = np.array(a["q0"])
    if "euler_sequence" in a:
        from ..dynamics import attitude_from_euler
        q0 = attitude_from_euler(a["euler_sequence"], a["euler_angles_deg"], degrees=True)
    return InitialState(r_c, v_c, q0, a["spin_rate"] * axis)


def frame_of(scenario: Scenario) -> str:
    """Description of the scenario's inertial frame N (recorded in every file it writes)."""
    from ..observe.model import FRAME_EME2000, FRAME_PAPER

    eme = str(scenario.orbit.get("frame", "")).lower() == "eme2000"
    return FRAME_EME2000 if eme else FRAME_PAPER


def perturbations_of(scenario: Scenario) -> Perturbations:
    """The scenario's perturbing terms (``propagation.perturbations``) at its epoch."""
    return Perturbations.from_names(scenario.propagation.get("perturbations", []),
                                    epoch=scenario.orbit.get("epoch"))


def noise_model(scenario: Scenario) -> NoiseModel:
    """The scenario's :class:`NoiseModel` (``observation.noise``: a name, a multiple of one,
    levels with or without units, or a table; :data:`~flybyinv.observe.noise.NOISE_SPEC_HELP`)."""
    try:
        return noise_from_spec(scenario.observation["noise"], where="noise")
    except NoiseSpecError as exc:
        raise ScenarioError(f"{scenario.source}: `observation.noise` {exc}") from None


def perigee_time(scenario: Scenario) -> float:
    """Time (s, from the start of the run) of the Kepler perigee of the initial state.

    Raises
    ------
    ScenarioError
        The initial state is bound (elliptic or parabolic): flybyinv models hyperbolic flybys.
    """
    try:
        state = initial_state(scenario)
    except ValueError as exc:
        raise ScenarioError(f"{scenario.source}: `orbit`: {exc}") from None
    gm = scenario.orbit["gm"]
    r = float(np.linalg.norm(state.r_c))
    energy = 0.5 * float(state.v_c @ state.v_c) - gm / r
    if energy <= 0.0:
        v_esc = math.sqrt(2.0 * gm / r)
        raise ScenarioError(
            f"{scenario.source}: `orbit`: the initial state is bound to Earth (specific orbital "
            f"energy {energy:.4g} J/kg <= 0; speed {math.sqrt(float(state.v_c @ state.v_c)):.6g}"
            f" m/s below the escape speed {v_esc:.6g} m/s at {r:.6g} m). flybyinv models "
            "hyperbolic flybys: raise `orbit.speed` (or |`orbit.v_c`|)")
    # a negative `orbit.start_offset` starts the run that much earlier (same initial state at
    # the epoch), so perigee comes that much later in the run's time
    return (float(time_of_perigee(np.asarray(state.r_c), np.asarray(state.v_c), gm))
            - scenario.orbit.get("start_offset", 0.0))


def resolve_window(scenario: Scenario, t_perigee: float) -> tuple[float, float]:
    """``observation.window`` in seconds from the start of the run (perigee-relative edges
    resolved with ``t_perigee``), checked against ``[0, propagation.duration]``."""
    duration = scenario.propagation["duration"]
    edges = []
    for value in scenario.observation["window"]:
        anchor, offset = parse_time(value, "edge")
        edges.append(offset + (t_perigee if anchor == "perigee" else 0.0))
    w0, w1 = edges
    if not (0.0 <= w0 < w1 <= duration + 1e-9):
        raise ScenarioError(
            f"{scenario.source}: `observation.window` {list(scenario.observation['window'])} is "
            f"[{w0:.6g}, {w1:.6g}] s with perigee at {t_perigee:.6g} s; it must lie in "
            f"[0, propagation.duration = {duration:g}] s with start < end")
    return (w0, min(w1, duration))


@dataclass(frozen=True)
class Setup:
    """A scenario's inputs, built and checked before any propagation (:func:`prepare`)."""

    shape: object
    summary: BodySummary | None
    perigee_time: float
    window: tuple
    noise: NoiseModel
    duration: float

    @property
    def perigee_in_run(self) -> bool:
        """Whether the run (``[0, duration]`` s) contains the Kepler perigee."""
        return 0.0 <= self.perigee_time <= self.duration


def prepare(scenario: Scenario, *, warn: bool = True) -> Setup:
    """Validate everything a run needs before it starts: the shape (file read, size and density
    plausible: :class:`~flybyinv.errors.PlausibilityWarning` when not), the initial state
    (hyperbolic), the window (perigee-relative edges resolved) and the noise."""
    b = scenario.body
    shape = summary = None  # shape "inertia": the body is its numbers, no shape to check
    if b["shape"] != "inertia":
        shape = build_shape(scenario)
        density_from_name(b["density"], **b["density_params"])  # bad parameters fail here
        summary = summarise(shape, b["total_mass"])
        if warn:
            warn_if_implausible(summary, stacklevel=3)
    tp = perigee_time(scenario)
    return Setup(shape, summary, tp, resolve_window(scenario, tp), noise_model(scenario),
                 scenario.propagation["duration"])


def _with_mass_change(scenario, body, ini, traj, departures, **kwargs):
    """The trajectory flown through the scenario's ``[mass_change]`` (at ``t_c`` after the
    perigee of the rigid run, from one source as ``truth.json``'s), as the reference point is
    observed; ``traj`` itself without one."""
    from .mass_change import mass_change_of
    if "mass_change" not in scenario.raw:
        return traj
    from ..dynamics.mass_change import propagate_with_change, reference_shift
    rigid_run = Simulation(scenario, body, traj, None, departures, {}, {})
    change = mass_change_of(scenario, body, rigid_run.perigee()["time_s"])
    out = reference_shift(propagate_with_change(body, ini, scenario.propagation["duration"],
                                                change, **kwargs), change)
    out.meta["frame"] = traj.meta["frame"]
    return out


def simulate(scenario: Scenario, out_dir: str | Path | None = None, *, body: MassModel | None = None,
             progress: bool = False, setup: Setup | None = None) -> Simulation:
    """Build the body, propagate the flyby and observe it; optionally write the files.

    Every input is checked first (:func:`prepare`): a bad shape file, a bound initial state, a
    window outside the run, a bad noise specification or a run too long for the memory
    available (:func:`~flybyinv.scenarios.memory.check_run_memory`) raises before any
    computation, and the files are written all-or-nothing (:func:`write_simulation`).

    Parameters
    ----------
    scenario : Scenario
        From :func:`~flybyinv.scenarios.load_scenario`.
    out_dir : path, optional
        If given, writes ``trajectory.ecsv``, ``observations.ecsv`` and ``truth.json`` there.
    body : MassModel, optional
        Use this body instead of building the scenario's (saves time when reusing one).
    progress : bool
        Progress bar during propagation.
    setup : Setup, optional
        The result of ``prepare(scenario)`` when the caller already has it (e.g. to print the
        body's summary before the run).
    """
    setup = prepare(scenario, warn=body is None) if setup is None else setup
    if out_dir is not None:
        check_output_folder(Path(out_dir))
    p = scenario.propagation
    check_run_memory(p["duration"], p["output_step"], write=out_dir is not None,
                     where=f"{scenario.source}: `propagation.duration` = {p['duration']:g} s "
                     f"at `propagation.output_step` = {p['output_step']:g} s")
    if body is None:
        body = build_scenario_body(scenario, setup.shape)
    integrator = RK4(p["dt"]) if p["integrator"] == "rk4" else DOP853(rtol=p["rtol"])
    t0 = time.perf_counter()
    gravity, gm = gravity_from_name(p["gravity"], p["degree"]), scenario.orbit["gm"]
    pert, ini = perturbations_of(scenario), initial_state(scenario, body)
    if scenario.orbit.get("start_offset", 0.0):  # earlier start: back with the full model
        ini, pert = shift_start(body, ini, pert, scenario.orbit["start_offset"], gravity=gravity,
                                gm=gm)
    traj = propagate(body, ini, p["duration"], gravity=gravity,
                     translation=p["translation"], integrator=integrator,
                     output_step=p["output_step"], gm=gm, perturbations=pert,
                     progress="propagating" if progress else False)
    traj.meta["frame"] = frame_of(scenario)
    departures = None
    if pert.epoch is not None:  # how much each term matters over this arc (mass moments)
        departures = force_model_departures(body, ini, pert, p["duration"],
                                            gravity=MassMomentGravity(min(p["degree"], 4)),
                                            gm=gm, output_step=p["output_step"])
    traj = _with_mass_change(scenario, body, ini, traj, departures, gravity=gravity,
                             translation=p["translation"], integrator=integrator,
                             output_step=p["output_step"], gm=gm, perturbations=pert)
    o = scenario.observation
    # the observation model (GM, force model, epoch, frame) comes from the trajectory's record
    meta = {"scenario": scenario.name, "scenario_digest": scenario.digest}
    obs = observe(traj, body.com_offset, cadence=o["cadence"], window=setup.window,
                  noise=setup.noise, rng=o["seed"], meta=meta)
    tracks = observe_tracking(scenario, traj, body.com_offset, meta)
    from .measured import observe_measurement_tracks
    measured = observe_measurement_tracks(scenario, traj, body.com_offset, meta,
                                          draw_noise=not setup.noise.is_none,
                                          shape=setup.shape)
    sim = Simulation(scenario, body, traj, obs, departures, tracks, measured)
    if out_dir is not None:
        write_simulation(sim, out_dir)
    sim.trajectory.meta.setdefault("simulate_wall_time_s", time.perf_counter() - t0)
    return sim


def observe_tracking(scenario: Scenario, trajectory: Trajectory, com_offset, meta: dict,
                     rng=None) -> dict | None:
    """The scenario's ``[tracking]`` plan observed along ``trajectory``: ``{track:
    Observations}`` (None without a plan). ``t = 0`` is the trajectory's TDB start
    (``meta["epoch_tdb"]``) unless the plan gives its own ``epoch``; the noise stream is seeded
    by ``observation.seed`` unless ``rng`` is given.

    Raises
    ------
    TrackingError
        A station below its mask over the whole arc, a pass shorter than the stencil
        (``min_pass_samples``), no sample left (:func:`flybyinv.observe.tracking.track_passes`).
    """
    if scenario.tracking is None:
        return None
    from ..observe.tracking import observe_plan
    from ..observe.tracking_config import tracking_plan_from_dict

    plan = tracking_plan_from_dict(scenario.tracking)
    epoch = trajectory.meta.get("epoch_tdb")
    if epoch is None and scenario.orbit.get("epoch") is not None:  # real date, no ephemeris
        from astropy.time import Time, TimeDelta
        epoch = (Time(scenario.orbit["epoch"], scale="tdb")
                 + TimeDelta(scenario.orbit.get("start_offset", 0.0), format="sec")).isot
    if plan.epoch is None and epoch is not None:
        plan = type(plan)(plan.tracks, epoch=epoch, meta=plan.meta)
    return observe_plan(trajectory, com_offset, plan,
                        rng=scenario.observation["seed"] if rng is None else rng, meta=meta)
