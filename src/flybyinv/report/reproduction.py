"""The reproduction report folder: ``report.md`` (Table 3 per case and window, with the paper's
published values beside ours), ``results.json`` and the figures of the paper's Figs. 2–9."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .. import __version__
from .._values import json_default, write_text_atomic
from ..body.mass_model import ratio_errors
from .campaign_report import section33_markdown
from .figures import convergence_figure, mass_distribution_figure, save_figure, shape_figure
from .tables import PAPER_TABLE3, PAPER_TEXT, table3_markdown

WINDOW_TITLES = {
    "paper": "the paper's window (first 40,000 s from the Table 2 state, beyond 3e8 m)",
    "perigee": "a 40,000 s window centred on perigee (3.8e7 m; not in the paper)",
}
PAPER_FIGURES = {
    ("paper-ellipsoid-uniform", "inertia"): "Fig. 2", ("paper-ellipsoid-uniform", "com"): "Fig. 3",
    ("paper-ellipsoid-radial", "inertia"): "Fig. 4", ("paper-ellipsoid-radial", "com"): "Fig. 5",
    ("paper-apophis-rubble-pile", "inertia"): "Fig. 8",
    ("paper-apophis-rubble-pile", "com"): "Fig. 9",
}
"""(case, family) -> the paper figure its paper-window convergence plot reproduces."""
PAPER_STATEMENT = {
    "paper-ellipsoid-uniform": "ratios < 1e-7; offset to ~1e-8 m (Sec. 3.1)",
    "paper-ellipsoid-radial": "— (Figs. 4–5, convergence only)",
    "paper-apophis-homogeneous": "≈ 7e-7; 4.3e-6 m (Table 3)",
    "paper-apophis-bilobed": "< 1e-8; 1.0e-6 m (Table 3)",
    "paper-apophis-rubble-pile": "≈ 2.5e-6; 1.6e-7 m (Table 3)",
}
"""The paper's largest ratio and offset errors per case, paper window (its radar-based shape)."""


def _paper_statement(name, window):
    if window != "paper":
        return "— (no perigee window in the paper)"
    return PAPER_STATEMENT.get(name, "—")


def max_ratio_error(est) -> float:
    """Largest ratio error of an estimate: relative, or absolute for zero true ratios."""
    return float(np.max(np.abs(ratio_errors(est.x, est.truth)[0])))


def _case(r, window):
    return {"label": r.label, "inertia": r.inertia[window], "com_offset": r.com_offset[window]}


def shape_description(r) -> str:
    """Which shape and interior a case's body uses, from its metadata."""
    meta = r.body.meta
    shape, density = meta.get("shape", "?"), meta.get("density", "?")
    n = r.body.n_points
    if shape == "apophis-like":
        ext = ""
        if r.shape_vertices is not None:
            e = np.ptp(np.asarray(r.shape_vertices), axis=0)
            ext = " " + " × ".join(f"{v:.0f}" for v in e) + " m,"
        return (f"the built-in Apophis-like bilobed shape ({ext.strip()} *not* the radar shape "
                f"model), {density} interior, {n} mass points")
    return f"{shape}, {density} interior, {n} mass points"


def _figures(results, figdir):
    figures, names = {}, {}
    for r in results:
        for window in r.inertia:
            for fam, est in (("inertia", r.inertia[window]), ("com", r.com_offset[window])):
                fig_no = PAPER_FIGURES.get((r.name, fam)) if window == "paper" else None
                what = "inertia ratios" if fam == "inertia" else "centre-of-mass offset"
                title = (f"{r.label}: {what}, {window} window"
                         + (f" (paper {fig_no})" if fig_no else ""))
                stem = (f"fig{fig_no.split()[-1]}-" if fig_no else "") + \
                    f"{r.name}-{window}-{fam}-convergence"
                key = f"{r.name}-{window}-{fam}"
                figures[key] = save_figure(convergence_figure(est, title), figdir / stem)
                names[key] = (fig_no, f"{r.label}, {what}, {window} window")
    apophis = [r for r in results if r.name.startswith("paper-apophis")]
    if apophis and apophis[0].shape_vertices is not None:
        homog = next((r for r in apophis if "homogeneous" in r.name), apophis[0])
        figures["shape"] = save_figure(shape_figure(
            homog.shape_vertices, homog.shape_faces, homog.body.com_offset,
            "Apophis-case shape with its reference point (red) and centre of mass (x) "
            "(paper Fig. 6)"), figdir / "fig6-shape")
        names["shape"] = ("Fig. 6", ("shape mesh; red dot = reference point (the paper's "
                          "geometric centre), cross = centre of mass of the homogeneous body"))
        figures["mass-distributions"] = save_figure(mass_distribution_figure(
            [(r.label, r.body) for r in apophis]), figdir / "fig7-mass-distributions")
        names["mass-distributions"] = ("Fig. 7", "mass distribution models")
    return figures, names


