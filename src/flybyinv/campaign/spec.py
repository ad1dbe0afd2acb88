"""Campaign files (TOML): scenarios x estimators x a grid of tracking configurations x draws.

A campaign is the paper's Section 3.3 made general: for every scenario, every observation
configuration (noise per data source, each relative or absolute; cadence; window) and every
draw index, one noisy observation set is drawn and every estimator is run on it. Every field is
checked on load; an error names it as ``section.key`` (``estimator[2].options`` for the third
``[[estimator]]`` table). ``builtin/*.toml`` are complete, commented examples.

Seeds (docs/design.md §11): draw ``(scenario s, configuration c, index d)`` uses
``SeedSequence(seed, spawn_key=(s, c, d))``; its first child draws the noise, child ``1 + k``
feeds estimator ``k``. No seed depends on execution order or worker count.
"""

from __future__ import annotations

import fnmatch
import hashlib
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .._toml_fields import check_sections, load_toml
from ..errors import CampaignError, EstimationError, ScenarioError
from ._fields import _Table
from .grid import GRID_SECTIONS, configurations

BUILTIN_DIR = Path(__file__).parent / "builtin"
FAMILIES = ("inertia", "com_offset")

_SECTIONS = {
    "campaign": {"name", "description", "seed", "draws", "scenarios"},
    "scenario": {"overrides"},
    "observation": {"cadence", "window", "window_length", "kind", "baseline"},
    "estimator": {"name", "family", "method", "options", "configurations"},
    **GRID_SECTIONS,
    "crb": {"moments3", "enabled"},
    "accuracy": {"ratios", "offset", "scan_min", "scan_max", "points_per_decade"},
}
PAPER_BASELINE = {"position": 1e-7, "velocity": 1e-7, "attitude": 1e-4, "angular_velocity": 1e-7}


