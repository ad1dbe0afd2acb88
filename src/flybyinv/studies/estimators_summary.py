"""Statistics and the printed table of the estimator study (:mod:`flybyinv.studies.estimators`):
per (body, window) the RMS, spread, mean and formal sigma of every estimator over the noisy
draws, against the Cramér–Rao bound, and the noise-free errors."""

from __future__ import annotations

import numpy as np


def summarise(rows, crb):
    """Per (body, window): RMS, std, mean, mean formal sigma, and their ratios."""
    groups = {}
    for r in rows:
        if r["noise_free"]:
            continue
        groups.setdefault((r["body"], r["window"]), []).append(r)
    out = {}
    for (name, wname), rs in groups.items():
        truth = np.array(rs[0]["truth"]["ratios"])
        c_true = np.array(rs[0]["truth"]["c"])
        g = {"n_draws": len(rs)}
        for key in ("linear", "integral", "batch", "batch_no_m3", "batch_prior", "paper_pso",
                    "paper_ls"):
            if key not in rs[0]:
                continue
            X = np.array([r[key]["x"] for r in rs])
            err = X - truth
            d = {"rms_abs": np.sqrt(np.mean(err ** 2, axis=0)).tolist(),
                 "rms_rel": (np.sqrt(np.mean(err ** 2, axis=0)) / np.abs(truth)).tolist(),
                 "std": err.std(axis=0, ddof=1).tolist(), "mean": err.mean(axis=0).tolist()}
            if "sigma" in rs[0][key]:
                S = np.array([r[key]["sigma"] for r in rs])
                sig = S.mean(axis=0)
                d["sigma_formal"] = sig.tolist()
                d["std_over_sigma"] = (err.std(axis=0, ddof=1) / sig).tolist()
                d["rms_over_sigma"] = (np.sqrt(np.mean(err ** 2, axis=0)) / sig).tolist()
            if "model_error_suspected" in rs[0][key]:
                d["model_error_flag_rate"] = float(np.mean([r[key]["model_error_suspected"]
                                                            for r in rs]))
            if "wall_s" in rs[0][key]:
                d["wall_s_median"] = float(np.median([r[key]["wall_s"] for r in rs]))
            g[key] = d
        cb = crb[f"{name}|{wname}|5"]
        g["crb_ratios_sigma"] = cb["ratios_sigma"]
        if "batch" in g:
            rms = np.array(g["batch"]["rms_abs"])
            g["batch"]["std_over_crb"] = (np.array(g["batch"]["std"])
                                          / np.array(cb["ratios_sigma"])).tolist()
            g["batch"]["rms_over_crb"] = (rms / np.array(cb["ratios_sigma"])).tolist()
            g["paper_over_batch_rms"] = (np.array(g["paper_pso"]["rms_abs"]) / rms).tolist()
        if "batch_prior" in g:
            g["paper_over_batch_prior_rms"] = (np.array(g["paper_pso"]["rms_abs"])
                                               / np.array(g["batch_prior"]["rms_abs"])).tolist()
        for key, crb_key in (("joint", "5"), ("joint_600s", "600"), ("paper_com_ls", None),
                             ("paper_com_ls_600s", None)):
            X = np.array([r[key]["x"] for r in rs])
            err = X - c_true
            d = {"rms": np.sqrt(np.mean(err ** 2, axis=0)).tolist(),
                 "std": err.std(axis=0, ddof=1).tolist(), "mean": err.mean(axis=0).tolist()}
            if "sigma" in rs[0][key]:
                sig = np.array([r[key]["sigma"] for r in rs]).mean(axis=0)
                d["sigma_formal"] = sig.tolist()
                d["std_over_sigma"] = (err.std(axis=0, ddof=1) / sig).tolist()
            if crb_key:
                cs = np.array(crb[f"{name}|{wname}|{crb_key}"]["com_sigma"])
                d["crb_sigma"] = cs.tolist()
                d["std_over_crb"] = (err.std(axis=0, ddof=1) / cs).tolist()
            g[key] = d
        out[f"{name}|{wname}"] = g
    return out


