"""The paper's Fig. 10 read every way its text allows (issue 21): campaign, statistics, verdicts.

The paper (Sec. 3.3, Fig. 10) says its Euler-residual + PSO estimator recovers the inertia ratios
"within approximately 0.1 %" at baseline noise; read literally (five-point stencil on adjacent
5 s samples, docs/design.md §9 noise) it is 2.8 % off on the diagonal ratios, an errors-in-variables
bias (:mod:`flybyinv.invert.inertia.euler_eiv`). The built-in campaign
``paper-fig10-readings`` runs the estimator under each reading of the stencil step, smoothing
and omega noise law (its file says which); this module

* builds the small (``flybyinv reproduce``: 10 draws, the swarm only for ``literal`` and
  :data:`PSO_IN_SMALL`, the closed-form minimiser of the same fitness for the rest) or the
  full campaign (:func:`fig10_campaign`) and runs it (:func:`run_fig10`);
* reads a store into the study's numbers (:func:`fig10_results`): per reading and ratio the
  bias with its standard error ``sd / sqrt(n)``, the scatter ``sd`` with its standard error
  ``sd / sqrt(2 (n - 1))``, the RMS with its standard error
  ``sd(e^2) / (2 RMS sqrt(n))``, the EIV prediction beside the measured bias (the measured
  bias less the reading's noise-free error, in standard errors), the noise-free error (the cost
  of the reading in the paper's Table 3), and the verdict on each reading of the claim
  (:data:`CLAIMS`): "yes" when every ``value + 2 SE`` is within 1e-3, "no" when some
  ``value - 2 SE`` exceeds it, else "borderline" (the value an RMS error or a scatter). Each row's ``group`` is "step", "smoothing" (readings of the
  estimator on the docs/design.md §9 noise), "noise law" (the literal estimator on another omega noise
  law) or "noise-free".

The *matching* reading is the shortest stencil step (the paper's own five-point stencil, only
the step it does not state changed) whose verdict on :data:`MATCH_CLAIM` is "yes".
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..campaign.spec import Campaign, load_campaign
from ..campaign.store import RATIO_PARAMS

CAMPAIGN = "paper-fig10-readings"
SMALL_DRAWS = 10
PSO_IN_SMALL = ("literal", "step-50s")
"""Readings that keep the swarm in the small run (the two Fig. 10 panels); the others use
``search="exact"`` there (the same minimiser, ~10x cheaper)."""
THRESHOLD = 1e-3
"""The paper's "approximately 0.1 %"."""
CLAIMS = {
    "of-Ixx": "every ratio within 0.1 % of Ixx (RMS error of the ratio <= 1e-3)",
    "diagonal": "Iyy/Ixx and Izz/Ixx within 0.1 % (relative RMS error <= 1e-3)",
    "every-ratio": "every ratio within 0.1 % of its own value (relative RMS error <= 1e-3)",
    "scatter-of-Ixx": "the uncertainty as the spread: every ratio's scatter (standard "
                      "deviation over the draws) within 0.1 % of Ixx, whatever the bias",
    "scatter-diagonal": "the uncertainty as the spread: the relative scatter of Iyy/Ixx and "
                        "Izz/Ixx within 0.1 %, whatever the bias",
}
"""Readings of the claim ("the uncertainty in the inversion of each moment of inertia parameter
can be controlled within approximately 0.1 %"). Of the error readings, "of-Ixx" is the one that
also fits the paper's next sentence (the off-diagonal ratios, ~1e-2 of Ixx, "exhibit larger
relative errors"); the "scatter" readings take "uncertainty" as the width of Fig. 10's
histograms and leave the bias out."""
MATCH_CLAIM = "of-Ixx"


def fig10_campaign(full: bool = False, draws: int | None = None) -> Campaign:
    """The built-in readings campaign: full (50 draws, every reading with the swarm and in
    closed form) or small (module docstring)."""
    c = load_campaign(CAMPAIGN)
    if not full:
        ests = tuple(e for e in c.estimators
                     if e.options.get("search") == "exact" or e.name in PSO_IN_SMALL)
        c = c.replace(estimators=ests, draws=SMALL_DRAWS, name=f"{CAMPAIGN}-small")
    if draws is not None:
        c = c.replace(draws=draws)
    return c