def _floors(results) -> list[str]:
    lines = ["## Floors the perigee window exposes", "",
             ("The paper's estimators carry three model errors that grow as the body approaches "
             "Earth. (1) The Euler residual evaluates the torque at the tracked reference point "
             "instead of the unknown centre of mass (a lever of |c| m at distance r). (2) Its "
             "torque is second degree (MacCullagh) and misses the third-degree torque of an "
             "asymmetric body. Both are of relative size ~(length)/r. (3) The offset fit assumes "
             "a Kepler orbit, but the body's quadrupole force moves its centre of mass off it. "
             "The first table gives the ratio error of the paper's procedure, of the same fit "
             "with the torque at the true centre of mass (a diagnostic, not the paper's "
             "procedure), and the offset error; the second, the torque-model errors themselves "
             "along each window (largest |τ_model − τ| over 201 states relative to the largest "
             "|τ|, τ the simulated "
             "degree-4 torque at the centre of mass)."), "",
             ("| case | window | ratio error, paper's procedure | ratio error, torque at true "
             "COM | offset error (m) |"), "|---|---|---|---|---|"]
    worse = []
    for r in results:
        for window in r.inertia:
            a, b = max_ratio_error(r.inertia[window]), max_ratio_error(r.inertia_true_arm[window])
            if r.name.startswith("paper-apophis"):
                worse.append(b > a)
            lines.append(f"| {r.label} | {window} | {a:.2e} | {b:.2e} | "
                         f"{float(np.max(np.abs(r.com_offset[window].errors))):.2e} |")
    models = next((list(r.torque_model_error[w]) for r in results
                   for w in r.torque_model_error), [])
    if models:
        lines += ["", "| case | window | " + " | ".join(f"torque error, {m}" for m in models)
                  + " |", "|---|---|" + "---|" * len(models)]
        for r in results:
            for window, errs in r.torque_model_error.items():
                lines.append(f"| {r.label} | {window} | "
                             + " | ".join(f"{errs[m]:.2e}" for m in models) + " |")
    lines += ["", _floor_reading(results, worse, models)]
    return lines


def _floor_reading(results, worse, models) -> str:
    """What the floors tables say, from their numbers (not a fixed text)."""
    ap = [r for r in results if r.name.startswith("paper-apophis") and r.torque_model_error]
    text = ("How to read them. Moving the torque to the true centre of mass makes the ratio error "
            f"larger in {sum(worse)} of the {len(worse)} Apophis rows. ")
    if ap and len(models) == 3:
        ref, com, com3 = models
        cancel = [r for r in ap if all(e[ref] < e[com] for e in r.torque_model_error.values())]
        hi3 = max(e[com3] for r in ap for e in r.torque_model_error.values())
        names = ", ".join(f"{r.label} (|c| = {np.linalg.norm(r.body.com_offset):.1f} m)"
                          for r in cancel) or "none"
        text += (f"The torque-model table shows why: in {len(cancel)} of {len(ap)} Apophis "
                 f"cases ({names}) the second-degree torque at the reference point is *closer* "
                 "to the true torque, on both windows, than the same torque at the true centre "
                 "of mass — the lever error and the third-degree torque about the centre of mass "
                 "partly cancel — so removing the lever alone exposes the whole third-degree "
                 "error; where |c| is small the two torque models are within a few per cent and "
                 "the difference in ratio error is the PSO's. With the third-degree term added the model error falls to "
                 f"≤ {hi3:.0e}: the third-degree torque, not the lever, is the floor of the "
                 "paper's Euler residual. flybyinv's `linear` and `batch` estimators fit the third-degree "
                 "moments (README, \"Beyond the paper\").")
    return text


SETTING_WORDS = {
    "n_points": ("mass points per body", ""),
    "max_iter": ("PSO iterations", ""),
    "n_particles": ("PSO particles", ""),
    "window_length": ("paper window length", "s"),
    "seed": ("seed of every random stream", ""),
    "shape_file": ("shape model of the Apophis cases", ""),
    "shape_units": ("units of the shape file", ""),
    "shape_scale_to": ("shape scaled to this longest extent", "m"),
    "cases": ("cases", ""),
}
"""Reading of each :class:`~flybyinv.campaign.ReproduceSettings` field in the report."""


def settings_markdown(settings) -> list:
    """The run's settings as a Markdown table (setting, value, meaning), the version first;
    the full record stays in ``results.json``."""
    lines = ["| setting | value |", "|---|---|", f"| flybyinv version | {__version__} |"]
    for key, value in asdict(settings).items():
        words, unit = SETTING_WORDS.get(key, (key, ""))
        if value is None:
            shown = "built-in Apophis-like shape" if key == "shape_file" else "—"
        elif isinstance(value, (list, tuple)):
            shown = ", ".join(f"`{v}`" for v in value)
        elif isinstance(value, float) and value.is_integer():
            shown = f"{value:,.0f}"
        elif isinstance(value, int):
            shown = f"{value:,}" if key != "seed" else str(value)
        else:
            shown = f"`{value}`"
        unit = f" {unit}" if unit and value is not None else ""
        lines.append(f"| {words} (`{key}`) | {shown}{unit} |")
    return lines


