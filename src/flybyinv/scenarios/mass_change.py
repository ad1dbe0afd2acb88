"""A scenario's ``[mass_change]`` (issue 20): the change in the mass distribution that
:func:`~flybyinv.scenarios.simulate` flies at ``t_c`` (docs/change.md)."""

from __future__ import annotations

from dataclasses import replace

from ..dynamics.mass_change import MassChange
from ..errors import ScenarioError
from .schema import Scenario


def mass_change_of(scenario, body, t_perigee) -> MassChange | None:
    """The scenario's ``[mass_change]`` (kind "slide": ``t_c_after_perigee_s``, ``mass_kg``,
    ``start_m``, ``displacement_m``) as a :class:`MassChange` on ``body``; None without one."""
    tab = scenario.raw.get("mass_change")
    if tab is None:
        return None
    where = f"{scenario.source}: mass_change"
    allowed = {"kind", "t_c_after_perigee_s", "mass_kg", "start_m", "displacement_m"}
    extra = set(tab) - allowed
    if extra:
        raise ScenarioError(f"{where}.{min(extra)} is not a field (allowed: "
                            f"{', '.join(sorted(allowed))})")
    if tab.get("kind") != "slide":
        raise ScenarioError(f"{where}.kind must be 'slide', got {tab.get('kind')!r}")
    try:
        return MassChange.slide(body, t_perigee + float(tab["t_c_after_perigee_s"]),
                                float(tab["mass_kg"]), tab["start_m"], tab["displacement_m"])
    except KeyError as exc:
        raise ScenarioError(f"{where}.{exc.args[0]} is required") from None
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{where}: {exc}") from None


def rigid(scenario: Scenario) -> Scenario:
    """The scenario without its ``[mass_change]`` (the rigid body it starts as)."""
    if "mass_change" not in scenario.raw:
        return scenario
    return replace(scenario, raw={k: v for k, v in scenario.raw.items() if k != "mass_change"})