def fig10_store(out, full: bool = False) -> Path:
    return Path(out) / ("store-full.sqlite" if full else "store-small.sqlite")


def run_fig10(out, *, full: bool = False, draws: int | None = None, workers=None,
              progress=True):
    """Run (or resume) the readings campaign into ``out``; return the CampaignRun."""
    from ..campaign.run import run_campaign

    return run_campaign(fig10_campaign(full, draws), fig10_store(out, full), workers=workers,
                        force=True, progress="Fig. 10 readings" if progress else False)


def is_readings_campaign(campaign: dict) -> bool:
    """A store of the readings campaign (its ``literal`` reading and only the paper's
    estimator)."""
    ests = campaign.get("estimators", [])
    return any(e["name"] == "literal" for e in ests) and all(
        e["family"] == "inertia" and e["method"] == "paper-pso" for e in ests)


# --------------------------------------------------------------------------- statistics

def reading_of(name: str) -> str:
    """``"step-50s-exact"`` -> ``"step-50s"``."""
    return re.sub(r"-exact$", "", name)


def reading_label(options: dict, cadence: float) -> str:
    """Plain words for a reading's options (units in the text)."""
    step = options.get("diff_step") or cadence
    text = f"five-point stencil, step {step:g} s"
    w = options.get("savgol_window")
    if w is not None:
        text = (f"Savitzky-Golay pre-smoothing, {w} samples ({(w - 1) * cadence:g} s), degree "
                f"{options.get('savgol_order', 3)}; then {text}")
    return text


def ratio_stats(err: np.ndarray, truth: float) -> dict:
    """Bias, scatter, RMS and their standard errors of one ratio's errors (``x - truth``);
    ``*_rel`` divided by ``|truth|``."""
    n = err.size
    if n == 0:
        return {"n": 0}
    bias = float(np.mean(err))
    sd = float(np.std(err, ddof=1)) if n > 1 else math.nan
    rms = float(np.sqrt(np.mean(err ** 2)))
    se_rms = (float(np.std(err ** 2, ddof=1)) / (2.0 * rms * math.sqrt(n))
              if n > 1 and rms > 0 else math.nan)
    t = abs(truth)
    out = {"n": n, "truth": truth, "bias": bias, "bias_se": sd / math.sqrt(n), "scatter": sd,
           "scatter_se": sd / math.sqrt(2.0 * (n - 1)) if n > 1 else math.nan,
           "rms": rms, "rms_se": se_rms}
    out.update({f"{k}_rel": out[k] / t for k in ("bias", "bias_se", "scatter", "scatter_se",
                                                  "rms", "rms_se")})
    return out


def verdict(values, ses, threshold: float = THRESHOLD) -> str:
    """"yes" / "no" / "borderline" for ``values <= threshold`` at two standard errors."""
    v, s = np.abs(np.asarray(values, float)), np.nan_to_num(np.asarray(ses, float))
    if np.all(v + 2 * s <= threshold):
        return "yes"
    if np.any(v - 2 * s > threshold):
        return "no"
    return "borderline"


def claim_verdicts(stats: dict) -> dict:
    """Verdicts on :data:`CLAIMS` from per-ratio statistics ``{param: ratio_stats}``."""
    st = [stats[p] for p in RATIO_PARAMS]
    return {
        "of-Ixx": verdict([s["rms"] for s in st], [s["rms_se"] for s in st]),
        "diagonal": verdict([s["rms_rel"] for s in st[:2]], [s["rms_se_rel"] for s in st[:2]]),
        "every-ratio": verdict([s["rms_rel"] for s in st], [s["rms_se_rel"] for s in st]),
        "scatter-of-Ixx": verdict([s["scatter"] for s in st], [s["scatter_se"] for s in st]),
        "scatter-diagonal": verdict([s["scatter_rel"] for s in st[:2]],
                                    [s["scatter_se_rel"] for s in st[:2]]),
    }


