"""How the 2029 encounter changes Apophis's tumbling spin, over what is not known of it.

For each published spin set, ``draws`` SAM states at the start of the run, each with its phases
uniform in time along the free motion and (``uncertainties``) its periods, inertia ratios and L
pole drawn from the published uncertainties (:mod:`flybyinv.dynamics.spin_sampling`), are flown
through the encounter and their osculating torque-free spin states compared before and after.

Model of every number (recorded in the results' ``model``):

* orbit: the scenario's JPL start state (``apophis-2029``: 2029-04-13 13:30 TDB, EME2000),
  moved ``start_offset`` s earlier by propagating back with the full force model
  (:func:`~flybyinv.dynamics.shift_start`); Earth's GM of the scenario; Earth J2 + Moon + Sun
  (DE421) on the orbit and in the torque (``terms``), coupled translation;
* torque: degree 2 in the body's moments (MacCullagh) from Earth, J2, Moon and Sun. At degree 2
  the spin dynamics depends only on the inertia ratios, so a six-point body with the drawn
  principal moments stands in for the shape; degree-3 torques (they need the shape's own
  octupole moments, and are smaller than degree 2 by ~ R/r = 5e-6 at perigee times the body's
  octupole-to-quadrupole ratio) are left out;
* integrator DOP853 at ``rtol``; "before" = the first 30 min of the run, "after" = 32–40 h after
  perigee (past the lunar pass at ~+17 h), both osculating means
  (:func:`~flybyinv.dynamics.spin_series.spin_change`).

Periods are compared mode by mode (Kaasalainen 2001 / Pravec et al. 2005 conventions, as
:mod:`flybyinv.dynamics.torque_free`: in SAM P_psi is the rotation period about the short axis c
and P_phi the mean precession period of c about L; in LAM the same with the long axis a). A
ratio after/before is reported only for draws whose mode did not change; draws that changed mode
are counted with their binomial sigma ``sqrt(p (1 - p) / n)``, and their new periods are
reported in the new mode's convention.
"""

from __future__ import annotations

import time
import zlib
from collections import Counter

import numpy as np

from .._progress import progress_bar
from ..body.mass_model import MassModel
from ..dynamics import (
    DOP853,
    InitialState,
    MassMomentGravity,
    Perturbations,
    perigee,
    propagate,
    shift_start,
)
from ..dynamics.perturbations import TERMS
from ..dynamics.spin import PUBLISHED_SPINS
from ..dynamics.spin_sampling import draw_spin_state
from ..errors import ScenarioError

HOUR = 3600.0
SPIN_SETS = ("pravec2014", "lee2022")
START_OFFSET = -86400.0
"""Default start, s before the scenario's epoch: 32.3 h before perigee, where 99.7 % of the
r^-3 tidal impulse is still to come (97.9 % at the epoch itself, 8.28 h before perigee)."""
BEFORE_WINDOW = (0.0, 1800.0)
AFTER_FROM_PERIGEE = (32.0 * HOUR, 40.0 * HOUR)


def six_point_body(moments) -> MassModel:
    """Six point masses on the axes at 100 m with principal moments ∝ ``moments``."""
    ixx, iyy, izz = moments
    m = np.array([iyy + izz - ixx, ixx + izz - iyy, ixx + iyy - izz]) / 4.0
    pts = np.vstack([s * np.eye(3)[k] for k in range(3) for s in (1.0, -1.0)]) * 100.0
    return MassModel(pts, np.repeat(m, 2) * 1e6, name="six-point")


def encounter_start(scenario: str = "apophis-2029", start_offset: float = START_OFFSET,
                    terms=TERMS, *, rtol: float = 1e-12) -> dict:
    """The orbit at the start of the spin runs: ``{"r_c", "v_c"}`` (m, m/s, EME2000),
    ``"perturbations"`` (re-anchored at the start, degree 2), ``"gm"``, ``"epoch_tdb"`` of the
    start, ``"start_offset_s"`` and ``"perigee_s"`` (time of the closest approach in the run,
    from a full-model propagation sampled every 60 s and refined by
    :func:`~flybyinv.dynamics.perigee`)."""
    from ..scenarios import initial_state, load_scenario

    if not (np.isfinite(start_offset) and start_offset <= 0):
        raise ScenarioError(f"`start_offset` must be <= 0 s (before the epoch), got "
                            f"{start_offset!r}")
    sc = load_scenario(scenario)
    if sc.orbit.get("epoch") is None:
        raise ScenarioError(f"scenario {scenario!r} is not a real-date scenario (no "
                            "`orbit.epoch`): the spin study needs the EME2000 start state")
    gm = float(sc.orbit["gm"])
    pert = Perturbations.from_names(list(terms), epoch=sc.orbit["epoch"], degree=2)
    body = six_point_body(PUBLISHED_SPINS["pravec2014"].inertia_ratios)
    ini = initial_state(sc)   # orbit only: the attitude is replaced draw by draw
    ini, pert = shift_start(body, ini, pert, float(start_offset),
                            gravity=MassMomentGravity(2), gm=gm, rtol=rtol)
    span = 60.0 * HOUR - start_offset
    orbit = propagate(body, ini, span, gravity=MassMomentGravity(2), gm=gm,
                      integrator=DOP853(rtol=1e-10), output_step=60.0, perturbations=pert)
    t_p, r_p = perigee(orbit)
    return {"r_c": np.asarray(ini.r_c), "v_c": np.asarray(ini.v_c), "perturbations": pert,
            "gm": gm, "epoch_tdb": pert.epoch.isot if pert.epoch is not None else None,
            "start_offset_s": float(start_offset), "perigee_s": float(t_p),
            "perigee_distance_m": float(r_p), "scenario": sc.name}