@dataclass(frozen=True)
class Estimator:
    """One estimator of a campaign: ``family`` ("inertia" | "com_offset"), registry ``method``,
    its ``options`` (plain TOML values) and the configuration name patterns it runs on."""

    name: str
    family: str
    method: str
    options: dict
    configurations: tuple = ("*",)

    def runs_on(self, configuration: str) -> bool:
        return any(fnmatch.fnmatchcase(configuration, p) for p in self.configurations)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign (plain values; run it with :func:`flybyinv.campaign.run_campaign`).

    Attributes
    ----------
    name, description : str
    seed : int
        Campaign seed (root of every draw's ``SeedSequence``).
    draws : int
        Draws per (scenario, configuration).
    scenarios : tuple of str
        Built-in scenario names or resolved paths of scenario TOML files.
    overrides : dict
        Scenario fields replaced in every scenario (``Scenario.replace`` sections).
    estimators : tuple of Estimator
    configurations : tuple of Configuration
    baseline : dict
        Baseline noise levels per source (the paper's Section 3.3 values by default).
    crb_moments3 : bool
        Whether the Cramér–Rao bound counts the third-degree moments as unknowns.
    crb_enabled : bool
        ``[crb] enabled`` (default true): false skips the Cramér–Rao bounds and the scan (a
        study of one estimator's bias, where the bound is not the question; ~30 s saved per
        window); the report leaves those columns blank.
    accuracy : dict
        Targets of the required-accuracy map (``ratios`` relative, ``offset`` m per axis) and
        the scan range of noise factors relative to the baseline.
    """

    name: str
    description: str
    seed: int
    draws: int
    scenarios: tuple
    overrides: dict
    estimators: tuple
    configurations: tuple
    baseline: dict
    crb_moments3: bool = False
    crb_enabled: bool = True
    accuracy: dict = field(default_factory=dict)
    source: str = "<dict>"

    def to_dict(self) -> dict:
        out = self._to_dict()
        if not self.crb_enabled:  # recorded only when set: other campaigns' digests unchanged
            out["crb_enabled"] = False
        return out

    def _to_dict(self) -> dict:
        return {"name": self.name, "description": self.description, "seed": self.seed,
                "draws": self.draws, "scenarios": list(self.scenarios),
                "overrides": self.overrides,
                "estimators": [{"name": e.name, "family": e.family, "method": e.method,
                                "options": e.options, "configurations": list(e.configurations)}
                               for e in self.estimators],
                "configurations": [c.to_dict() for c in self.configurations],
                "baseline": self.baseline, "crb_moments3": self.crb_moments3,
                "accuracy": self.accuracy}

    @property
    def digest(self) -> str:
        """SHA-256 (first 16 hex) of the validated definition: a store belongs to one digest."""
        blob = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]

    def estimators_for(self, configuration: str) -> tuple:
        return tuple(e for e in self.estimators if e.runs_on(configuration))

    def tasks(self):
        """Every draw ``(scenario index, configuration index, draw index)``, in a fixed order."""
        for s in range(len(self.scenarios)):
            for c, conf in enumerate(self.configurations):
                if self.estimators_for(conf.name):
                    for d in range(self.draws):
                        yield s, c, d

    def replace(self, **changes) -> Campaign:
        """A copy with top-level fields replaced (e.g. ``draws=10``)."""
        from dataclasses import replace
        return replace(self, **changes)


def _check_estimator(e: _Table, index: int) -> Estimator:
    from ..invert import COM_METHODS, INERTIA_METHODS

    family = e.string("family", "inertia", choices=FAMILIES)
    registry = INERTIA_METHODS if family == "inertia" else COM_METHODS
    method = e.string("method", None)
    if method is None:
        e.fail("method", "is required")
    from ..invert.registry import MEASURED_METHODS
    if method in MEASURED_METHODS:   # an estimator of instrument measurements (issue 17)
        spec = MEASURED_METHODS[method]
        if spec.family != family:
            e.fail("method", f"{method!r} is a {spec.family} estimator, not {family}")
        options = e.table.get("options", {})
        if not isinstance(options, dict):
            e.fail("options", f"must be a table, got {options!r}")
        bad = sorted(set(options) - set(spec.option_names()))
        if bad:
            e.fail("options", f"has unknown option {bad[0]!r} for {family} method {method!r}; "
                   f"allowed: {', '.join(spec.option_names())}")
        try:   # parsed into the estimator's options object: its checks, once, on load
            spec.options.from_mapping({k: v for k, v in options.items()
                                       if k not in spec.draw_options})
        except (EstimationError, ValueError, TypeError) as exc:
            e.fail("options", f"is invalid for {family} method {method!r}: {exc}")
        name = e.string("name", method)
        return Estimator(name=name, family=family, method=method, options=dict(options),
                         configurations=e.strings("configurations", ("*",)))
    if method not in registry:
        e.fail("method", f"must be a registered {family} estimator, one of {sorted(registry)}; "
               f"got {method!r}")
    options = e.table.get("options", {})
    if not isinstance(options, dict):
        e.fail("options", f"must be a table, got {options!r}")
    cls = registry[method].options
    bad = sorted(set(options) - set(cls.names()))
    if bad:
        e.fail("options", f"has unknown option {bad[0]!r} for {family} method {method!r}; "
               f"allowed: {', '.join(cls.names())}")
    try:   # parsed into the estimator's options object: its checks, once, on load
        cls.from_mapping(options)
    except (EstimationError, ValueError, TypeError) as exc:
        e.fail("options", f"is invalid for {family} method {method!r}: {exc}")
    name = e.string("name", method if family == "inertia" else f"{method}-offset")
    confs = e.strings("configurations", ("*",))
    return Estimator(name=name, family=family, method=method, options=dict(options),
                     configurations=confs)


def _scenario_names(c: _Table, source, base_dir):
    from ..scenarios import list_scenarios

    names = c.strings("scenarios", None)
    if names is None:
        c.fail("scenarios", "is required (built-in scenario names or scenario TOML paths)")
    out = []
    for n in names:
        p = Path(n).expanduser()
        if p.suffix == ".toml":
            if base_dir is not None and not p.is_absolute():
                p = base_dir / p
            if not p.is_file():
                c.fail("scenarios", f"names a scenario file that does not exist: {str(p)!r}")
            out.append(str(p.resolve()))
        elif n in list_scenarios():
            out.append(n)
        else:
            c.fail("scenarios", f"has unknown scenario {n!r}; built-in: "
                   f"{', '.join(list_scenarios())} (or give a .toml path)")
    return tuple(out)


def parse_campaign(data: dict, *, source: str = "<dict>", base_dir: Path | None = None
                   ) -> Campaign:
    """Validate a campaign mapping (as read from TOML) into a :class:`Campaign`."""
    check_sections(data, tuple(_SECTIONS), source, "campaign", CampaignError)
    c = _Table("campaign", data.get("campaign", {}), source, _SECTIONS["campaign"])
    name = c.string("name") or (Path(source).stem if source != "<dict>" else "campaign")
    seed = c.integer("seed", 0, lo=0)
    draws = c.integer("draws", None, lo=1)
    if draws is None:
        c.fail("draws", "is required (draws per configuration, >= 1)")
    scenarios = _scenario_names(c, source, base_dir)

    sc = _Table("scenario", data.get("scenario", {}), source, _SECTIONS["scenario"])
    overrides = sc.table.get("overrides", {})
    if not isinstance(overrides, dict) or not all(isinstance(v, dict)
                                                  for v in overrides.values()):
        sc.fail("overrides", "must be a table of scenario sections (e.g. body = {n_points = "
                "8000})")
    _check_overrides(scenarios, overrides, source)

    ob = _Table("observation", data.get("observation", {}), source, _SECTIONS["observation"])
    baseline = ob.levels("baseline", dict(PAPER_BASELINE), require_all=True)
    defaults = {"cadence": ob.number("cadence", 5.0, positive=True),
                "window": ob.window((0.0, 4.0e4)),
                "window_length": ob.number("window_length", None, positive=True),
                "kind": ob.string("kind", "relative", choices=("relative", "absolute"))}
    if defaults["window"] == "perigee" and defaults["window_length"] is None:
        ob.fail("window_length", "is required when `observation.window` = \"perigee\"")

    est_tables = data.get("estimator", [])
    if not isinstance(est_tables, list) or not est_tables:
        raise CampaignError(f"{source}: `estimator` must be a non-empty array of tables "
                            "([[estimator]] with family, method, options)")
    estimators = tuple(_check_estimator(_Table(f"estimator[{i}]", t, source,
                                               _SECTIONS["estimator"]), i)
                       for i, t in enumerate(est_tables))
    seen = set()
    for i, e in enumerate(estimators):
        if e.name in seen:
            raise CampaignError(f"{source}: `estimator[{i}].name` {e.name!r} is used twice; "
                                "give each estimator a unique name")
        seen.add(e.name)

    confs = configurations(data, source, baseline, defaults)
    if not confs:
        raise CampaignError(f"{source}: the grid is empty: give at least one [[configuration]] "
                            "or [[sweep]]")
    names = [x.name for x in confs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CampaignError(f"{source}: configuration name {dup[0]!r} appears twice")
    for i, e in enumerate(estimators):
        if not any(e.runs_on(n) for n in names):
            raise CampaignError(f"{source}: `estimator[{i}].configurations` "
                                f"{list(e.configurations)} matches no configuration")

    crb = _Table("crb", data.get("crb", {}), source, _SECTIONS["crb"])
    m3 = crb.table.get("moments3", False)
    if not isinstance(m3, bool):
        crb.fail("moments3", f"must be true or false, got {m3!r}")
    crb_on = crb.table.get("enabled", True)
    if not isinstance(crb_on, bool):
        crb.fail("enabled", f"must be true or false, got {crb_on!r}")
    acc = _Table("accuracy", data.get("accuracy", {}), source, _SECTIONS["accuracy"])
    accuracy = {"ratios": acc.number("ratios", 1e-6, positive=True),
                "offset": acc.number("offset", 1.0, positive=True),
                "scan_min": acc.number("scan_min", 1e-4, positive=True),
                "scan_max": acc.number("scan_max", 1e3, positive=True),
                "points_per_decade": acc.integer("points_per_decade", 4, lo=1)}
    if accuracy["scan_min"] >= accuracy["scan_max"]:
        acc.fail("scan_min", f"({accuracy['scan_min']}) must be below `accuracy.scan_max` "
                 f"({accuracy['scan_max']})")
    return Campaign(name=name, description=c.string("description", "") or "", seed=seed,
                    draws=draws, scenarios=scenarios, overrides=overrides,
                    estimators=estimators, configurations=tuple(confs), baseline=baseline,
                    crb_moments3=m3, crb_enabled=crb_on, accuracy=accuracy, source=source)


def apply_overrides(scenario, overrides: dict):
    """``scenario`` with the campaign's overrides; its own observation window and noise are
    reset (a campaign observes the noise-free truth itself)."""
    o = {k: dict(v) for k, v in overrides.items()}
    dur = o.get("propagation", {}).get("duration", scenario.propagation["duration"])
    step = o.get("propagation", {}).get("output_step", scenario.propagation["output_step"])
    o.setdefault("observation", {}).update(window=[0.0, dur], noise="none", cadence=step)
    return scenario.replace(**o)


def _check_overrides(scenarios, overrides, source):
    from ..scenarios import load_scenario

    for name in scenarios:
        try:
            apply_overrides(load_scenario(name), overrides)
        except ScenarioError as exc:
            raise CampaignError(f"{source}: `scenario.overrides` do not fit scenario "
                                f"{Path(name).stem!r}: {exc}") from None


def load_campaign(path_or_name: str | Path) -> Campaign:
    """Load a campaign from a TOML file, or a built-in one by name (:func:`list_campaigns`)."""
    data, p = load_toml(path_or_name, BUILTIN_DIR, "campaign", CampaignError)
    return parse_campaign(data, source=str(p), base_dir=p.parent)


def list_campaigns() -> list[str]:
    """Names of the built-in campaigns."""
    return sorted(f.stem for f in BUILTIN_DIR.glob("*.toml"))


def describe_campaign(name: str) -> str:
    """The ``campaign.description`` of a built-in campaign (for ``flybyinv campaigns``)."""
    with open(BUILTIN_DIR / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh).get("campaign", {}).get("description", "")
