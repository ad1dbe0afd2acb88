"""Report of the 2029 study (:func:`flybyinv.studies.study2029.run_study`): figures (PNG + PDF)
and a Markdown page whose every number is read from the study's results dict (``study.json``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._values import write_text_atomic
from .figures import plt, save_figure

_SPIN_LABELS = {"p_phi_ratio": r"$P_\phi$ after / before (SAM$\to$SAM)",
                "p_psi_ratio": r"$P_\psi$ after / before (SAM$\to$SAM)",
                "pole_shift_deg": "L pole shift (deg)", "energy_ratio_change": r"$\Delta(E/E_0)$"}


def spin_runs(spin: dict) -> dict:
    """``{label: sweep result}`` of the spin study's runs, in the report's order."""
    runs = {f"{k} ({'published uncertainties' if v['sampled'] else 'phases only'})": v
            for k, v in spin["sets"].items()}
    runs.update({f"{k} (published values, phases only)": v
                 for k, v in spin.get("phases_only", {}).items()})
    return runs


def spin_change_figure(spin: dict):
    """Histograms of the spin change per run: period ratios of the draws that stayed SAM, pole
    shift and E/E0 change of all draws."""
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.9))
    for label, res in spin_runs(spin).items():
        tab = res["table"]
        for k, (ax, key) in enumerate(zip(axes, _SPIN_LABELS)):
            vals = [v for v in tab[key] if v is not None]
            if vals:
                ax.hist(vals, bins=max(5, min(40, len(vals) // 10)), histtype="step", lw=1.3,
                        color=f"C{list(spin_runs(spin)).index(label)}",
                        label=f"{label}, {res['draws']} draws" if k == 0 else None)
    for ax, label in zip(axes, _SPIN_LABELS.values()):
        ax.set_xlabel(label)
    axes[0].set_ylabel("draws")
    fig.legend(loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


def bias_figure(inv: dict):
    """Offset bias (in matched-fit sigma, log scale) of each inversion model, per arc."""
    fig, ax = plt.subplots(figsize=(8, 3.8))
    arcs = list(inv["offset"])
    labels = [k for k in inv["offset"][arcs[0]] if k != "matched"]
    width = 0.8 / len(arcs)
    for j, arc in enumerate(arcs):
        vals = [max(np.abs(inv["offset"][arc][k]["bias_sigma"]).max(), 1e-3) for k in labels]
        ax.bar(np.arange(len(labels)) + j * width, vals, width, label=f"arc {arc} lunar pass")
    ax.set_xticks(np.arange(len(labels)) + width * (len(arcs) - 1) / 2, labels)
    ax.set_yscale("log")
    ax.set_ylabel("max |offset bias| (matched sigma)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _f(x, fmt=".3g"):
    return "—" if x is None else format(x, fmt)


def _vec(v, fmt=".3g"):
    return "(" + ", ".join(_f(x, fmt) for x in v) + ")"


def _med(sm: dict, fmt=".3g") -> str:
    if not sm.get("n"):
        return "—"
    sig = "" if sm.get("median_sigma") is None else f" ± {_f(sm['median_sigma'], fmt)}"
    return f"{_f(sm['median'], fmt)}{sig} ({_f(sm['p05'], fmt)}–{_f(sm['p95'], fmt)})"


def _frac(b: dict | None, n: int) -> str:
    if not b:
        return f"0/{n}"
    return f"{b['count']}/{b['n']} = {b['fraction']:.3f} ± {b['sigma']:.3f}"


def spin_markdown(spin: dict) -> list[str]:
    """The spin-change section (every number from the spin study's results)."""
    first = next(iter(spin["sets"].values()))
    st, m = first["start"], first["model"]
    lines = [(f"Model: point-mass Earth + {' + '.join(m['terms']) or 'nothing else'} on the "
              f"orbit and in the torque ({m['gravity']}; {m['body']}), {m['translation']} "
              f"translation, {m['integrator']}, GM {m['gm']:.10g} m³/s², scenario "
              f"`{m['scenario']}`. Start {st['epoch_tdb']} TDB "
              f"({-st['start_offset_s'] / 3600:.0f} h before the scenario epoch), perigee "
              f"{st['perigee_s'] / 3600:.2f} h later at {st['perigee_distance_m'] / 1e3:.3f} km. "
              f"Before = first {first['windows_s']['before'][1] / 60:.0f} min, after = "
              f"{(first['windows_s']['after'][0] - st['perigee_s']) / 3600:.0f}–"
              f"{(first['windows_s']['after'][1] - st['perigee_s']) / 3600:.0f} h after "
              "perigee (osculating means)."), "",
             ("Phases uniform in time along the free motion (body phase over one P_ψ, "
              "precession angle over 2π); the published parameters drawn from their published "
              "uncertainties where the set gives them, conditioned on the published E/E0. "
              "Periods are compared mode by mode: the P_φ and P_ψ ratios are of the draws that "
              "stayed SAM only; draws that went to LAM are counted (binomial σ) and their "
              "periods given in the LAM convention (P_ψ: rotation about the long axis a, P_φ: "
              "mean precession of a about L; Kaasalainen 2001, Pravec et al. 2005). Medians ± "
              "their sampling σ (order statistics), 5–95 % in brackets."), "",
             ("| run | sampled | SAM→SAM | SAM→LAM | P_φ ratio (SAM→SAM) | P_ψ ratio (SAM→SAM) "
              "| LAM P_φ (h) | LAM P_ψ (h) | pole shift (deg) | Δ(E/E0) |"),
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, s in spin_runs(spin).items():
        same = s["same_mode"].get("SAM", {})
        lam = s["mode_changed"].get("SAM->LAM", {})
        cells = [", ".join(s["sampled"]) or "—", _frac(s["modes"].get("SAM->SAM"), s["draws"]),
                 _frac(s["modes"].get("SAM->LAM"), s["draws"]),
                 _med(same.get("p_phi_ratio", {})), _med(same.get("p_psi_ratio", {})),
                 _med(lam.get("p_phi_after_h", {})), _med(lam.get("p_psi_after_h", {})),
                 _med(s["all_draws"]["pole_shift_deg"]),
                 _med(s["all_draws"]["energy_ratio_change"], ".2g")]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    other = [f"{label}: {k} {v['count']}" for label, s in spin_runs(spin).items()
             for k, v in s["modes"].items() if k not in ("SAM->SAM", "SAM->LAM")]
    if other:
        lines += ["", "Other outcomes (a mode changing inside the after window): "
                  + "; ".join(other) + "."]
    chk = spin.get("start_time_check")
    if chk:
        a, b = (-t / 3600 for t in chk["start_offsets_s"])
        lines += ["", (f"**Start-time check** (pravec2014, published uncertainties): starts "
                       f"{a:.0f} h and {b:.0f} h before the scenario epoch, {chk['draws'][0]} and "
                       f"{chk['draws'][1]} draws, independent seeds {chk['seeds'][0]} and "
                       f"{chk['seeds'][1]}; largest |z| = {chk['max_abs_z']:.2f} (z = difference "
                       "over the combined sampling σ)."), "",
                  f"| number | start −{a:.0f} h | start −{b:.0f} h | z |", "|---|---|---|---|"]
        for k, v in chk["numbers"].items():
            (va, vb), (sa, sb) = v["values"], v["sigmas"]
            lines.append(f"| {k} | {va:.4g} ± {sa:.2g} | {vb:.4g} ± {sb:.2g} | {v['z']:+.2f} |")
    lines += ["", f"Spin study wall time {spin['wall_time_s']:.0f} s.", "",
              "![spin change](spin_change.png)"]
    return lines


def report_markdown(r: dict) -> str:
    """The Markdown page (every number from ``r``)."""
    lines = [f"# Apophis 2029 study — `{r['scenario']}` (digest {r['scenario_digest']})", "",
             (f"flybyinv {r['flybyinv_version']}, seed {r['seed']}"
              f"{', quick run (small sizes)' if r['quick'] else ''}; total wall time "
              f"{r['wall_time_s']:.0f} s. All numbers are in `study.json`."), "",
             "## (a) Spin-state change over what is not known of the spin state", ""]
    lines += spin_markdown(r["spin_change"])
    lines += ["", "## (b) Inversion accuracy with Goldstone passes at baseline noise", ""]
    inv = r["inversion"]
    lines.append("Passes (s after the start): " + ", ".join(
        f"[{a:.0f}, {b:.0f}]" for a, b in inv["segments"]) + f"; arc *before* the lunar pass "
        f"{_vec(inv['arcs']['before'], '.0f')} s ({inv['samples']['before']} samples), *after* "
        f"{_vec(inv['arcs']['after'], '.0f')} s ({inv['samples']['after']} samples). True offset "
        f"{_vec(inv['truth']['com_offset_m'])} m.")
    lines += ["", "### Centre-of-mass offset (joint fit)", "",
              ("| arc | inversion model | error (m) | formal sigma (m) | bias vs matched "
               "(sigma) | status | warnings |"), "|---|---|---|---|---|---|---|"]
    for arc, res in inv["offset"].items():
        for label, e in res.items():
            lines.append(f"| {arc} | {label} | {_vec(e['error_m'])} | {_vec(e['sigma_m'])} | "
                         f"{_vec(e['bias_sigma'])} | {e['status']} | "
                         f"{', '.join(e['warnings']) or '—'} |")
    ratio = inv["offset_sigma_ratio_after_over_before"]
    lines += ["", (f"Does the second (lunar) encounter add information on the offset? Formal "
                   f"sigma after / before = {_vec(ratio)} (the added pass includes the lunar "
                   "encounter)."), "", "![offset bias](offset_bias.png)", "",
              "### Inertia ratios and degree-3 moments (batch attitude fit)", ""]
    se = inv.get("shape_model_error")
    if se:
        sig = dict(zip(se["prior"]["names"], se["prior"]["sigma"]))
        cs = se["contributions_sigma"]
        lines += [(f"Shape-model registration error (consider parameters, prior 1-sigma: scale "
                   f"{sig['scale']:.3g}, rotation {np.degrees(sig['theta_x']):.3g} deg per axis, "
                   f"offset {sig['d_x']:.3g} m per axis), arc {_vec(se['window'], '.0f')} s: "
                   f"formal sigma {_vec(se['formal_sigma'])} m, consider sigma "
                   f"{_vec(se['consider_sigma'])} m, total {_vec(se['total_sigma'])} m; from the "
                   f"scale {_vec(cs['scale'])} m, the rotation {_vec(cs['rotation'])} m, the "
                   f"offset {_vec(cs['offset'])} m (a registration offset is indistinguishable "
                   "from the centre-of-mass offset)."), ""]
    ine = inv["inertia"]
    if "skipped" in ine:
        lines.append(f"Skipped ({ine['skipped']}).")
    else:
        lines += [("Ratios [Iyy, Izz, Ixy, Ixz, Iyz] / Ixx, true "
                   f"{_vec(inv['truth']['ratios'], '.6g')}."), "",
                   ("| arc | model | error (sigma) | formal sigma | bias vs matched (sigma) | "
                    "status | warnings |"), "|---|---|---|---|---|---|---|"]
        for arc in ("before", "after"):
            for label, e in ine[arc].items():
                lines.append(f"| {arc} | {label} | {_vec(e['error_sigma'])} | "
                             f"{_vec(e['sigma'])} | {_vec(e['bias_sigma'])} | {e['status']} | "
                             f"{', '.join(e['warnings']) or '—'} |")
        lines += ["", ("Ratio formal sigma after / before the lunar pass: "
                       f"{_vec(ine['sigma_ratio_after_over_before'])}.")]
        for arc in ("before", "after"):
            m3 = ine[arc]["matched"]["moments3"]
            if m3:
                lines.append(f"Degree-3 moments ({arc}, seven observable coordinates of T3/Ixx): "
                             f"estimate {_vec(m3['coordinates_m'])} m, truth "
                             f"{_vec(m3['truth_m'])} m, sigma {_vec(m3['sigma_m'])} m, error "
                             f"{_vec(m3['error_sigma'])} sigma.")
    cal = inv.get("calibration")
    if cal:
        lines += ["", (f"### Calibration of the formal sigma ({cal['draws']} re-observations; "
                       f"std of a unit std ≈ {cal['std_of_unit_std']:.2f})"), "",
                  "| fit, arc | mean error/sigma | std error/sigma |", "|---|---|---|"]
        for key, v in cal.items():
            if isinstance(v, dict):
                lines.append(f"| {key} | {_vec(v['mean_z'], '.2f')} | {_vec(v['std_z'], '.2f')} |")
    dep = r.get("force_model_departures")
    if dep:
        lines += ["", "## Force model: departure of the full model over the pass", "",
                  (f"Terms {' + '.join(dep['terms'])}; pass = "
                   f"±{dep['pass_half_width_s'] / 3600:.0f} h about perigee; arc "
                   f"0–{dep['t_end_s']:.0f} s."), "",
                  ("| model | perigee (km) | off full at perigee (km) | max in pass (km) | "
                   "at end (km) |"), "|---|---|---|---|---|"]
        for k, e in dep["models"].items():
            lines.append(f"| {k} | {e['perigee']['distance_m'] / 1e3:.3f} | "
                         f"{_f(e.get('separation_at_perigee_m', 0.0) / 1e3, '.3f')} | "
                         f"{_f(e.get('max_separation_in_pass_m', 0.0) / 1e3, '.3f')} | "
                         f"{_f(e.get('final_separation_m', 0.0) / 1e3, '.3f')} |")
    return "\n".join(lines) + "\n"


def write_report(results: dict, out_dir) -> dict:
    """Write the figures and ``report.md``; return their paths."""
    out = Path(out_dir)
    paths = {"spin_change": save_figure(spin_change_figure(results["spin_change"]),
                                        out / "spin_change"),
             "offset_bias": save_figure(bias_figure(results["inversion"]), out / "offset_bias")}
    plt.close("all")
    write_text_atomic(out / "report.md", report_markdown(results))
    paths["report"] = out / "report.md"
    return {k: [str(p) for p in v] if isinstance(v, list) else str(v) for k, v in paths.items()}
