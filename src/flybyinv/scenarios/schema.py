"""Scenario files (TOML): what body, which flyby, how it is propagated and observed.

Every field is checked on load; an error names it as ``section.key`` with the allowed values.
See ``builtin/*.toml`` for complete, commented examples.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

from .._toml_fields import TomlFields, check_sections, load_toml
from ..errors import NoiseSpecError, ScenarioError
from ..observe.noise_spec import noise_from_spec
from .conventions import attitude_conventions, element_fields, inertia_fields
from .window import window_field

BUILTIN_DIR = Path(__file__).parent / "builtin"
"""Folder of the built-in scenario files."""

SHAPES = ("ellipsoid", "apophis-like", "file", "inertia")
DENSITIES = ("uniform", "radial", "bilobed", "rubble-pile")
GRAVITIES = ("mass-moments", "direct-sum")
INTEGRATORS = ("rk4", "dop853")
TRANSLATIONS = ("coupled", "kepler")
NOISES = ("none", "paper-baseline")
"""Named noise levels; ``observation.noise`` also takes ``"paper-baseline*10"``, levels such as
``"position=50m,attitude=1e-4"`` or a table (syntax: :data:`flybyinv.observe.noise.NOISE_SPEC_HELP`)."""
FRAMES = ("paper", "EME2000")
STATE_UNITS = {"m": 1.0, "km": 1e3}
PERTURBATIONS = ("earth_j2", "moon", "sun")

_SECTIONS = {
    "scenario": {"name", "description"},
    "body": {"shape", "semi_axes", "file", "units", "reference", "scale_to", "density",
             "density_params", "total_mass", "n_points", "spacing",
             "principal_moments", "inertia", "com_offset"},
    "orbit": {"distance", "speed", "perigee", "r_c", "v_c", "gm", "epoch", "frame", "units",
              "start_offset", "e", "time_to_perigee", "inclination_deg", "raan_deg",
              "arg_perigee_deg"},
    "attitude": {"q0", "spin_rate", "spin_axis", "spin", "phi0", "psi0", "euler_sequence",
                 "euler_angles_deg", "spin_period"},
    "propagation": {"duration", "integrator", "dt", "rtol", "output_step", "gravity", "degree",
                    "translation", "perturbations"},
    "observation": {"cadence", "window", "noise", "seed"},
}
_TABLE_SECTIONS = ("tracking", "mass_change")
"""Sections checked by their own parser (``[tracking]``: :mod:`flybyinv.observe.tracking_config`;
``[mass_change]``: :func:`flybyinv.studies.change.mass_change_of`, kept in ``raw``)."""


class _Fields(TomlFields):
    """Typed access to one scenario table, raising ScenarioError that names ``section.key``."""

    def __init__(self, section: str, table: dict, source: str):
        super().__init__(section, table, source, _SECTIONS[section], ScenarioError)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: plain values only (build objects with :mod:`.simulate`)."""

    name: str
    description: str
    body: dict
    orbit: dict
    attitude: dict
    propagation: dict
    observation: dict
    source: str = "<dict>"
    raw: dict = field(default_factory=dict, repr=False)
    tracking: dict | None = None
    """The ``[tracking]`` table (a validated tracking plan's plain data), or None."""

    @property
    def digest(self) -> str:
        """SHA-256 (first 16 hex) of the validated content: identifies the scenario in results."""
        parts = [self.body, self.orbit, self.attitude, self.propagation, self.observation]
        if self.tracking is not None:  # scenarios without tracking keep their digests
            parts.append(self.tracking)
        if "mass_change" in self.raw:  # likewise scenarios without a mass change
            parts.append(self.raw["mass_change"])
        blob = json.dumps(parts, sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def to_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "body": self.body,
                "orbit": self.orbit, "attitude": self.attitude, "propagation": self.propagation,
                "observation": self.observation, "source": self.source, "digest": self.digest,
                "raw": self.raw, **({"tracking": self.tracking} if self.tracking else {})}

    def replace(self, **sections) -> Scenario:
        """A copy with some fields of some sections replaced, re-validated, e.g.
        ``s.replace(body={"file": "shape.obj", "shape": "file"})``."""
        raw = {k: dict(v) for k, v in self.raw.items()}
        for sec, updates in sections.items():
            raw.setdefault(sec, {}).update(updates)
        return parse_scenario(raw, source=self.source, base_dir=None)


