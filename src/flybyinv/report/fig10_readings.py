"""Report of the Fig. 10 readings study (issue 21): claim table, bias vs EIV prediction, the two
Fig. 10 panels.

Drawing and formatting only; every number comes from
:func:`flybyinv.studies.fig10.fig10_results`. :func:`write_fig10_report` writes
``fig10-readings.md`` (the tables), ``fig10-readings.csv`` (one row per configuration, reading,
estimator and ratio), ``fig10-readings.json`` (everything, with the per-draw errors of the two
panels) and ``fig10-readings.png/.pdf`` (Fig. 10 for the literal and the matching reading).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from ..campaign.store import RATIO_PARAMS
from .figures import plt

_TEX = {"Iyy/Ixx": r"$I_{yy}/I_{xx}$", "Izz/Ixx": r"$I_{zz}/I_{xx}$",
        "Ixy/Ixx": r"$I_{xy}/I_{xx}$", "Ixz/Ixx": r"$I_{xz}/I_{xx}$",
        "Iyz/Ixx": r"$I_{yz}/I_{xx}$"}
LAW_WORDS = {"per-component": "omega noise per component (docs/design.md §9)",
             "vector-norm": "omega noise on the error vector's norm",
             "magnitude": "omega noise on the norm of omega only (direction exact)",
             "from-attitude": "omega differenced from the noisy attitude"}


def _g(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{v:.{digits}g}"


def _pct(v, digits=3) -> str:
    return "" if v is None else f"{100 * v:.{digits}g} %"


def _name(row) -> str:
    law = row["angular_velocity_law"]
    who = f"`{row['reading']}`: {row['label']}"
    return who if law == "per-component" else f"{who}; {LAW_WORDS[law]}"


def _noisy(results):
    return [r for r in results["readings"] if r["configuration"] != "noise-free"]


def _md(header, rows) -> list:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + [
        "| " + " | ".join(str(x) for x in r) + " |" for r in rows]


def _claim_readings(results, key) -> list:
    """All readings for the matching claim; for the others the literal one and the noise laws,
    and, unless the literal reading agrees, per family the shortest reading within (else the
    family's last)."""
    noisy = _noisy(results)
    if key == results["match_claim"]:
        return noisy
    out = [r for r in noisy if r["reading"] == "literal"]
    if any(r["group"] == "step" and r["verdicts"][key] == "yes" for r in out):
        return out  # read this way the literal reading already agrees: no other needed
    for fam in ("step", "smoothing"):
        members = [r for r in noisy if r["group"] == fam and r["reading"] != "literal"]
        if members:
            out.append(next((r for r in members if r["verdicts"][key] == "yes"), members[-1]))
    return out


def claim_rows(results) -> list:
    """Rows "paper's claim — reading — our result" (:func:`_claim_readings` per claim)."""
    rows = []
    for key, claim in results["claims"].items():
        for r in _claim_readings(results, key):
            st = r["stats"]
            if key == "of-Ixx":
                worst = max(RATIO_PARAMS, key=lambda p: st[p]["rms"])
                res = (f"largest RMS error {_g(st[worst]['rms'])} ± {_g(st[worst]['rms_se'], 2)}"
                       f" of Ixx ({worst})")
            elif key == "scatter-of-Ixx":
                worst = max(RATIO_PARAMS, key=lambda p: st[p]["scatter"])
                res = (f"largest scatter {_g(st[worst]['scatter'])} ± "
                       f"{_g(st[worst]['scatter_se'], 2)} of Ixx ({worst}; largest absolute bias "
                       f"{_g(max(abs(st[p]['bias']) for p in RATIO_PARAMS))})")
            elif key == "scatter-diagonal":
                worst = max(RATIO_PARAMS[:2], key=lambda p: st[p]["scatter_rel"])
                res = (f"largest relative scatter {_pct(st[worst]['scatter_rel'])} ± "
                       f"{_pct(st[worst]['scatter_se_rel'], 2)} ({worst}; bias "
                       f"{_pct(st[worst]['bias_rel'])})")
            else:
                ps = RATIO_PARAMS[:2] if key == "diagonal" else RATIO_PARAMS
                worst = max(ps, key=lambda p: st[p]["rms_rel"])
                res = (f"largest relative RMS error {_pct(st[worst]['rms_rel'])} ± "
                       f"{_pct(st[worst]['rms_se_rel'], 2)} ({worst})")
            v = r["verdicts"][key]
            mark = {"yes": "**within**", "no": "not within", "borderline": "borderline"}[v]
            if r["reading"] == results["match"] and r["group"] == "step":
                mark += " (the matching reading)"
            rows.append([f"\"within approximately 0.1 %\" read as: {claim}", _name(r),
                         f"{res}: {mark}"])
    return rows


def bias_rows(results) -> list:
    """Measured bias ± standard error against the EIV prediction, per ratio (relative)."""
    rows = []
    for r in _noisy(results):
        st, pr = r["stats"], r.get("prediction")
        cells = []
        for i, p in enumerate(RATIO_PARAMS):
            pred = "" if pr is None else f" (pred. {_pct(pr['relative'][i])})"
            cells.append(f"{_pct(st[p]['bias_rel'])} ± {_pct(st[p]['bias_se_rel'], 2)}{pred}")
        if pr is None or not pr["valid"]:
            z = zf = "" if pr is None else (f"outside the expansion (noise share of the "
                                            f"normal matrix {pr['noise_share']:.2g})")
        else:
            z = f"{min(pr['z']):.2g} .. {max(pr['z']):.2g}"
            zf = f"{min(pr['z_first_order']):.2g} .. {max(pr['z_first_order']):.2g}"
        rows.append([_name(r), r["source"], st[RATIO_PARAMS[0]]["n"], *cells, z, zf])
    return rows


def cost_rows(results) -> list:
    """Scatter and the noise-free error (Table 3 cost) of each reading."""
    rows = []
    truth = results["truth"]
    lit = next((r.get("noise_free", {}).get("exact") for r in results["readings"]
                if r["group"] == "step" and r["reading"] == "literal"), None)
    for r in _noisy(results):
        if r["group"] == "noise law":
            continue
        st = r["stats"]
        nf = r.get("noise_free", {})
        cells = [_pct(st[p]["scatter_rel"]) for p in RATIO_PARAMS]
        free = []
        for kind in ("pso", "exact"):
            d = nf.get(kind)
            free.append("" if d is None else _g(max(abs(d[p]) / abs(truth[p])
                                                    for p in RATIO_PARAMS)))
        d = nf.get("exact")
        free.append("" if d is None or lit is None else _g(max(
            abs(d[p] - lit[p]) / abs(truth[p]) for p in RATIO_PARAMS), 2))
        rows.append([_name(r), *cells, *free])
    return rows


def readings_markdown(results, figure: str | None = None) -> list:
    """Markdown lines of the study (tables; the figure linked when ``figure`` is given)."""
    c = results["campaign"]
    lines = [(f"Campaign `{c['name']}` (store `{c['store']}`, definition {c['digest']}), seed "
             f"{c['seed']}, {c['draws']} draws per configuration; rubble pile, the paper's "
             "0–40,000 s window at 5 s cadence. Errors are estimate − truth, relative to the "
             "ratio's true value unless said \"of Ixx\"; ± is one standard error of the mean "
             "(bias) or of the RMS or scatter over the draws; a verdict is \"within\" when "
             "every value + 2 SE is at most 1e-3, \"not within\" when some value − 2 SE "
             "exceeds it. Where a "
             "reading ran with the swarm the numbers are the swarm's (`pso`), else the "
             "closed-form minimiser of the same fitness (`exact`; on the same draws the two "
             "agree to ~1e-10)."), ""]
    match = results["match"]
    lines += [f"**Matching reading** (the shortest stencil step whose verdict on \""
              f"{results['claims'][results['match_claim']]}\" is \"within\"): "
              f"`{match}`." if match else "**No step reading matches the claim.**", ""]
    if figure:
        lines += [f"![Fig. 10: literal and matching reading]({figure})", ""]
    lines += ["#### The paper's claim, each reading, our result", ""]
    lines += _md(["paper's claim", "reading", "our result"], claim_rows(results)) + [""]
    lines += ["#### Bias: measured ± standard error, and the errors-in-variables prediction", "",
              ("Prediction: `b = -(H + G)^-1 g` (`flybyinv.invert.inertia.euler_eiv`; its first "
              "order `-H^-1 g` is the `σ_ω² Σ d²/h²` formula of the method notes). `z`: "
              "(measured bias − the reading's noise-free error − prediction) / SE, over the "
              "five ratios; `z (1st order)` the same for the first-order formula. Where the "
              "noise's share of the normal matrix (spectral radius of `H^-1 G`) exceeds 0.3 "
              "the expansion does not hold (omega differenced from the noisy attitude: |δω| "
              "~ 25 % of |ω|)."), ""]
    lines += _md(["reading", "fit", "n", *RATIO_PARAMS, "z", "z (1st order)"],
                 bias_rows(results)) + [""]
    lines += ["#### Scatter and noise-free cost (the paper's Table 3)", "",
              ("Scatter: sample standard deviation over the draws, relative. Noise-free: the "
              "largest relative error of the five ratios on noise-free data with the same "
              "reading (Table 3 reports < 1e-8 relative for its ratios); `pso` the swarm's, "
              "`exact` the minimiser's, free of the swarm's convergence; the last column is "
              "what the reading changes against the literal one (its stencil truncation and "
              "smoothing error; the rest, ~1e-6 on Ixy/Ixx, is the torque model's floor on "
              "this window, the same for every reading)."), ""]
    lines += _md(["reading", *(f"{p} scatter" for p in RATIO_PARAMS), "noise-free (pso)",
                  "noise-free (exact)", "noise-free change vs literal (exact)"],
                 cost_rows(results)) + [""]
    return lines


def fig10_readings_figure(results):
    """Fig. 10 for the literal and the matching reading: relative errors in % (no offset
    notation), histogram as a probability density, fitted normal, truth, mean, 68 % interval
    and the EIV prediction."""
    panels = [(name, results["samples"][name]) for name in ("literal", results["match"])
              if name in results["samples"]]
    fig = plt.figure(figsize=(15.5, 3.4 * len(panels)), layout="constrained")
    subfigs = np.atleast_1d(fig.subfigures(len(panels), 1))
    handles = None
    for sf, (name, smp) in zip(subfigs, panels):
        row = results["readings"][smp["row"]]
        E = np.asarray(smp["errors"], dtype=float)
        axes = sf.subplots(1, 5)
        for j, p in enumerate(RATIO_PARAMS):
            ax = axes[j]
            t = abs(results["truth"][p])
            x = 100.0 * E[:, j] / t
            ax.hist(x, bins=max(5, int(np.sqrt(x.size)) + 1), density=True, color="tab:blue",
                    alpha=0.6, label="draws")
            mu, sd = float(np.mean(x)), float(np.std(x, ddof=1)) if x.size > 1 else 0.0
            lo, hi = np.percentile(x, [16, 84])
            ax.axvspan(lo, hi, color="gold", alpha=0.3, label="68 % interval")
            if sd > 0:
                g = np.linspace(mu - 4 * sd, mu + 4 * sd, 200)
                ax.plot(g, np.exp(-0.5 * ((g - mu) / sd) ** 2) / (sd * np.sqrt(2 * np.pi)),
                        "r-", lw=1.2, label="fitted normal")
            ax.axvline(mu, color="k", ls="--", lw=1.0, label="mean")
            pr = row.get("prediction")
            if pr is not None:
                ax.axvline(100.0 * pr["relative"][j], color="purple", ls=":", lw=1.5,
                           label="EIV prediction")
            half = 4.0 * max(sd, 1e-12)
            if abs(mu) <= 6.0 * max(sd, 1e-12):  # the truth fits beside the draws
                ax.axvline(0.0, color="green", lw=1.5, label="truth")
            else:  # keep the distribution readable; say where the truth is
                ax.set_xlim(mu - half, mu + half)
                ax.axvline(np.nan, color="green", lw=1.5, label="truth")
                right = mu < 0
                ax.set_ylim(0.0, 1.4 * ax.get_ylim()[1])  # headroom for the note
                note = f"truth (0 %) {abs(mu) / sd:.0f} sd " + ("\u2192" if right else "\u2190")
                ax.text(0.97 if right else 0.03, 0.93, note, transform=ax.transAxes,
                        ha="right" if right else "left", va="center", fontsize=7,
                        color="green")
            ax.ticklabel_format(axis="both", style="plain", useOffset=False)
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.tick_params(labelsize=7)
            ax.set_xlabel(f"{_TEX[p]}: relative error (%)", fontsize=8)
            if j == 0:
                ax.set_ylabel("probability density (1/%)", fontsize=8)
            ax.set_title(f"{_TEX[p]}\nmean {mu:.3g} %, sd {sd:.2g} %", fontsize=8)
        fit = "PSO" if smp["search"] == "pso" else "exact minimiser"
        sf.suptitle(f"{name}: {row['label']} ({fit}, {E.shape[0]} draws)", fontsize=9,
                    fontweight="bold", x=0.01, ha="left")
        handles = handles or axes[-1].get_legend_handles_labels()
    fig.legend(*handles, fontsize=7, loc="outside lower center", ncol=len(handles[0]),
               frameon=False)
    fig.suptitle("Fig. 10 (rubble pile, baseline noise): the paper's estimator read literally "
                 "and read to match its claim", fontsize=10)
    return fig


def _csv_rows(results) -> list:
    rows = []
    for r in results["readings"]:
        pr = r.get("prediction")
        for kind, e in r["estimators"].items():
            for i, p in enumerate(RATIO_PARAMS):
                s = e["stats"][p]
                rows.append([r["configuration"], r["reading"], r["angular_velocity_law"],
                             e["estimator"], kind, p, s["n"], e["n_untrusted"], s["truth"],
                             s["bias"], s["bias_se"], s["scatter"], s["rms"], s["rms_se"],
                             s["bias_rel"], s["rms_rel"],
                             None if pr is None else pr["bias"][i],
                             None if pr is None else pr["first_order"][i],
                             None if pr is None or kind != r["source"] else pr["z"][i],
                             (r.get("noise_free") or {}).get(kind, {}).get(p),
                             (r.get("verdicts") or {}).get("of-Ixx", "")])
    return rows


CSV_HEADER = ("configuration", "reading", "angular_velocity_law", "estimator", "fit",
              "parameter", "n", "n_untrusted", "truth", "bias", "bias_se", "scatter", "rms",
              "rms_se", "bias_rel", "rms_rel", "eiv_predicted_bias", "eiv_first_order",
              "eiv_z", "noise_free_error", "verdict_of_Ixx")


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, np.integer):
        return int(v)
    return v


def write_fig10_report(results, out_dir) -> dict:
    """Write the study's files (module docstring) into ``out_dir``; return their paths and
    the Markdown lines (``lines``) for another report to include."""
    from .figures import save_figure

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig = save_figure(fig10_readings_figure(results), out / "fig10-readings")
    lines = readings_markdown(results, figure=fig[0].name)
    (out / "fig10-readings.md").write_text("\n".join(
        ["# The paper's Fig. 10, read every way its text allows (issue 21)", ""] + lines))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_HEADER)
    for r in _csv_rows(results):
        w.writerow(["" if x is None else (f"{x:.6g}" if isinstance(x, float) else x)
                    for x in r])
    (out / "fig10-readings.csv").write_text(buf.getvalue())
    (out / "fig10-readings.json").write_text(json.dumps(_jsonable(results), indent=1,
                                                        sort_keys=True) + "\n")
    return {"report": out / "fig10-readings.md", "csv": out / "fig10-readings.csv",
            "json": out / "fig10-readings.json", "figures": fig, "lines": lines}
