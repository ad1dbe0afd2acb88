"""Report of the mass-change study (:mod:`flybyinv.studies.change`): Markdown and
figures (PNG + PDF) from its result; never recomputes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..studies.change_ramses import PLANS
from .figures import save_figure


def _g(x):
    return f"{x:.3g}"


def markdown(result) -> str:
    m = result["map"]
    rows = m["rows"]
    sl = m["slide"]
    lines = [
        f"# Detecting a change in the mass distribution: {result['scenario']}",
        "",
        (f"Perigee at t = {m['t_perigee_s']:.0f} s; {m['attitude_samples']} attitude and "
        f"{m['radar_samples']} radar samples on the passes {m['passes_s']} s. Body mass "
        f"{m['total_mass_kg']:.4g} kg, Ixx {m['Ixx_kg_m2']:.4g} kg m^2."),
        (f"Slide: from {np.round(sl['start_m'], 1).tolist()} m (B) by "
        f"{np.round(sl['displacement_m'], 1).tolist()} m (|d| = "
        f"{np.linalg.norm(sl['displacement_m']):.0f} m, along the surface toward the waist)."),
        "",
        ("5-sigma thresholds from the Cramér–Rao bound (orbit known; the other parameters "
        "marginalised). 'directed': a slide of this geometry, unknown mass, 5 sigma; 'omnibus':"
        " an unknown change (6-dof LR at the 5-sigma false-alarm p = 5.7e-7, 90 % power); "
        "'dc': the centre-of-mass jump seen by the radar."),
        "",
        ("| t_c - perigee (h) | noise x | max dI/Ixx (5 sigma) | slide mass, directed (kg) | "
        "omnibus (kg) | dc along slide (m) | slide mass from dc (kg) |"),
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['t_c_after_perigee_h']:g} | {r['noise_factor']:g} | "
                     f"{_g(max(r['dI_over_Ixx_5sigma'].values()))} | "
                     f"{_g(r['slide_mass_5sigma_kg'])} | {_g(r['slide_mass_omnibus_kg'])} | "
                     f"{_g(r['dc_along_slide_5sigma_m'])} | "
                     f"{_g(r['slide_mass_from_dc_5sigma_kg'])} |")
    mc = result.get("monte_carlo")
    if mc:
        n, s = mc["null"], mc["slide"]
        fa = ", ".join(f"{a}: {v['rate']:.3f} +- {v['sigma']:.3f}"
                       for a, v in n["false_alarm"].items())
        lines += ["", (f"## Monte Carlo at t_c = perigee + {mc['t_c_after_perigee_h']:g} h "
                      f"(seed {mc['seed']})"), "",
                  (f"No change, {n['draws']} draws: mean LR {n['lr_mean']:.2f} (chi2(6): 6), "
                  f"KS p = {n['ks_pvalue_chi2_6']:.2g}; false-alarm rates (nominal: rate) "
                  f"{fa}; directed z mean {n['z_mean']:.2f}, sd {n['z_std']:.2f} (N(0, 1))."),
                  (f"Slide of {mc['slide_mass_kg']:.3g} kg (the directed 5-sigma), {s['draws']} "
                  f"draws: z mean {s['z_mean']:.2f} sd {s['z_std']:.2f} (expected 5, 1); "
                  f"detected (z > 3) in {100 * s['detected_z_gt_3']:.0f} %, by the omnibus LR "
                  f"at p = 1e-3 in {100 * s['detected_lr_p_1e-3']:.0f} %.")]
        if "bayes_factor" in n:
            lines += ["", ("Bayes factor B10 of \"change\" (dI/Ixx ~ N(0, tau^2) per "
                           "component) over \"no change\" (Laplace = Savage–Dickey), the "
                           "draws' median ln B10 and the fraction with B10 > 100 (binomial "
                           "1-sigma):"), "",
                      ("| tau | no change: median ln B10 | B10 > 100 | slide: median ln B10 |"
                       " B10 > 100 |"), "|---|---|---|---|---|"]
            for tau, bn in n["bayes_factor"]["by_prior"].items():
                bs = s["bayes_factor"]["by_prior"][tau]
                lines.append(f"| {tau} | {bn['median_ln_B10']:.1f} | "
                             f"{bn['B10_gt_100']['fraction']:.2f} +- "
                             f"{bn['B10_gt_100']['sigma']:.2f} | {bs['median_ln_B10']:.1f} | "
                             f"{bs['B10_gt_100']['fraction']:.2f} +- "
                             f"{bs['B10_gt_100']['sigma']:.2f} |")
    return "\n".join(lines) + "\n"


def figures(result, out) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = result["map"]["rows"]
    ks = sorted({r["noise_factor"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for k in ks:
        rr = [r for r in rows if r["noise_factor"] == k]
        h = [r["t_c_after_perigee_h"] for r in rr]
        axes[0].semilogy(h, [r["slide_mass_5sigma_kg"] for r in rr], "o-", label=f"noise x{k:g}")
        axes[1].semilogy(h, [r["slide_mass_from_dc_5sigma_kg"] for r in rr], "s--",
                         label=f"noise x{k:g}")
    axes[0].set_title("slide mass at 5 sigma from the attitude (dI)")
    axes[1].set_title("slide mass at 5 sigma from the radar (dc)")
    for ax in axes:
        _mass_axes(ax, "mass moved 100 m (kg)", 7)
    return _save(fig, out, "change_map")


def _mass_axes(ax, ylabel: str, fontsize: int) -> None:
    """Labels, grid and legend of a detectable-mass-against-t_c panel."""
    ax.set_xlabel("t_c - perigee (h)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=fontsize)


def _save(fig, out, name: str):
    """``out/name.png`` and ``.pdf`` (:func:`~.figures.save_figure`); the figure is closed."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    paths = save_figure(fig, Path(out) / name)
    plt.close(fig)
    return paths