def write_reproduction_report(results, settings, out_dir) -> dict:
    """Write the report of :func:`flybyinv.studies.reproduce` results; return the paths."""
    out = Path(out_dir)
    figures, fig_names = _figures(results, out / "figures")
    homog = next((r for r in results if r.name == "paper-apophis-homogeneous"), None)
    lines = ["# flybyinv reproduction of the paper's Section 3", "",
             *settings_markdown(settings), "",
             ("Every flybyinv number below is computed by this run from noise-free simulated "
             "observations (RK4 at 5 s, degree-4 mass-moment gravity) inverted with the paper's "
             "estimators: the Euler residual minimised by PSO (Sec. 2.4.1, prior-box start) for "
             "the inertia ratios, the Kepler fit minimised by PSO (Sec. 2.4.2) for the "
             "centre-of-mass offset. Errors: relative for the ratios (absolute, marked `abs`, "
             "for a true ratio that is zero), absolute (m) for the offset, as in the paper's "
             "Table 3. True values below 1e-15 in magnitude (zero but for rounding) print as "
             "`< 1e-15`."), "",
             ("**Which bodies.** The *paper* columns are the paper's published Table 3: its "
             "radar-derived Apophis shape with the homogeneous, bilobed and rubble-pile interiors "
             "of Sec. 3.2. The *flybyinv* columns are this run's bodies, named in each table's "
             "caption.")]
    if homog is not None and homog.body.meta.get("shape") == "apophis-like":
        t = homog.body.normalised_ratios
        lines[-1] += (" The default run uses the built-in Apophis-like shape, which is **not** "
                      f"the radar shape: its homogeneous true ratios (Iyy/Ixx {t[0]:.3f}, "
                      f"Izz/Ixx {t[1]:.3f}) differ from the paper's (1.298, 1.363), so compare "
                      "the errors, not the values; `flybyinv reproduce --shape FILE --units km` "
                      "runs the Apophis cases on a real shape model.")
    lines += ["", "## Summary", "", ("| window | case | max ratio error | max offset error (m) "
              "| the paper: max ratio error; max offset error |"), "|---|---|---|---|---|"]
    for window in ("paper", "perigee"):
        for r in results:
            lines.append(f"| {window} | {r.label} | {max_ratio_error(r.inertia[window]):.2e} | "
                         f"{float(np.max(np.abs(r.com_offset[window].errors))):.2e} | "
                         f"{_paper_statement(r.name, window)} |")
    for window in ("paper", "perigee"):
        lines += ["", f"## Table 3 layout, {WINDOW_TITLES[window]}", ""]
        for r in results:
            paper = PAPER_TABLE3.get(r.name) if window == "paper" else None
            note = ("" if paper is not None or window != "paper"
                    else f" Paper: {PAPER_TEXT.get(r.name, 'not in the paper')}.")
            cap = (f"**{r.label}, {window} window.** flybyinv: {shape_description(r)}."
                   + (" Paper: Table 3 (radar-derived shape)." if paper is not None else note))
            lines.append(table3_markdown(_case(r, window), cap, paper))
    lines += ["## Run details", "", ("| case | window | window (s) | PSO iterations (inertia / "
              "offset) | wall time (s) (inertia / offset) |"), "|---|---|---|---|---|"]
    for r in results:
        for window in r.inertia:
            w = r.windows[window]
            lines.append(f"| {r.label} | {window} | {w[0]:.0f} – {w[1]:.0f} | "
                         f"{r.inertia[window].nit} / {r.com_offset[window].nit} | "
                         f"{r.inertia[window].wall_time:.1f} / "
                         f"{r.com_offset[window].wall_time:.1f} |")
    lines += [""] + _floors(results) + ["", *section33_markdown(out / "section-3.3")]
    lines += ["", "## Figures", "",
                                        ("PNG and PDF of each; convergence plots have a log "
                                        "|error| panel under each parameter."), ""]
    for key, paths in sorted(figures.items(), key=lambda kv: _fig_order(fig_names[kv[0]][0])):
        fig_no, what = fig_names[key]
        lines.append(f"- **{'paper ' + fig_no if fig_no else 'not in the paper'}**: {what} — "
                     f"`{paths[0].relative_to(out)}`")
    report = out / "report.md"
    write_text_atomic(report, "\n".join(lines) + "\n")
    payload = {"flybyinv_version": __version__, "settings": asdict(settings),
               "cases": [r.to_dict() for r in results]}
    results_path = out / "results.json"
    write_text_atomic(results_path, json.dumps(payload, indent=1, default=json_default))
    return {"report": report, "results": results_path, "figures": figures}


def _fig_order(fig_no):
    return (0, int(fig_no.split()[-1])) if fig_no else (1, 0)