def draw_seed(seed: int, set_name: str, index: int) -> np.random.SeedSequence:
    """The seed of draw ``index`` of ``set_name`` (docs/design.md §11: from the draw's identity, never
    from execution order; the first n draws of a longer run are the n draws of a shorter one)."""
    return np.random.SeedSequence(seed, spawn_key=(zlib.crc32(set_name.encode()), index))


def spin_change_sweep(draws: int = 1000, seed: int = 2029, sets=SPIN_SETS, *,
                      uncertainties: bool = True, energy_constraint: bool = True,
                      start_offset: float = START_OFFSET, terms=TERMS,
                      scenario: str = "apophis-2029", output_step: float = 300.0,
                      rtol: float = 1e-11, progress: bool = False) -> dict:
    """Spin-state change of the 2029 encounter over ``draws`` states per published set.

    Parameters
    ----------
    draws : int
        States per set (>= 1; a claim needs >= 50).
    seed : int
        Campaign seed; draw k of set s is seeded by :func:`draw_seed`.
    sets : sequence of str
        Keys of :data:`~flybyinv.dynamics.spin.PUBLISHED_SPINS` with a pole and ratios.
    uncertainties, energy_constraint : bool
        Draw the published parameters from their uncertainties (only those a set publishes),
        conditioned on the published E/E0 (:func:`~flybyinv.dynamics.spin_sampling.
        draw_spin_state`); ``False``: the published values, phases only.
    start_offset : float
        Start of the runs, s before the scenario epoch (<= 0).
    terms : sequence of str
        Perturbations on besides point-mass Earth (default Earth J2, Moon, Sun).
    output_step, rtol : float
        Sampling of the windows (s) and the DOP853 tolerance.

    Returns
    -------
    dict
        ``{set: result}``; each result holds the model, the start, per-draw ``table`` (lists),
        and the summaries of :func:`mode_by_mode` (``modes``, ``same_mode``, ``mode_changed``,
        ``all_draws``), with ``sam_fraction`` / ``lam_fraction`` and their binomial sigma.
    """
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ScenarioError(f"`draws` must be an integer >= 1, got {draws!r}")
    unknown = [s for s in sets if s not in PUBLISHED_SPINS]
    if unknown:
        raise ScenarioError(f"`sets`: unknown spin set {unknown[0]!r}; known: "
                            f"{sorted(PUBLISHED_SPINS)}")
    start = encounter_start(scenario, start_offset, terms)
    after = tuple(start["perigee_s"] + a for a in AFTER_FROM_PERIGEE)
    t_eval = np.r_[np.arange(BEFORE_WINDOW[0], BEFORE_WINDOW[1] + 1e-9, output_step),
                   np.arange(after[0], after[1] + 1e-9, output_step)]
    model = {"terms": list(start["perturbations"].names), "gravity": "mass moments, degree 2",
             "body": "six points with the drawn principal moments (spin depends on the "
                     "ratios only at degree 2)",
             "translation": "coupled", "integrator": f"DOP853 rtol {rtol:g}",
             "gm": start["gm"], "scenario": start["scenario"]}
    out = {}
    for name in sets:
        pub = PUBLISHED_SPINS[name]
        t0 = time.perf_counter()
        rows, redraws, sampled = [], 0, ()
        with progress_bar(progress, total=draws, desc=f"spin {name}") as bar:
            for k in range(draws):
                state, d = draw_spin_state(pub, np.random.default_rng(draw_seed(seed, name, k)),
                                           uncertainties=uncertainties,
                                           energy_constraint=energy_constraint)
                body = six_point_body(d.inertia_ratios)
                ini = InitialState(start["r_c"], start["v_c"], state.q, state.omega)
                tr = propagate(body, ini, float(t_eval[-1]), gravity=MassMomentGravity(2),
                               gm=start["gm"], integrator=DOP853(rtol=rtol),
                               perturbations=start["perturbations"], t_eval=t_eval)
                ch = tr.spin_change(BEFORE_WINDOW, after, body)
                rows.append(_record(d, state, ch))
                redraws, sampled = redraws + d.redraws, d.sampled
                bar.update(1)
        out[name] = {"set": name, "reference": pub.reference, "sources": pub.sources,
                     "draws": draws, "seed": seed, "uncertainties": uncertainties,
                     "energy_constraint": energy_constraint, "sampled": list(sampled),
                     "redraws": redraws, "model": model,
                     "start": {k: start[k] for k in ("epoch_tdb", "start_offset_s", "perigee_s",
                                                     "perigee_distance_m")},
                     "windows_s": {"before": list(BEFORE_WINDOW), "after": list(after)},
                     "table": {k: [r[k] for r in rows] for k in rows[0]},
                     **mode_by_mode(rows), "wall_time_s": time.perf_counter() - t0}
    return out