def parse_scenario(data: dict, *, source: str = "<dict>", base_dir: Path | None = None
                   ) -> Scenario:
    """Validate a scenario mapping (as read from TOML) into a :class:`Scenario`."""
    check_sections(data, (*_SECTIONS, *_TABLE_SECTIONS), source, "scenario", ScenarioError)
    for sec in _SECTIONS:
        if not isinstance(data.get(sec, {}), dict):
            raise ScenarioError(f"{source}: [{sec}] must be a table")
    s = _Fields("scenario", data.get("scenario", {}), source)
    b = _Fields("body", data.get("body", {}), source)
    o = _Fields("orbit", data.get("orbit", {}), source)
    a = _Fields("attitude", data.get("attitude", {}), source)
    p = _Fields("propagation", data.get("propagation", {}), source)
    ob = _Fields("observation", data.get("observation", {}), source)

    name = s.string("name") or (Path(source).stem if source != "<dict>" else "scenario")
    body = {"shape": b.choice("shape", SHAPES, "apophis-like"),
            "density": b.choice("density", DENSITIES, "uniform"),
            "total_mass": b.number("total_mass", 4.6e10, positive=True),
            "n_points": b.integer("n_points", None, lo=1000, hi=10_000_000),
            "spacing": b.number("spacing", None, positive=True),
            "scale_to": b.number("scale_to", None, positive=True),
            "reference": b.string("reference", "vertex-mean"),
            "units": b.string("units", "m")}
    if body["n_points"] is not None and body["spacing"] is not None:
        b.fail("spacing", "cannot be given together with `body.n_points`")
    if body["n_points"] is None and body["spacing"] is None:
        body["n_points"] = 20_000
    dp = data.get("body", {}).get("density_params", {})
    if not isinstance(dp, dict):
        b.fail("density_params", f"must be a table, got {dp!r}")
    body["density_params"] = dict(dp)
    if body["shape"] == "ellipsoid":
        body["semi_axes"] = b.vector("semi_axes", 3, (120.0, 250.0, 170.0))
        if min(body["semi_axes"]) <= 0:
            b.fail("semi_axes", f"must all be > 0, got {list(body['semi_axes'])}")
    if body["shape"] == "inertia":
        inertia_fields(b, body)
    elif any(k in b.table for k in ("principal_moments", "inertia", "com_offset")):
        key = min(k for k in ("principal_moments", "inertia", "com_offset") if k in b.table)
        b.fail(key, "is only for `body.shape` = 'inertia'")
    if body["shape"] == "file":
        path = b.string("file")
        if not path:
            b.fail("file", "is required when `body.shape` = 'file'")
        p_ = Path(path).expanduser()
        if base_dir is not None and not p_.is_absolute():
            p_ = base_dir / p_
        body["file"] = str(p_)

    orbit = {"gm": o.number("gm", 3.986004418e14, positive=True)}
    real = _real_date_orbit(o)
    if real["epoch"] is not None:  # only real-date scenarios carry these (paper digests unchanged)
        orbit.update(real)
    if "r_c" in o.table or "v_c" in o.table:
        orbit["r_c"] = o.vector("r_c", 3, nonzero=True)
        orbit["v_c"] = o.vector("v_c", 3)
        if orbit["r_c"] is None or orbit["v_c"] is None:
            o.fail("v_c" if orbit["v_c"] is None else "r_c",
                   "is required when the initial state is given as vectors")
        for key in ("e", "time_to_perigee", "inclination_deg", "raan_deg", "arg_perigee_deg"):
            if key in o.table:
                o.fail(key, "cannot be given with an initial state as vectors (`orbit.r_c`)")
        scale = STATE_UNITS[real["units"]]  # stored in m and m/s
        orbit["r_c"] = tuple(scale * x for x in orbit["r_c"])
        orbit["v_c"] = tuple(scale * x for x in orbit["v_c"])
    elif "e" in o.table:
        element_fields(o, orbit)
    elif real["frame"] == "EME2000":
        o.fail("r_c", "and `orbit.v_c` are required when `orbit.frame` = 'EME2000'")
    else:
        for key in ("time_to_perigee", "frame", "inclination_deg", "raan_deg", "arg_perigee_deg"):
            if key in o.table:
                o.fail(key, "is only for an orbit given by elements (`orbit.e` and "
                       "`orbit.perigee`)")
        orbit["distance"] = o.number("distance", 5.2504e8, positive=True)
        orbit["speed"] = o.number("speed", 5029.0, positive=True)
        orbit["perigee"] = o.number("perigee", 3.8e7, positive=True)
        if orbit["perigee"] >= orbit["distance"]:
            o.fail("perigee", f"({orbit['perigee']} m) must be below `orbit.distance` "
                   f"({orbit['distance']} m)")

    attitude = {"q0": a.vector("q0", 4, (1.0, 0.0, 0.0, 0.0), nonzero=True),
                "spin_rate": a.number("spin_rate", 5.82e-5, nonneg=True),
                "spin_axis": a.vector("spin_axis", 3, (0.2, 0.1, 1.0), nonzero=True)}
    if "spin" in a.table:  # a published tumbling state (dynamics.spin.PUBLISHED_SPINS)
        from ..dynamics.spin import PUBLISHED_SPINS
        for key in ("euler_sequence", "euler_angles_deg", "spin_period", "q0", "spin_rate",
                    "spin_axis"):
            if key in a.table:
                a.fail(key, "cannot be given with a published spin state (`attitude.spin`)")
        attitude.update(spin=a.choice("spin", tuple(PUBLISHED_SPINS)),
                        phi0=a.number("phi0", 0.0), psi0=a.number("psi0", 0.0))
    else:
        attitude_conventions(a, attitude)

    integ = p.choice("integrator", INTEGRATORS, "rk4")
    prop = {"duration": p.number("duration", 1.0e5, positive=True), "integrator": integ,
            "dt": p.number("dt", 5.0, positive=True), "rtol": p.number("rtol", 1e-13,
                                                                         positive=True),
            "gravity": p.choice("gravity", GRAVITIES, "mass-moments"),
            "degree": p.integer("degree", 4, lo=0, hi=4),
            "translation": p.choice("translation", TRANSLATIONS, "coupled")}
    if p.table.get("perturbations"):
        prop["perturbations"] = _perturbation_names(p, real)
    prop["output_step"] = p.number("output_step", prop["dt"] if integ == "rk4" else 5.0,
                                   positive=True)
    if integ == "rk4":
        ratio = prop["output_step"] / prop["dt"]
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            p.fail("output_step", f"({prop['output_step']} s) must be a whole multiple of "
                   f"`propagation.dt` ({prop['dt']} s)")
    if not 2.3e-16 <= prop["rtol"] < 1:
        p.fail("rtol", f"must be in [2.3e-16, 1), got {prop['rtol']}")

    obs = {"cadence": ob.number("cadence", prop["output_step"], positive=True),
           "window": window_field(ob, prop["duration"]),
           "seed": ob.integer("seed", 0, lo=0)}
    noise = data.get("observation", {}).get("noise", "none")
    if not isinstance(noise, (str, dict)):
        ob.fail("noise", f"must be a string or a table of levels, got {noise!r}")
    try:
        noise_from_spec(noise, where="noise")
    except NoiseSpecError as exc:
        ob.fail("noise", str(exc).removeprefix("noise: "))
    obs["noise"] = noise if isinstance(noise, str) else dict(noise)
    ratio = obs["cadence"] / prop["output_step"]
    if abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0) or round(ratio) < 1:
        ob.fail("cadence", f"({obs['cadence']} s) must be a whole multiple of "
                f"`propagation.output_step` ({prop['output_step']} s)")
    tracking = _tracking(data.get("tracking"), orbit, prop, source)
    return Scenario(name=name, description=s.string("description", "") or "", body=body,
                    orbit=orbit, attitude=attitude, propagation=prop, observation=obs,
                    source=source, raw={k: dict(v) for k, v in data.items()}, tracking=tracking)