def write_change_report(result, out) -> None:
    out = Path(out)
    text = markdown(result)
    if "ramses" in result:
        text += "\n" + ramses_markdown(result["ramses"])
        ramses_figure(result["ramses"], out)
    (out / "change.md").write_text(text)
    figures(result, out)


# ---- the ground + Ramses map (flybyinv.studies.change_ramses)

def _mass(x):
    return "untestable" if x is None else f"{x:.3g}"


def ramses_markdown(result) -> str:
    """The ground + Ramses map as Markdown."""
    r = result
    ra = r["ramses"]
    lines = ["## Ground + Ramses", "", r["assumptions"], "",
             (f"Ramses: {ra['images']} images on [{ra['first_s']:.0f}, {ra['last_s']:.0f}] s "
              f"(perigee at {r['t_perigee_s']:.0f} s), median {ra['landmarks_per_image_median']:.0f}"
              f" landmarks an image; attitude 1-sigma of one image {ra['attitude_sigma_per_image_rad_median']:.2g}"
              f" rad (worst axis, median; best axis {ra['attitude_sigma_per_image_best_axis_rad_median']:.2g} rad)."),
             "", (f"Slide mass (kg) moved {r['slide_displacement_m']:.0f} m at 5 sigma: directed "
                  "(known geometry) / omnibus (unknown change, 6-dof LR at p = 5.7e-7, 90 % "
                  "power); 'untestable': fewer than 2 samples on one side of t_c."), "",
             "| t_c - perigee (h) | " + " | ".join(PLANS) + " |",
             "|---|" + "---|" * len(PLANS)]
    by = {}
    for x in r["rows"]:
        by.setdefault(x["t_c_after_perigee_h"], {})[x["plan"]] = x
    for h, d in by.items():
        cells = [f"{_mass(d[p]['slide_mass_5sigma_kg'])} / {_mass(d[p]['slide_mass_omnibus_kg'])}"
                 if d[p]["testable"] else "untestable" for p in PLANS]
        lines.append(f"| {h:+g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def ramses_figure(result, out):
    """``change_map_ramses.png/.pdf``: directed 5-sigma slide mass against ``t_c``."""

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for plan, style, kw in zip(PLANS, ("o-", "s:", "^--"),
                               ({"ms": 10, "mfc": "none", "lw": 3, "alpha": 0.6}, {}, {})):
        rr = [x for x in result["rows"] if x["plan"] == plan and x["testable"]]
        ax.semilogy([x["t_c_after_perigee_h"] for x in rr],
                    [x["slide_mass_5sigma_kg"] for x in rr], style, label=plan, **kw)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_title("smallest detectable slide (directed, Cramér–Rao)")
    _mass_axes(ax, f"mass moved {result['slide_displacement_m']:.0f} m at 5 sigma (kg)", 8)
    return _save(fig, out, "change_map_ramses")