def _record(d, state, ch) -> dict:
    pre, post = ch["before"], ch["after"]
    same = pre["mode"] == post["mode"]
    return {"p_phi_h": d.p_phi_h, "p_psi_h": d.p_psi_h, "pole_lambda_deg": d.pole_ecliptic[0],
            "pole_beta_deg": d.pole_ecliptic[1], "ia_over_ic": d.inertia_ratios[0],
            "ib_over_ic": d.inertia_ratios[1], "body_phase": d.body_phase, "phi0_rad": d.phi0,
            "psi0_rad": state.psi0, "energy_ratio": state.energy_ratio,
            "mode_before": pre["mode"], "mode_after": post["mode"],
            "p_phi_after_h": post["p_phi"] / HOUR, "p_psi_after_h": post["p_psi"] / HOUR,
            "p_phi_ratio": ch["p_phi_ratio"] if same else None,
            "p_psi_ratio": ch["p_psi_ratio"] if same else None,
            "pole_shift_deg": ch["pole_shift_deg"],
            "energy_ratio_change": ch["energy_ratio_change"]}


def binomial(count: int, n: int) -> dict:
    """``{"count", "n", "fraction", "sigma"}`` with the binomial ``sigma = sqrt(p (1-p) / n)``."""
    p = count / n
    return {"count": int(count), "n": int(n), "fraction": p,
            "sigma": float(np.sqrt(p * (1.0 - p) / n))}


def summary(values) -> dict:
    """Median (with its sampling sigma), 5/95 % points, min, max and count of ``values``.

    ``median_sigma`` is distribution-free: half the distance between the order statistics of
    rank ``n/2 -+ sqrt(n)/2`` (the binomial 68 % interval of the median); None for n < 4.
    """
    a = np.sort(np.asarray(values, dtype=float))
    n = a.size
    if n == 0:
        return {"n": 0}
    lo, hi = np.percentile(a, [5, 95])
    sig = None
    if n >= 4:
        i = int(np.clip(np.floor(n / 2 - np.sqrt(n) / 2), 0, n - 1))
        j = int(np.clip(np.ceil(n / 2 + np.sqrt(n) / 2) - 1, 0, n - 1))
        sig = float(0.5 * (a[j] - a[i]))
    return {"n": int(n), "median": float(np.median(a)), "median_sigma": sig, "p05": float(lo),
            "p95": float(hi), "min": float(a[0]), "max": float(a[-1])}