def noise_free_table(rows):
    out = {}
    for r in rows:
        if not r["noise_free"]:
            continue
        truth = np.array(r["truth"]["ratios"])
        d = {}
        for key in ("linear", "integral", "batch", "batch_no_m3", "batch_prior", "paper_pso",
                    "paper_ls"):
            if key in r:
                err = np.array(r[key]["x"]) - truth
                d[key] = {"abs": err.tolist(),
                          "rel": np.where(np.abs(truth) > 1e-12, err / np.abs(truth),
                                          np.nan).tolist()}
        for key in ("joint", "joint_600s", "paper_com_ls"):
            d[key] = (np.array(r[key]["x"]) - np.array(r["truth"]["c"])).tolist()
        out[f"{r['body']}|{r['window']}"] = d
    return out


def print_table(summary, nf, timing_res):
    f = "{:.2e}".format
    print("\n=== noise-free errors (ratios: |error| relative to truth, or absolute where the "
          "truth is 0; offset: m) ===")
    for key, d in nf.items():
        print(key)
        for est in ("linear", "integral", "batch", "batch_no_m3", "batch_prior", "paper_pso"):
            if est in d:
                rel = np.array(d[est]["rel"], dtype=float)
                ab = np.array(d[est]["abs"])
                show = np.where(np.isfinite(rel), np.abs(rel), np.abs(ab))
                print(f"  {est:12s} max {f(show.max())}  " + " ".join(f(v) for v in show))
        for est in ("joint", "joint_600s", "paper_com_ls"):
            print(f"  {est:12s} c err " + " ".join(f(v) for v in d[est]))
    print("\n=== baseline noise Monte Carlo ===")
    for key, g in summary.items():
        print(f"{key}  ({g['n_draws']} draws)")
        print("  ratios: RMS relative error [Iyy/Ixx, Izz/Ixx] | std/formal sigma (5) | "
              "RMS/sigma")
        for est in ("linear", "integral", "batch", "batch_no_m3", "batch_prior", "paper_pso",
                    "paper_ls"):
            if est not in g:
                continue
            d = g[est]
            line = f"    {est:12s} {f(d['rms_rel'][0])} {f(d['rms_rel'][1])}"
            if "std_over_sigma" in d:
                line += " | " + " ".join(f"{v:.2f}" for v in d["std_over_sigma"])
                line += " | " + " ".join(f"{v:.2f}" for v in d["rms_over_sigma"])
            if "model_error_flag_rate" in d:
                line += f" | model-error flag {d['model_error_flag_rate']:.0%}"
            print(line)
        crb = np.array(g["crb_ratios_sigma"]) / np.abs(np.array(
            g.get("truth", [1] * 5))) if False else g["crb_ratios_sigma"]
        print("    CRB sigma (abs)  " + " ".join(f(v) for v in crb))
        if "batch" in g:
            print("    batch std/CRB " + " ".join(f"{v:.2f}" for v in g["batch"]["std_over_crb"])
                  + "   paper/batch RMS " + " ".join(f"{v:.0f}" for v in
                                                      g["paper_over_batch_rms"]))
        if "paper_over_batch_prior_rms" in g:
            print("    paper/batch_prior RMS " + " ".join(
                f"{v:.0f}" for v in g["paper_over_batch_prior_rms"]))
        print("  centre of mass: RMS per axis (m) | std/formal | std/CRB")
        for est in ("joint", "joint_600s", "paper_com_ls", "paper_com_ls_600s"):
            d = g[est]
            line = f"    {est:18s} " + " ".join(f(v) for v in d["rms"])
            if "std_over_sigma" in d:
                line += " | " + " ".join(f"{v:.2f}" for v in d["std_over_sigma"])
            if "std_over_crb" in d:
                line += " | " + " ".join(f"{v:.2f}" for v in d["std_over_crb"])
            print(line)
    if timing_res:
        print("\n=== timing (s) ===")
        for k, v in timing_res.items():
            print(f"  {k}: {v:.4g}" if isinstance(v, float) else f"  {k}: {v}")
