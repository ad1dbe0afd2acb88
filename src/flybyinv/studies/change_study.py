"""``flybyinv study change``: the detection map of a change in the mass distribution for the
ground plan (:mod:`.change`) and for ground + Ramses (:mod:`.change_ramses`), and the Monte Carlo
of the change test, written to ``change.json`` (issue 20)."""

from __future__ import annotations

import json
import time
from pathlib import Path

from .change import T_C_HOURS, T_C_HOURS_RAMSES, Case, detection_map, monte_carlo
from .change_ramses import ramses_map


def run_change_study(out, *, scenario="apophis-2029-goldstone", draws=200, seed=2029,
                     quick=False, progress=True) -> dict:
    """The map and the Monte Carlo, written to ``change.json`` (the report:
    :func:`flybyinv.report.change.write_change_report`)."""
    wall = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    case = Case(scenario)
    hours = (1.0, 4.0, 24.0) if quick else T_C_HOURS
    result = {"scenario": case.scenario.name, "map": detection_map(case, t_c_hours=hours,
                                                                   progress=progress)}
    result["ramses"] = ramses_map(case, t_c_hours=(-3.0, 0.0, 1.0, 4.0) if quick else
                                  T_C_HOURS_RAMSES, progress=progress)
    (out / "change.json").write_text(json.dumps(result, indent=1))  # the map, kept if MC fails
    result["monte_carlo"] = monte_carlo(case, draws_null=min(draws, 20) if quick else draws,
                                        draws_change=10 if quick else 50, seed=seed,
                                        progress=progress)
    result["wall_time_s"] = time.perf_counter() - wall
    (out / "change.json").write_text(json.dumps(result, indent=1))
    return result