def mode_by_mode(rows) -> dict:
    """Summaries of per-draw records (dicts with ``mode_before``, ``mode_after``,
    ``p_phi_ratio``, ``p_psi_ratio`` (None when the mode changed), ``p_phi_after_h``,
    ``p_psi_after_h``, ``pole_shift_deg``, ``energy_ratio_change``).

    ``modes``: count, fraction and binomial sigma of each transition ``"SAM->SAM"``,
    ``"SAM->LAM"``, ...; ``same_mode``: per mode kept, the P_phi and P_psi ratio summaries of
    its draws only; ``mode_changed``: per transition, the new periods (h, the new mode's
    convention); ``all_draws``: pole shift and E/E0 change, which mean the same in every mode.
    """
    n = len(rows)
    if n == 0:
        raise ScenarioError("`rows`: no draws to summarise")
    trans = Counter(f"{r['mode_before']}->{r['mode_after']}" for r in rows)
    modes = {k: binomial(c, n) for k, c in sorted(trans.items())}
    same, changed = {}, {}
    for key in modes:
        a, b = key.split("->")
        sel = [r for r in rows if r["mode_before"] == a and r["mode_after"] == b]
        if a == b:
            same[a] = {q: summary([r[q] for r in sel]) for q in ("p_phi_ratio", "p_psi_ratio")}
        else:
            changed[key] = {q: summary([r[q] for r in sel])
                            for q in ("p_phi_after_h", "p_psi_after_h")}
    sam = sum(r["mode_after"] == "SAM" for r in rows)
    lam = sum(r["mode_after"] == "LAM" for r in rows)
    s, la = binomial(sam, n), binomial(lam, n)
    return {"modes": modes, "same_mode": same, "mode_changed": changed,
            "all_draws": {q: summary([r[q] for r in rows])
                          for q in ("pole_shift_deg", "energy_ratio_change")},
            "sam_after": sam, "sam_fraction": s["fraction"], "sam_fraction_sigma": s["sigma"],
            "lam_after": lam, "lam_fraction": la["fraction"], "lam_fraction_sigma": la["sigma"]}


def start_time_check(a: dict, b: dict) -> dict:
    """Do two sweeps of one set (different starts, independent seeds) agree within their
    sampling errors? Per compared number: both values and ``z = (a - b) / sqrt(sa^2 + sb^2)``
    (fractions: binomial sigmas; medians: :func:`summary`'s ``median_sigma``); ``max_abs_z``."""
    out = {"start_offsets_s": [a["start"]["start_offset_s"], b["start"]["start_offset_s"]],
           "draws": [a["draws"], b["draws"]], "seeds": [a["seed"], b["seed"]], "numbers": {}}

    def add(label, va, sa, vb, sb):
        if None in (va, sa, vb, sb):
            return
        den = float(np.hypot(sa, sb))
        z = (va - vb) / den if den > 0 else (0.0 if va == vb else float("inf"))
        out["numbers"][label] = {"values": [va, vb], "sigmas": [sa, sb], "z": float(z)}

    add("lam_fraction", a["lam_fraction"], a["lam_fraction_sigma"], b["lam_fraction"],
        b["lam_fraction_sigma"])
    for q in ("p_phi_ratio", "p_psi_ratio"):
        sa = a["same_mode"].get("SAM", {}).get(q, {})
        sb = b["same_mode"].get("SAM", {}).get(q, {})
        add(f"SAM->SAM {q} median", sa.get("median"), sa.get("median_sigma"),
            sb.get("median"), sb.get("median_sigma"))
    for q in ("pole_shift_deg", "energy_ratio_change"):
        sa, sb = a["all_draws"][q], b["all_draws"][q]
        add(f"{q} median", sa.get("median"), sa.get("median_sigma"), sb.get("median"),
            sb.get("median_sigma"))
    out["max_abs_z"] = max((abs(v["z"]) for v in out["numbers"].values()), default=0.0)
    return out


def spin_study(draws: int = 1000, seed: int = 2029, *, quick: bool = False,
               progress: bool = False) -> dict:
    """The spin part of ``flybyinv study``: three sweeps and a start-time check.

    * ``sets``: every set of :data:`SPIN_SETS` with its published uncertainties (those a set
      publishes; Lee et al. 2022's are not recorded, so its draws vary the phases only);
    * ``phases_only``: Pravec et al. 2014 at its published values, phases only (the
      quantity an independent 50 000-run study put at 17.3 % leaving SAM);
    * ``start_time_check``: Pravec et al. 2014 with uncertainties again from a start 24 h
      earlier (:data:`START_OFFSET` x 2) with the independent seed ``seed + 1``, compared by
      :func:`start_time_check`.

    ``quick``: coarse sweeps for tests (rtol 1e-9, 900 s sampling).
    """
    t0 = time.perf_counter()
    kw = {"rtol": 1e-9, "output_step": 900.0} if quick else {}
    sets = spin_change_sweep(draws, seed, SPIN_SETS, progress=progress, **kw)
    nominal = spin_change_sweep(draws, seed, ("pravec2014",), uncertainties=False,
                                progress=progress, **kw)
    early = spin_change_sweep(draws, seed + 1, ("pravec2014",), start_offset=2 * START_OFFSET,
                              progress=progress, **kw)
    check = start_time_check(sets["pravec2014"], early["pravec2014"])
    return {"sets": sets, "phases_only": nominal, "start_time_check": check,
            "earlier_start": _without_table(early["pravec2014"]),
            "wall_time_s": time.perf_counter() - t0}


def _without_table(result: dict) -> dict:
    return {k: v for k, v in result.items() if k != "table"}