def _tracking(table, orbit: dict, prop: dict, source: str) -> dict | None:
    """``[tracking]``: checked by :func:`~flybyinv.observe.tracking_config.tracking_plan_from_dict`
    (errors name ``tracking.track[i].key``); stations need a real-date (EME2000) orbit, and each
    track's cadence must be a whole multiple of ``propagation.output_step``."""
    if table is None:
        return None
    from ..errors import TrackingError
    from ..observe.tracking_config import tracking_plan_from_dict

    try:
        plan = tracking_plan_from_dict(table)
    except TrackingError as exc:
        raise TrackingError(f"{source}: {exc}") from None
    check_track_file_names([t.name for t in plan.tracks], source)
    for i, track in enumerate(plan.tracks):
        if track.stations and orbit.get("frame") != "EME2000":
            raise TrackingError(f"{source}: `tracking.track[{i}].stations` need `orbit.frame` = "
                                "'EME2000' and `orbit.epoch` (station visibility is computed "
                                "in the ICRF axes of a real date)")
        ratio = track.cadence / prop["output_step"]
        if abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0) or round(ratio) < 1:
            raise TrackingError(f"{source}: `tracking.track[{i}].cadence` ({track.cadence} s) "
                                "must be a whole multiple of `propagation.output_step` "
                                f"({prop['output_step']} s)")
    from ..observe.tracking_config import measurement_tracks_from_dict

    for i, track in enumerate(measurement_tracks_from_dict(table)):
        if orbit.get("frame") != "EME2000" or orbit.get("epoch") is None:
            raise TrackingError(f"{source}: `tracking.measurement[{i}]` needs `orbit.frame` = "
                                "'EME2000' and `orbit.epoch` (instruments measure at UTC "
                                "instants from stations on the rotating Earth)")
        ratio = track.cadence / prop["output_step"]
        if abs(ratio - round(ratio)) > 1e-9 * max(ratio, 1.0) or round(ratio) < 1:
            raise TrackingError(f"{source}: `tracking.measurement[{i}].cadence` "
                                f"({track.cadence} s) must be a whole multiple of "
                                f"`propagation.output_step` ({prop['output_step']} s)")
    return json.loads(json.dumps(table))  # plain, JSON-able copy


