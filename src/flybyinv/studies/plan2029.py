"""The 2029 observing plan in instrument units (issue 17, item 8): what each combination of
instruments gives for the offset, the inertia ratios and the degree-3 moments, and how precise
each instrument must be to reach a target.

From the Cramér–Rao bound (:func:`~flybyinv.invert.crb.cramer_rao_bound`) of the built-in
``apophis-2029-plan`` (Goldstone DSS-14 monostatic and DSS-14 -> Green Bank delays and Dopplers,
astrometry from eight MPC sites, ground photometry at night, a Ramses-like companion's landmark
images: the scenario's description) on its noise-free measurements. All unknowns are estimated
together — the attitude at the first sample, the angular velocity, the five ratios, the seven
observable degree-3 moments, the centre-of-mass orbit and the offset — so a combination that
cannot separate them says so (an infinite sigma). The information of each instrument is computed
once (``F_i``, whitened by its stated sigmas) and combined: ``F = sum_i F_i / s_i^2`` when
instrument ``i``'s noise is ``s_i`` times its baseline, the bound ``F^-1`` (Gaussian noise, the
linearised model: the bound a calibrated fit reaches, as the batch and joint fits do in their
50-draw tests).

The ratios are given twice: with the octupole fitted (an unknown interior) and with it known
(the degree-2 fit; the rows and columns of the moments dropped from ``F``).

The required-accuracy map: with every instrument at its baseline but one, the level of that one
(in its unit: µs, Hz, arcsec, mag, px) at which the full plan reaches a target — the largest
sigma of the offset's components ``target_offset_m``, of the ratios ``target_ratio``, of the
ten ``T3/Ixx`` ``target_moments3_m`` — found by bisection in ``log(s_i)`` over 1e-4..1e4;
``"any"`` when the target holds even at 1e4 times the baseline (that instrument is not needed
for it), ``"unreachable"`` when it fails at 1e-4 times.
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..invert.common import moments3 as M3
from ..invert.crb import COM_NAMES, _inverse, cramer_rao_bound

PLAN_SCENARIO = "apophis-2029-plan"

INSTRUMENTS = (
    ("radar delay", "radar_delay", "µs", 1e6),
    ("radar Doppler", "radar_doppler", "Hz", 1.0),
    ("astrometry", "optical_astrometry", "arcsec", 180.0 / math.pi * 3600.0),
    ("photometry", "photometry", "mag", 1.0),
    ("Ramses imaging", "landmark_imaging", "px", 1.0),
)
"""(name, measurement kind, unit, factor from the value's SI sigma to that unit)."""

COMBINATIONS = (
    ("radar", ("radar_delay", "radar_doppler")),
    ("radar + optical", ("radar_delay", "radar_doppler", "optical_astrometry")),
    ("radar + optical + photometry", ("radar_delay", "radar_doppler", "optical_astrometry",
                                      "photometry")),
    ("radar + optical + photometry + Ramses", ("radar_delay", "radar_doppler",
                                               "optical_astrometry", "photometry",
                                               "landmark_imaging")),
    ("photometry alone", ("photometry",)),
    ("Ramses alone", ("landmark_imaging",)),
)

TARGETS = {"target_offset_m": 5.0, "target_ratio": 1e-3, "target_moments3_m": 10.0}
"""Default targets of the required-accuracy map."""


def _baseline(value, factor):
    s = np.asarray(value.sigma, dtype=float)
    return float(np.median(s[s > 0])) * factor if np.any(s > 0) else 0.0


def _sigmas(names, F):
    """Sigmas of the information ``F``: ``offset_m`` (3,), ``ratios`` (5,) and ``moments3_m``
    (10,) with the octupole fitted, and ``ratios_octupole_known`` (5,) with its seven
    coordinates known (the rows and columns of ``u`` dropped: the degree-2 fit of a body whose
    octupole is known, or zero as the ellipsoid's)."""
    from ..body.mass_model import RATIO_NAMES

    pick = {n: i for i, n in enumerate(names)}
    iu = [pick[f"u{i}"] for i in range(7)]
    keep = [i for i in range(len(names)) if i not in iu]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cov, _ = _inverse(F)
        cov_known, _ = _inverse(F[np.ix_(keep, keep)])
    sig = np.sqrt(np.clip(np.diag(cov), 0, None))
    out = {"offset_m": sig[[pick[n] for n in COM_NAMES]],
           "ratios": sig[[pick[n] for n in RATIO_NAMES]]}
    known = {n: j for j, n in enumerate(names[i] for i in keep)}
    sig_k = np.sqrt(np.clip(np.diag(cov_known), 0, None))
    out["ratios_octupole_known"] = sig_k[[known[n] for n in RATIO_NAMES]]
    Cu = cov[np.ix_(iu, iu)]
    B = M3.observable_basis()
    out["moments3_m"] = (np.sqrt(np.clip(np.diag(B @ Cu @ B.T), 0, None))
                         if np.all(np.isfinite(Cu)) else np.full(10, np.inf))
    return out


def information_by_instrument(sim, *, cadence=3600.0):
    """``(names, {kind: F_kind}, {kind: (baseline level, unit, count)})`` of the simulation's
    measurements (``sim.measurements``), each through its own bound (degree-3 moments on)."""
    F, base, names = {}, {}, None
    for _, kind, unit, factor in INSTRUMENTS:
        m = (sim.measurements or {}).get(kind)
        if m is None:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            crb = cramer_rao_bound(sim, data=(), cadence=cadence, moments3=True,
                                   measurements=[m])
        names = crb.names
        F[kind] = crb.information
        base[kind] = (_baseline(m, factor), unit, len(m))
    return names, F, base


def _combined(F, kinds, scale=None):
    scale = scale or {}
    return sum(F[k] / scale.get(k, 1.0) ** 2 for k in kinds)


def _worst(sig, key):
    v = np.asarray(sig[key])
    return float(np.max(v)) if v.size else math.inf


def required_level(names, F, kind, key, target, kinds):
    """The scale ``s`` of instrument ``kind``'s noise (others at baseline) at which the largest
    sigma of ``key`` equals ``target`` (module docstring): a float, ``math.inf`` ("any") or
    ``0.0`` ("unreachable")."""
    def worst(log_s):
        return _worst(_sigmas(names, _combined(F, kinds, {kind: 10.0 ** log_s})), key)

    lo, hi = -4.0, 4.0
    if worst(hi) <= target:
        return math.inf
    if not worst(lo) <= target:
        return 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if worst(mid) <= target else (lo, mid)
    return 10.0 ** lo


def plan_study(sim, *, cadence=3600.0, **targets) -> dict:
    """The plan's table and required-accuracy map (module docstring) for the simulation ``sim``
    of :data:`PLAN_SCENARIO` (or any real-date scenario with measurement tracks)."""
    t0 = time.perf_counter()
    targets = {**TARGETS, **targets}
    names, F, base = information_by_instrument(sim, cadence=cadence)
    rows = []
    for label, kinds in COMBINATIONS:
        if not all(k in F for k in kinds):
            continue
        sig = _sigmas(names, _combined(F, kinds))
        rows.append({"combination": label, "kinds": list(kinds),
                     **{k: np.asarray(v).tolist() for k, v in sig.items()}})
    full = [k for _, k, _, _ in INSTRUMENTS if k in F]
    keys = (("offset_m", targets["target_offset_m"]), ("ratios", targets["target_ratio"]),
            ("ratios_octupole_known", targets["target_ratio"]),
            ("moments3_m", targets["target_moments3_m"]))
    req = []
    for name, kind, unit, _ in INSTRUMENTS:
        if kind not in F:
            continue
        level = base[kind][0]
        entry = {"instrument": name, "kind": kind, "unit": unit, "baseline": level,
                 "samples": base[kind][2]}
        for key, target in keys:
            s = required_level(names, F, kind, key, target, full)
            entry[key] = "any" if s == math.inf else "unreachable" if s == 0.0 else s * level
        req.append(entry)
    return {"scenario": sim.scenario.name if getattr(sim, "scenario", None) else None,
            "targets": targets, "baselines": {k: {"level": v[0], "unit": v[1], "count": v[2]}
                                              for k, v in base.items()},
            "table": rows, "required": req, "bound_cadence_s": cadence,
            "wall_time_s": time.perf_counter() - t0}


def _fmt(x):
    x = float(x)
    if not math.isfinite(x):
        return "∞"
    return f"{x:.2g}" if abs(x) < 1e-2 or abs(x) >= 1e3 else f"{x:.3g}"


def markdown(result) -> str:
    """The study as Markdown tables (docs/ and the README)."""
    from ..body.mass_model import RATIO_NAMES

    lines = ["| instruments | σ offset x, y, z (m) | σ " + ", ".join(RATIO_NAMES)
             + " (octupole fitted) | the same, octupole known | largest σ T3/Ixx (m) |",
             "|---|---|---|---|---|"]
    for r in result["table"]:
        lines.append(f"| {r['combination']} | " + ", ".join(_fmt(v) for v in r["offset_m"])
                     + " | " + ", ".join(_fmt(v) for v in r["ratios"]) + " | "
                     + ", ".join(_fmt(v) for v in r["ratios_octupole_known"])
                     + f" | {_fmt(max(r['moments3_m']))} |")
    t = result["targets"]
    intro = (f"Required accuracy of one instrument, the others at baseline, for the full plan "
             f"to reach the largest σ(offset) ≤ {t['target_offset_m']:g} m, σ(ratios) ≤ "
             f"{t['target_ratio']:g}, σ(T3/Ixx) ≤ {t['target_moments3_m']:g} m (\"any\": met "
             "even at 1e4 × the baseline; \"unreachable\": not even at 1e-4 ×):")
    head = ("| instrument | unit | baseline | offset | ratios (octupole fitted) | ratios "
            "(octupole known) | degree-3 moments |")
    lines += ["", intro, "", head, "|---|---|---|---|---|---|---|"]
    for e in result["required"]:
        cells = [e[k] if isinstance(e[k], str) else _fmt(e[k])
                 for k in ("offset_m", "ratios", "ratios_octupole_known", "moments3_m")]
        lines.append(f"| {e['instrument']} | {e['unit']} | {_fmt(e['baseline'])} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
