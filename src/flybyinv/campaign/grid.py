"""The grid of a campaign: explicit ``[[configuration]]`` tables and ``[[sweep]]`` expansions.

A sweep puts noise in one source at a time: ``factors`` (multiples of the baseline level) or
``levels`` (absolute levels per source), the other sources noise-free (``others = "none"``, the
paper's Figs. 11–12) or at baseline (``others = "baseline"``, the required-accuracy map's Monte
Carlo points). Generated names are ``"<sweep>:<source>x<factor>"`` or
``"<sweep>:<source>@<level>"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..errors import CampaignError
from ..observe.noise import OMEGA_LAWS
from ._fields import SOURCES, _Table

GRID_SECTIONS = {
    "configuration": {"name", "noise", "cadence", "window", "window_length", "kind",
                      "angular_velocity_law", "instruments"},
    "sweep": {"name", "sources", "factors", "levels", "others", "cadence", "window",
              "window_length", "instruments"},
}
INSTRUMENT_AXES = {
    "radar_delay_us": ("radar", "delay_us"), "radar_doppler_hz": ("radar", "doppler_hz"),
    "astrometry_arcsec": ("astrometry", "arcsec"),
    "astrometry_night_arcsec": ("astrometry", "night_arcsec"),
    "photometry_mag": ("photometry", "mag"), "photometry_night_mag": ("photometry", "night_mag"),
    "imaging_px": ("imaging", "px"),
}
"""Noise axes in instrument units (issue 17): ``axis -> (measurement-track kind,
:class:`~flybyinv.observe.noise.InstrumentNoise` field)``. A configuration's ``instruments``
table sets these levels on every ``[[tracking.measurement]]`` track of that kind (the others
keep the scenario's stated precision); the values' sigmas are the levels (the draw's noise and
the fits' weights, one record)."""


def _instrument_levels(f: _Table, key: str, lists: bool) -> dict:
    """``instruments``: ``{axis: level}`` (``lists``: ``{axis: [levels]}``), levels >= 0."""
    v = f.table.get(key, {})
    if not isinstance(v, dict) or not v:
        f.fail(key, f"must be a non-empty table of levels per instrument axis "
               f"({', '.join(INSTRUMENT_AXES)}), got {v!r}")
    out = {}
    for axis, level in v.items():
        if axis not in INSTRUMENT_AXES:
            f.fail(key, f"has unknown instrument axis {axis!r}; allowed: "
                   f"{list(INSTRUMENT_AXES)}")
        items = level if lists else [level]
        if not isinstance(items, list) or not items or any(
                isinstance(x, bool) or not isinstance(x, (int, float))
                or not (math.isfinite(x) and x >= 0) for x in items):
            f.fail(key, f"`{axis}` must be {'a non-empty list of numbers' if lists else 'a number'}"
                   f" >= 0 (in {axis.rsplit('_', 1)[1]}), got {level!r}")
        out[axis] = [float(x) for x in items] if lists else float(level)
    return out


@dataclass(frozen=True)
class Configuration:
    """One tracking plan: noise levels per source (``kind`` relative or absolute; attitude in
    rad), cadence (s) and window (``(t0, t1)`` s, or ``"perigee"`` with ``window_length``).
    ``sweep``, ``source``, ``factor`` say where a generated configuration came from.
    ``angular_velocity_law``: how the omega noise is made
    (:class:`~flybyinv.observe.NoiseModel`; a ``[[configuration]]`` key), recorded in
    :meth:`to_dict` only when it is not the default, so the definitions (and digests) of
    campaigns that do not use it are unchanged."""

    name: str
    noise: dict
    kind: str
    cadence: float
    window: tuple | str
    window_length: float | None
    sweep: str = ""
    source: str = ""
    factor: float | None = None
    angular_velocity_law: str = "per-component"
    instruments: dict | None = None
    """Instrument-unit noise levels (:data:`INSTRUMENT_AXES`), or None: the scenario's own."""

    def to_dict(self) -> dict:
        out = {"name": self.name, "noise": self.noise, "kind": self.kind,
               "cadence": self.cadence, "window": self.window,
               "window_length": self.window_length, "sweep": self.sweep, "source": self.source,
               "factor": self.factor}
        if self.angular_velocity_law != "per-component":
            out["angular_velocity_law"] = self.angular_velocity_law
        if self.instruments:
            out["instruments"] = dict(self.instruments)
        return out


def configurations(data, source, baseline, defaults) -> list:
    out = []
    tables = data.get("configuration", [])
    if not isinstance(tables, list):
        raise CampaignError(f"{source}: `configuration` must be an array of tables "
                            "([[configuration]])")
    for i, t in enumerate(tables):
        f = _Table(f"configuration[{i}]", t, source, GRID_SECTIONS["configuration"])
        name = f.string("name")
        if not name:
            f.fail("name", "is required")
        noise = f.table.get("noise", "baseline")
        if noise == "baseline":
            levels = dict(baseline)
        elif noise == "none":
            levels = {k: 0.0 for k in SOURCES}
        else:
            if not isinstance(noise, dict):
                f.fail("noise", f"must be \"baseline\", \"none\" or a table of levels, "
                       f"got {noise!r}")
            levels = f.levels("noise")
        conf = _conf(f, name, levels, defaults)
        law = f.string("angular_velocity_law", "per-component", choices=OMEGA_LAWS)
        if law == "from-attitude" and levels["angular_velocity"] > 0:
            f.fail("angular_velocity_law", "\"from-attitude\" derives omega from the noisy "
                   "attitude: give `noise.angular_velocity = 0` (its own level is not used)")
        inst = _instrument_levels(f, "instruments", False) if "instruments" in f.table else None
        out.append(replace(conf, angular_velocity_law=law, instruments=inst))
    sweeps = data.get("sweep", [])
    if not isinstance(sweeps, list):
        raise CampaignError(f"{source}: `sweep` must be an array of tables ([[sweep]])")
    for i, t in enumerate(sweeps):
        f = _Table(f"sweep[{i}]", t, source, GRID_SECTIONS["sweep"])
        name = f.string("name")
        if not name:
            f.fail("name", "is required")
        if "instruments" in f.table:  # one configuration per instrument level, the state
            inst = _instrument_levels(f, "instruments", True)  # observations at `others`
            others = f.string("others", "none", choices=("none", "baseline"))
            base = dict(baseline) if others == "baseline" else {k: 0.0 for k in SOURCES}
            for axis, lv in inst.items():
                for x in lv:
                    conf = _conf(f, f"{name}:{axis}@{x:g}", dict(base), defaults, sweep=name,
                                 source_=axis, factor=None)
                    out.append(replace(conf, instruments={axis: x}))
            continue
        sources = f.strings("sources", None, choices=SOURCES)
        if sources is None:
            f.fail("sources", f"is required (any of {list(SOURCES)})")
        others = f.string("others", "none", choices=("none", "baseline"))
        base = dict(baseline) if others == "baseline" else {k: 0.0 for k in SOURCES}
        if ("factors" in f.table) == ("levels" in f.table):
            f.fail("factors", "or `levels` (exactly one of them) is required")
        if "factors" in f.table:
            fac = f.table["factors"]
            if not isinstance(fac, list) or not fac or any(
                    isinstance(x, bool) or not isinstance(x, (int, float)) or not (
                        math.isfinite(x) and x > 0) for x in fac):
                f.fail("factors", f"must be a non-empty list of numbers > 0, got {fac!r}")
            for s in sources:
                for x in fac:
                    levels = dict(base)
                    levels[s] = baseline[s] * float(x)
                    out.append(_conf(f, f"{name}:{s}x{x:g}", levels, defaults, sweep=name,
                                     source_=s, factor=float(x)))
        else:
            lv = f.levels("levels")
            given = set(f.table["levels"])
            missing = [s for s in sources if s not in given]
            if missing:
                f.fail("levels", f"has no level for source {missing[0]!r}")
            for s in sources:
                levels = dict(base)
                levels[s] = lv[s]
                fac = lv[s] / baseline[s] if baseline[s] > 0 else None
                out.append(_conf(f, f"{name}:{s}@{lv[s]:g}", levels, defaults, sweep=name,
                                 source_=s, factor=fac))
    return out


def _conf(f: _Table, name, levels, defaults, *, sweep="", source_="", factor=None):
    window = f.window(defaults["window"])
    length = f.number("window_length", defaults["window_length"], positive=True)
    if window == "perigee" and length is None:
        f.fail("window_length", "is required when the window is \"perigee\"")
    kind = f.string("kind", defaults["kind"], choices=("relative", "absolute"))
    return Configuration(name=name, noise=levels, kind=kind,
                         cadence=f.number("cadence", defaults["cadence"], positive=True),
                         window=window, window_length=length, sweep=sweep, source=source_,
                         factor=factor)