def _errors(store) -> tuple[dict, dict]:
    """Errors of every draw with a finite estimate: ``{(conf index, estimator): (n, 5)}`` and
    the untrusted counts (status <= 0) of each."""
    from ..campaign.store import open_store

    db = open_store(store, readonly=True)
    try:
        rows = db.query("SELECT e.configuration_index, e.estimator, e.draw, e.parameter_index, "
                        "e.error, r.status FROM estimates e JOIN results r USING "
                        "(scenario_index, configuration_index, draw, estimator) ORDER BY 1, 2, "
                        "3, 4")
    finally:
        db.close()
    acc: dict = {}
    for c, e, d, i, err, status in rows:
        acc.setdefault((c, e), {}).setdefault(d, [math.nan] * 5)[i] = (
            math.nan if err is None else err)
        acc[(c, e)].setdefault(("status", d), status)
    out, untrusted = {}, {}
    for key, per in acc.items():
        draws = sorted(k for k in per if not isinstance(k, tuple))
        E = np.array([per[d] for d in draws], dtype=float)
        ok = np.all(np.isfinite(E), axis=1)
        out[key] = E[ok]
        untrusted[key] = int(sum(per[("status", d)] <= 0 for d in draws))
    return out, untrusted


def _noise_of(conf: dict, baseline_kind: str):
    from ..observe.noise_spec import noise_from_spec

    return noise_from_spec({**conf["noise"], "kind": conf.get("kind", baseline_kind),
                            "angular_velocity_law": conf.get("angular_velocity_law",
                                                             "per-component")},
                           where=f"configuration {conf['name']}")


def _predictions(store, camp: dict, needed: list) -> dict:
    """EIV predictions ``{(conf name, reading): EivPrediction}`` on the store's truth."""
    from ..campaign.run import truth_file_of
    from ..campaign.truth import load_truth_file, truth_trajectory
    from ..invert.inertia.euler_eiv import predicted_eiv_bias
    from ..observe import observe

    truth = load_truth_file(truth_file_of(store, 0))
    confs = {c["name"]: c for c in camp["configurations"]}
    obs0, out = {}, {}
    for conf_name, reading, options in needed:
        c = confs[conf_name]
        key = (tuple(c["window"]), c["cadence"])
        if key not in obs0:
            obs0[key] = observe(truth_trajectory(truth), truth["com_offset"],
                                cadence=c["cadence"], window=tuple(c["window"]))
        reading_opts = {k: options[k] for k in ("order", "diff_step", "savgol_window",
                                                "savgol_order") if k in options}
        out[(conf_name, reading)] = predicted_eiv_bias(
            obs0[key], truth["ratios"], _noise_of(c, "relative"), gm=float(truth["gm"]),
            **reading_opts)
    return out