def track_file_name(name: str) -> str:
    """File name of a track's observations: ``observations_<name>.ecsv``, with every character
    other than letters, digits, ``-`` and ``_`` replaced by ``_``."""
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
    return f"observations_{safe}.ecsv"


def check_track_file_names(names, source: str) -> None:
    """TrackingError naming both tracks when two names give one file name (compared without
    case: the file systems of macOS and Windows do not tell ``Radar`` from ``radar``), since
    one track's file would overwrite the other's."""
    from ..errors import TrackingError

    seen: dict = {}
    for i, name in enumerate(names):
        key = track_file_name(name).casefold()
        if key in seen:
            j, other = seen[key]
            raise TrackingError(f"{source}: `tracking.track[{j}].name` {other!r} and "
                                f"`tracking.track[{i}].name` {name!r} would both be written to "
                                f"{track_file_name(name)}: rename one of them")
        seen[key] = (i, name)


def _real_date_orbit(o: _Fields) -> dict:
    """``orbit.epoch`` (ISO, TDB), ``orbit.frame``, ``orbit.units`` of r_c (and r_c per second
    for v_c), ``orbit.start_offset`` (s, <= 0: start that much earlier by propagating back)."""
    if "e" in o.table:  # an orbit by elements names its own frame (ORBIT_FRAMES)
        frame = "EME2000" if o.table.get("frame") == "eme2000" else "paper"
    else:
        frame = o.choice("frame", FRAMES, "paper")
    out = {"frame": frame, "epoch": o.string("epoch"),
           "units": o.choice("units", tuple(STATE_UNITS), "m"),
           "start_offset": o.number("start_offset", 0.0)}
    if out["epoch"] is not None:
        from astropy.time import Time
        try:
            out["epoch"] = Time(out["epoch"], scale="tdb").isot
        except ValueError:
            o.fail("epoch", f"must be an ISO time in TDB such as '2029-04-13T13:30:00', got "
                   f"{out['epoch']!r}")
    if out["frame"] == "EME2000" and out["epoch"] is None and "e" not in o.table:
        o.fail("epoch", "is required when `orbit.frame` = 'EME2000'")
    if out["start_offset"] > 0:
        o.fail("start_offset", f"must be <= 0 (s before the epoch), got {out['start_offset']}")
    if out["start_offset"] < 0 and out["epoch"] is None:
        o.fail("start_offset", "needs `orbit.epoch`")
    return out


def _perturbation_names(p: _Fields, orbit: dict) -> list:
    """``propagation.perturbations``: a list of term names; Moon/Sun need an epoch inside the
    ephemeris."""
    names = p.table.get("perturbations", [])
    if not isinstance(names, list) or any(n not in PERTURBATIONS for n in names):
        p.fail("perturbations", f"must be a list of terms from {list(PERTURBATIONS)}, got "
               f"{names!r}")
    if len(set(names)) != len(names):
        p.fail("perturbations", f"lists a term twice: {names!r}")
    if {"moon", "sun"} & set(names):
        if orbit["epoch"] is None:
            p.fail("perturbations", "with 'moon' or 'sun' needs `orbit.epoch`")
        from astropy.time import Time

        from ..dynamics.ephemeris import DE421
        lo, hi = DE421.coverage
        jd = Time(orbit["epoch"], scale="tdb").jd + orbit["start_offset"] / 86400.0
        if not lo <= jd <= hi:
            raise ScenarioError(f"{p.source}: `orbit.epoch` {orbit['epoch']} is outside the "
                                f"{DE421.name} ephemeris (JD {lo} to {hi} TDB) needed by the "
                                "moon/sun perturbations")
    return [n for n in PERTURBATIONS if n in names]


def load_scenario(path_or_name: str | Path) -> Scenario:
    """Load a scenario from a TOML file, or a built-in one by name (see :func:`list_scenarios`)."""
    data, p = load_toml(path_or_name, BUILTIN_DIR, "scenario", ScenarioError)
    return parse_scenario(data, source=str(p), base_dir=p.parent)


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios."""
    return sorted(f.stem for f in BUILTIN_DIR.glob("*.toml"))
