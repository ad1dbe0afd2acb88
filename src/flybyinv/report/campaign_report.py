"""Report folder of a noise campaign: Markdown + CSV tables and PNG + PDF figures.

``write_campaign_report(summary, out_dir)`` writes

* ``report.md`` — the campaign, the estimator comparison at baseline, the required-accuracy map
  and its Monte Carlo confirmation, the Section 3.3 statements next to the measured numbers,
  links to the figures;
* ``comparison.csv`` (every configuration), ``accuracy.csv``, ``confirmation.csv``,
  ``statuses.csv``, ``warnings.csv`` — only numbers the seeds determine (two runs of one
  campaign give byte-identical files);
* ``timings.csv`` / ``timings.md`` — wall times, kept apart because they vary;
* ``fig10-*.png/pdf``, ``fig11-*``, ``fig12-*``, ``calibration-*``, ``accuracy-*``.

Reports never mix: a report written into a used folder removes the figures the previous report
listed in its ``report.md`` and does not write again (another store's scenarios); files no
report wrote are left alone. The old ``report.md`` goes first and the new one is written last,
so an interrupted report leaves no ``report.md`` describing files that are not its own.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from ..campaign.analysis import PAPER_STATEMENTS
from ..campaign.store import OFFSET_PARAMS, RATIO_PARAMS

STAT_COLS = ("n", "n_untrusted", "truth", "bias", "scatter", "rms", "rms_relative", "sigma",
             "scatter_over_sigma", "crb", "rms_over_crb", "rms_all", "median_abs_all")


def fmt(v) -> str:
    """Deterministic text of a table value (4 significant digits; blank for None)."""
    if v is None:
        return ""
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, float) and not np.isfinite(v):
        return "inf" if v > 0 else "nan"
    return f"{float(v):.4g}"


def _csv(path: Path, header, rows) -> Path:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([fmt(x) if not isinstance(x, str) else x for x in r])
    path.write_text(buf.getvalue())
    return path


def _md(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(fmt(x) if not isinstance(x, str) else x for x in r)
                     + " |")
    return "\n".join(lines)


def _scen(summary, s):
    return Path(summary.campaign["scenarios"][s]).stem


def _conf_name(summary, s, c):
    for r in summary.configurations:
        if r["scenario_index"] == s and r["configuration_index"] == c:
            return r["configuration"]
    return str(c)


def comparison_rows(summary, configuration=None) -> list:
    rows = []
    for st in summary.stats:
        s, c = st["scenario_index"], st["configuration_index"]
        name = _conf_name(summary, s, c)
        if configuration is not None and name != configuration:
            continue
        rows.append([_scen(summary, s), name, st["estimator"], st["parameter"],
                     *[st[k] for k in STAT_COLS]])
    return rows


def _panels(summary, s, family, sweeps):
    """Heatmap panels (estimator, level label, sources, matrix of RMS errors)."""
    params = RATIO_PARAMS if family == "inertia" else OFFSET_PARAMS
    relative = family == "inertia"
    panels = []
    for e in summary.estimators(family):
        groups: dict = {}
        for r in summary.configurations:
            if r["scenario_index"] != s or r["sweep"] not in sweeps:
                continue
            label = (f"{r['sweep']} x{fmt(r['factor'])}" if r["factor"] is not None and
                     r["configuration"].split(":")[-1].find("@") < 0 else
                     f"{r['sweep']} (levels)")
            groups.setdefault(label, []).append(r)
        for label, confs in groups.items():
            sources = [r["source"] for r in confs]
            m = np.full((len(sources), len(params)), np.nan)
            for i, r in enumerate(confs):
                for j, p in enumerate(params):
                    v = _all(summary.stat(s, r["configuration_index"], e["name"], p),
                             relative)
                    if v is not None:
                        m[i, j] = v
            if np.isfinite(m).any():
                panels.append((e["name"], label, sources, m))
    return panels


def _all(st, relative: bool, key: str = "rms_all"):
    """RMS (or ``key``) error over every draw (the paper's statistic), relative to |truth| if
    asked."""
    if not st or st[key] is None:
        return None
    if not relative:
        return st[key]
    t = abs(st["truth"])
    return st[key] / t if t > 1e-9 else None


def _one_source_sweeps(summary, s, prefix):
    names = []
    for r in summary.configurations:
        if r["scenario_index"] == s and r["sweep"] and r["sweep"] not in names:
            others = [x for x in ("position", "velocity", "attitude", "angular_velocity")
                      if x != r["source"]]
            if all(r[f"noise_{x}"] == 0 for x in others):
                names.append(r["sweep"])
    pref = [n for n in names if n.startswith(prefix)]
    return pref or names


def write_campaign_report(summary, out_dir) -> dict:
    """Write the report folder (see the module docstring); return the written paths."""
    from .campaign_figures import (
        accuracy_figure,
        calibration_figure,
        histogram_figure,
        sensitivity_figure,
    )
    from .figures import save_figure

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"report folder {out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    previous = previous_figures(out)
    (out / "report.md").unlink(missing_ok=True)  # the old report is no longer whole
    paths: dict = {}
    head = ["scenario", "configuration", "estimator", "parameter", *STAT_COLS]
    paths["comparison"] = _csv(out / "comparison.csv", head, comparison_rows(summary))
    acc_head = ["scenario", "family", "estimator", "source", "target", "required_factor",
                "flag", "required_level", "baseline_level", "efficiency"]
    acc_rows = [[_scen(summary, a["scenario_index"]), a["family"], a["estimator"], a["source"],
                 a["target"], a["factor"], a["flag"], a["level"], a["baseline_level"],
                 a["efficiency"]] for a in summary.accuracy]
    paths["accuracy"] = _csv(out / "accuracy.csv", acc_head, acc_rows)
    conf_head = ["scenario", "configuration", "estimator", "parameter", "n", "rms",
                 "predicted", "rms_over_predicted", "sampling_uncertainty"]
    conf_rows = [[_scen(summary, r["scenario_index"]), r["configuration"], r["estimator"],
                  r["parameter"], r["n"], r["rms"], r["predicted"], r["ratio"],
                  r["ratio_uncertainty"]] for r in summary.confirmation]
    paths["confirmation"] = _csv(out / "confirmation.csv", conf_head, conf_rows)
    st_rows = [[_scen(summary, r["scenario_index"]),
                _conf_name(summary, r["scenario_index"], r["configuration_index"]),
                r["estimator"], r["status"], r["count"], r["message"]] for r in summary.statuses]
    paths["statuses"] = _csv(out / "statuses.csv", ["scenario", "configuration", "estimator",
                                                    "status", "count", "message"], st_rows)
    w_rows = [[_scen(summary, r["scenario_index"]),
               _conf_name(summary, r["scenario_index"], r["configuration_index"]),
               r["estimator"], r["count"], r["warning"]] for r in summary.warnings]
    paths["warnings"] = _csv(out / "warnings.csv", ["scenario", "configuration", "estimator",
                                                    "count", "warning"], w_rows)
    t_rows = [[_scen(summary, r["scenario_index"]),
               _conf_name(summary, r["scenario_index"], r["configuration_index"]),
               r["estimator"], r["n"], r["mean_s"], r["total_s"]] for r in summary.timings]
    t_head = ["scenario", "configuration", "estimator", "fits", "mean_s", "total_s"]
    paths["timings"] = _csv(out / "timings.csv", t_head, t_rows)
    (out / "timings.md").write_text("# Wall times (vary between runs)\n\n" +
                                    _md(t_head, t_rows) + "\n")
    figs, lines = [], _header(summary)
    for s in range(len(summary.campaign["scenarios"])):
        scen = _scen(summary, s)
        base = summary.config(s, "baseline")
        if base is not None:
            c = base["configuration_index"]
            for fam, params in (("inertia", RATIO_PARAMS), ("offset", OFFSET_PARAMS)):
                if not summary.estimators("com_offset" if fam == "offset" else fam):
                    continue  # e.g. an inertia-only campaign
                f = histogram_figure(summary, s, c, params, f"Fig. 10 ({fam}) — {scen}, "
                                     f"baseline noise, {summary.campaign['draws']} draws")
                figs.append(save_figure(f, out / f"fig10-{scen}-{fam}"))
            figs.append(save_figure(calibration_figure(
                summary, s, c, f"Calibration — {scen}, baseline"), out / f"calibration-{scen}"))
        for fig_id, fam, prefix, label in (("fig11", "inertia", "fig11", "relative RMS error"),
                                           ("fig12", "com_offset", "fig12", "RMS error (m)")):
            panels = _panels(summary, s, fam, _one_source_sweeps(summary, s, prefix))
            if panels:
                params = RATIO_PARAMS if fam == "inertia" else OFFSET_PARAMS
                f = sensitivity_figure(panels, params, f"{'Fig. 11' if fam == 'inertia' else 'Fig. 12'}"
                                       f" — {scen}: noise in one source at a time", label)
                figs.append(save_figure(f, out / f"{fig_id}-{scen}"))
        if summary.scan:
            figs.append(save_figure(accuracy_figure(
                summary, s, f"Required accuracy — {scen}"), out / f"accuracy-{scen}"))
        lines += _scenario_section(summary, s, scen, base)
    lines += ["## Figures", ""] + [f"* [{p[0].name}]({p[0].name}) ([pdf]({p[1].name}))"
                                   for p in figs] + [""]
    lines += [("Tables: `comparison.csv` (every configuration), `accuracy.csv`, "
              "`confirmation.csv`, `statuses.csv`, `warnings.csv`; wall times in "
              "`timings.md` / `timings.csv` (they vary between runs; nothing else does)."), ""]
    paths["figures"] = [p for pair in figs for p in pair]
    for name in sorted(previous - {p.name for p in paths["figures"]}):
        (out / name).unlink(missing_ok=True)
    paths["report"] = out / "report.md"
    paths["report"].write_text("\n".join(lines))  # last: the folder is one whole report
    return paths


def previous_figures(out: Path) -> set:
    """Figure files (PNG, PDF, in ``out`` itself) that the ``report.md`` in ``out`` links."""
    import re

    try:
        text = (out / "report.md").read_text(errors="replace")
    except OSError:
        return set()
    return {m for m in re.findall(r"\]\(([^()/\\]+\.(?:png|pdf))\)", text)}


def _header(summary) -> list:
    c = summary.campaign
    m = summary.meta
    return [f"# Campaign `{c['name']}`", "", c.get("description", ""), "",
            (f"Store `{Path(summary.store).name}`: definition {m['campaign_digest']}, flybyinv "
            f"{m['flybyinv_version']}, seed {c['seed']}, {c['draws']} draws per configuration, "
            f"{len(c['configurations'])} configurations, estimators "
            f"{', '.join(e['name'] for e in c['estimators'])}."), "",
            ("Errors are `estimate - truth` (ratios dimensionless, offsets in m); statistics use "
            "the draws the estimator trusted (status > 0; `n_untrusted` counts the others). "
            "`scatter_over_sigma`: sample standard deviation over the RMS formal 1-sigma "
            "(1 = honest error bars; sampling uncertainty about 1/sqrt(2n)). `crb`: "
            "Cramér–Rao 1-sigma of the same tracking (blank when a source is noise-free)."), ""]


def _scenario_section(summary, s, scen, base) -> list:
    lines = [f"## Scenario `{scen}`", ""]
    head = ["estimator", "parameter", "n", "untrusted", "bias", "scatter", "rms",
            "rms_relative", "sigma", "scatter/sigma", "crb", "rms/crb", "rms (all draws)"]
    if base is not None:
        rows = [[r[2], r[3], r[4], r[5], r[7], r[8], r[9], r[10], r[11], r[12], r[13], r[14],
                 r[15]]
                for r in comparison_rows(summary, "baseline") if r[0] == scen]
        lines += ["### Estimator comparison at baseline noise (same draws)", "",
                  _md(head, rows), ""]
    acc = [a for a in summary.accuracy if a["scenario_index"] == s]
    if acc:
        tgt = summary.campaign["accuracy"]
        lines += ["### Required-accuracy map", "",
                  (f"Noise level of one source (others at baseline) at which the largest 1-sigma "
                  f"reaches the target (ratios {fmt(tgt['ratios'])}, offset {fmt(tgt['offset'])}"
                  " m per axis): Cramér–Rao scan, and for each estimator the scan times its "
                  "measured RMS/CRB at baseline (`efficiency`). `<`: not reached within the "
                  "scan (other sources set the floor); `>`: reached everywhere in the scan."), "",
                  _md(["family", "estimator", "source", "required level", "x baseline",
                       "efficiency"],
                      [[a["family"], a["estimator"], a["source"],
                        f"{a['flag']}{fmt(a['level'])}", f"{a['flag']}{fmt(a['factor'])}",
                        a["efficiency"]] for a in acc]), ""]
    conf = [r for r in summary.confirmation if r["scenario_index"] == s]
    if conf:
        worst = max(conf, key=lambda r: abs(np.log(r["ratio"])) if r["ratio"] else 0)
        lines += [(f"Monte Carlo confirmation ({len(conf)} points, `confirmation.csv`): "
                  f"measured RMS / predicted from {fmt(min(r['ratio'] for r in conf if r['ratio']))}"
                  f" to {fmt(max(r['ratio'] for r in conf if r['ratio']))} (worst: "
                  f"{worst['estimator']} {worst['parameter']} in {worst['configuration']}); "
                  f"sampling uncertainty ±{fmt(worst['ratio_uncertainty'])}."), ""]
    if base is not None:
        lines += section33_lines(summary, s, base)
    return lines


def _best(summary, s, c, family, params):
    best = None
    for e in summary.estimators(family):
        vals = [summary.stat(s, c, e["name"], p) for p in params]
        if any(v is None or v["rms"] is None for v in vals):
            continue
        score = max(v["rms"] for v in vals)
        if best is None or score < best[1]:
            best = (e["name"], score, vals)
    return best


def section33_lines(summary, s, base) -> list:
    """The paper's Section 3.3 statements next to what this store measured."""
    c = base["configuration_index"]
    lines = ["### Section 3.3: the paper's statements and what this campaign measured", "",
             ("Measured: RMS error over every draw (as the paper reports them, including draws "
             "the estimator flagged as untrusted), relative to |truth| for the ratios."), ""]
    rows = []
    diag = RATIO_PARAMS[:2]
    for e in summary.estimators("inertia"):
        vals = [_all(summary.stat(s, c, e["name"], p), True) for p in diag]
        if all(v is not None for v in vals):
            m = max(vals)
            verdict = "agrees" if 3e-4 <= m <= 3e-3 else (
                "better than the paper" if m < 3e-4 else "worse than the paper")
            rows.append([f"{e['name']}: diagonal ratios", PAPER_STATEMENTS["ratios"],
                         f"relative RMS {fmt(m)} ({fmt(100 * m)} %)", verdict])
    for e in summary.estimators("com_offset"):
        vals = [_all(summary.stat(s, c, e["name"], p), False) for p in OFFSET_PARAMS]
        if all(v is not None for v in vals):
            m = max(vals)
            rows.append([f"{e['name']}: offset", PAPER_STATEMENTS["offset"],
                         f"max RMS per axis {fmt(m)} m",
                         "agrees (exceeds 100 m)" if m > 100 else "disagrees: well below "
                         "the body's size"])
    sweeps = _one_source_sweeps(summary, s, "fig11")
    for e in summary.estimators("inertia"):
        per = {}
        for r in summary.configurations:
            if r["scenario_index"] == s and r["sweep"] in sweeps and r["factor"] == 1.0:
                vals = [_all(summary.stat(s, r["configuration_index"], e["name"], p), True,
                             "median_abs_all") for p in diag]
                if all(v is not None for v in vals):
                    per[r["source"]] = max(vals)
        if len(per) > 1:
            dom = max(per, key=per.get)
            rows.append([f"{e['name']}: dominant source", PAPER_STATEMENTS["dominant"],
                         "median relative error, one source at baseline: " +
                         ", ".join(f"{k} {fmt(v)}" for k, v in per.items()),
                         "agrees" if dom == "angular_velocity" else f"disagrees: {dom} "
                         "dominates"])
    for e in summary.estimators("com_offset"):
        per = {}
        for r in summary.configurations:
            if r["scenario_index"] == s and r["sweep"].startswith("fig12") and \
                    r["configuration"].find("@") >= 0:
                vals = [_all(summary.stat(s, r["configuration_index"], e["name"], p), False)
                        for p in OFFSET_PARAMS]
                if all(v is not None for v in vals):
                    per[r["configuration"]] = max(vals)
        if per:
            m = max(per.values())
            rows.append([f"{e['name']}: reduced levels", PAPER_STATEMENTS["reduced"],
                         ", ".join(f"{k} {fmt(v)} m" for k, v in per.items()),
                         "agrees (below 1 m)" if m < 1 else "disagrees: above 1 m"])
    if not rows:
        return []
    return lines + [_md(["quantity", "paper", "measured", "verdict"], rows), "",
                    ("Where we disagree with the paper, `docs/method-notes.md` (\"Noise "
                    "campaigns\") says why."), ""]


def _store_in(folder):
    """The full store in ``folder`` if present, else the small one, else None."""
    return next((p for p in (folder / "store-full.sqlite", folder / "store-small.sqlite")
                 if p.is_file()), None)


def fig10_readings_markdown(folder, link_base) -> list:
    """The Fig. 10 readings study (issue 21) in ``folder`` reported there; Markdown lines with
    the figure linked relative to ``link_base`` ([] when the study has not run)."""
    from ..studies.fig10 import fig10_results
    from .fig10_readings import readings_markdown, write_fig10_report

    store = _store_in(Path(folder))
    if store is None:
        return []
    results = fig10_results(store)
    paths = write_fig10_report(results, folder)
    link = paths["figures"][0].relative_to(Path(link_base))
    return (["### Fig. 10 read every way the paper allows (issue 21)", "",
             (f"Full tables: `{paths['report'].relative_to(Path(link_base))}` (CSV and JSON "
              "beside it)."), ""]
            + readings_markdown(results, figure=str(link)))


def section33_markdown(folder) -> list:
    """Report the Section 3.3 run in ``folder`` (full store if present, else the small one)
    into that folder, and the Fig. 10 readings study in ``folder/fig10-readings``; return
    Markdown lines for the reproduction report ([] when absent)."""
    from ..campaign.analysis import summarise

    folder = Path(folder)
    store = _store_in(folder)
    if store is None:
        return []
    summary = summarise(store)
    paths = write_campaign_report(summary, folder)
    c = summary.campaign
    lines = ["## Section 3.3: noisy observations (Monte Carlo)", "",
             (f"Campaign `{c['name']}`, {c['draws']} draws per configuration, seed {c['seed']}; "
             f"full report: `{paths['report'].relative_to(folder.parent)}` (Figs. 10–12, "
             "estimator comparison, calibration, required-accuracy map)."), ""]
    for s in range(len(c["scenarios"])):
        base = summary.config(s, "baseline")
        if base is not None:
            lines += section33_lines(summary, s, base)
    return lines + fig10_readings_markdown(folder / "fig10-readings", folder.parent)