def fig10_results(store) -> dict:
    """The study's numbers from a readings store (module docstring); plain values (JSON-ready
    but for the ``samples`` arrays of the two Fig. 10 panels)."""
    from ..campaign.analysis import summarise
    from ..invert.inertia.euler_eiv import VALID_SHARE

    summary = summarise(store)
    camp = summary.campaign
    conf_index = {r["configuration"]: r["configuration_index"] for r in summary.configurations}
    confs = {c["name"]: c for c in camp["configurations"]}
    errors, untrusted = _errors(store)
    truth = None
    groups: dict = {}  # (conf, reading) -> {"pso"/"exact": estimator name}
    for e in camp["estimators"]:
        kind = "exact" if e["options"].get("search") == "exact" else "pso"
        for cname, ci in conf_index.items():
            if (ci, e["name"]) in errors:
                groups.setdefault((cname, reading_of(e["name"])), {})[kind] = e
    if not groups:
        raise ValueError(f"{store}: no finished draw of the readings campaign")
    nf = "noise-free"
    needed = [(c, r, (g.get("pso") or g["exact"])["options"]) for (c, r), g in groups.items()
              if c != nf]
    preds = _predictions(store, camp, needed)
    rows = []
    for (cname, reading), g in groups.items():
        ci = conf_index[cname]
        est = {}
        for kind, e in g.items():
            E = errors[(ci, e["name"])]
            if truth is None:
                from ..campaign.run import truth_file_of
                from ..campaign.truth import load_truth_file
                truth = np.asarray(load_truth_file(truth_file_of(store, 0))["ratios"],
                                   dtype=float)
            est[kind] = {"estimator": e["name"], "n_untrusted": untrusted[(ci, e["name"])],
                         "stats": {p: ratio_stats(E[:, i], float(truth[i]))
                                   for i, p in enumerate(RATIO_PARAMS)}}
        source = "pso" if "pso" in est else "exact"
        opts = g[source]["options"]
        group = ("noise-free" if cname == nf else "noise law" if cname != "baseline" else
                 "smoothing" if "savgol_window" in opts else "step")
        row = {"configuration": cname, "reading": reading, "group": group,
               "label": reading_label(opts, confs[cname]["cadence"]),
               "angular_velocity_law": confs[cname].get("angular_velocity_law",
                                                        "per-component"),
               "options": {k: v for k, v in opts.items() if k != "search"},
               "source": source, "estimators": est, "stats": est[source]["stats"]}
        if cname != nf:
            row["verdicts"] = claim_verdicts(row["stats"])
        rows.append(row)
    by = {(r["configuration"], r["reading"]): r for r in rows}
    for r in rows:
        free = by.get((nf, r["reading"]))
        if free is not None:  # the Table 3 cost: the reading's error on noise-free data
            r["noise_free"] = {k: {p: v["stats"][p]["bias"] for p in RATIO_PARAMS}
                               for k, v in free["estimators"].items()}
        p = preds.get((r["configuration"], r["reading"]))
        if p is not None:
            floor = (r.get("noise_free") or {}).get("exact") or dict.fromkeys(RATIO_PARAMS, 0.0)
            st = r["stats"]
            r["prediction"] = {
                "bias": p.bias.tolist(), "first_order": p.first_order.tolist(),
                "relative": p.relative.tolist(), "gain2_per_s2": p.gain2,
                "noise_share": p.noise_share, "valid": bool(p.noise_share <= VALID_SHARE),
                "omega_dot_sigma_rad_s2": p.omega_dot_sigma,
                "z": [(st[q]["bias"] - floor[q] - b) / st[q]["bias_se"]
                      for q, b in zip(RATIO_PARAMS, p.bias)],
                "z_first_order": [(st[q]["bias"] - floor[q] - b) / st[q]["bias_se"]
                                  for q, b in zip(RATIO_PARAMS, p.first_order)]}
    steps = sorted((r for r in rows if r["configuration"] == "baseline"
                    and "savgol_window" not in r["options"]),
                   key=lambda r: r["options"].get("diff_step") or 0.0)
    match = next((r["reading"] for r in steps if r["verdicts"][MATCH_CLAIM] == "yes"), None)
    base_i = conf_index.get("baseline")
    samples = {}
    for name in ("literal", match):
        g = groups.get(("baseline", name)) if name else None
        if g:
            e = g.get("pso") or g["exact"]
            samples[name] = {"errors": errors[(base_i, e["name"])], "estimator": e["name"],
                             "search": "exact" if "pso" not in g else "pso",
                             "row": next(i for i, r in enumerate(rows)
                                         if r["configuration"] == "baseline"
                                         and r["reading"] == name)}
    return {"campaign": {"name": camp["name"], "seed": camp["seed"], "draws": camp["draws"],
                         "digest": summary.meta["campaign_digest"],
                         "store": Path(store).name},
            "truth": dict(zip(RATIO_PARAMS, truth.tolist())), "claims": CLAIMS,
            "match_claim": MATCH_CLAIM, "threshold": THRESHOLD, "match": match,
            "readings": rows, "samples": samples}

