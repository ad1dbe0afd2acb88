"""Can the moments tell the paper's three Apophis interiors apart? (issue 12, done-when 1)

For each truth (homogeneous; bilobed: +x half 30 % denser; rubble pile: core 30 % denser within
0.4 of the largest half-width plus three voids of density 0.05), exact moments on the built-in
Apophis-like shape, Gaussian noise with the Cramér–Rao covariance of the baseline-noise perigee
window (:mod:`flybyinv.studies.interior_crb`), and the four hypotheses homogeneous, bilobed (free
split and contrast), core-mantle (free radius and contrast) and rubble-pile (free core and three
voids of known size) fitted to each draw.

    python -m flybyinv.studies.interior_hypotheses [--draws 50] [--tag ""]

Prints and writes ``docs/studies/interior/hypotheses<tag>.json``: per truth and hypothesis the
chi^2 quantiles, the fraction of draws accepted (p >= 0.05) and the smallest exclusion
significance over the draws.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

from ..body import RubblePile, apophis_like
from ..interior.data import simulated
from ..interior.fit import fit_hypothesis
from ..interior.hypotheses import ShapeContext
from ..interior.registry import bilobed, core_mantle, homogeneous, rubble_pile

OUT = Path("docs/studies/interior")
"""Where the interior studies read and write (relative to the repository root, where they run)."""


def truths(shape):
    """The paper's three interiors as exact piecewise-uniform hypotheses (fixed parameters)."""
    rp = RubblePile().bind(shape)
    core_r = rp.core_fraction * rp.axes[0]
    fixed = {"core.radius": core_r, "core.contrast": rp.core_contrast}
    for k, (x, y, z, _) in enumerate(rp.voids):
        fixed.update({f"void{k + 1}.x": x, f"void{k + 1}.y": y, f"void{k + 1}.z": z})
    void_r = rp.voids[0][3]
    rubble = rubble_pile(3, void_radius=void_r)
    rubble = rubble.with_fixed(**{k.replace(".", "__"): v for k, v in fixed.items()})
    return {"homogeneous": homogeneous(),
            "bilobed": bilobed(split=0.0, contrast=0.3),
            "rubble-pile": rubble}, void_r


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=50)
    ap.add_argument("--rubble-draws", type=int, default=5,
                    help="noisy draws for the 11-parameter rubble-pile hypothesis (slow)")
    ap.add_argument("--rubble-starts", type=int, default=100)
    ap.add_argument("--tag", default="", help="suffix of the CRB files (e.g. _100ks)")
    a = ap.parse_args(argv)
    shape = apophis_like()
    ctx = ShapeContext(shape)
    true_h, void_r = truths(shape)
    tests = {"homogeneous": homogeneous(), "bilobed": bilobed(), "core-mantle": core_mantle(),
             "rubble-pile": rubble_pile(3, void_radius=void_r)}
    case = {"homogeneous": "paper-apophis-homogeneous", "bilobed": "paper-apophis-bilobed",
            "rubble-pile": "paper-apophis-rubble-pile"}
    out = {}
    for tname, th in true_h.items():
        crb = json.loads((OUT / f"crb_{case[tname]}{a.tag}.json").read_text())
        cov = np.array(crb["covariance"])
        raw = th.bind(ctx).raw_moments([])
        res = {h: {"chi2": [], "z": [], "dof": None, "t": []} for h in tests}
        from scipy.stats import chi2 as chi2d
        for draw in range(a.draws + 1):
            data = simulated(raw, cov, rng=None if draw == 0 else 1000 + draw)
            for hname, h in tests.items():
                slow = hname == "rubble-pile"
                if slow and draw > a.rubble_draws:
                    continue
                t0 = time.perf_counter()
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    f = fit_hypothesis(data, h, ctx, rng=draw,
                                       n_starts=a.rubble_starts if slow else None)
                r = res[hname]
                r["chi2"].append(f.chi2)
                r["z"].append(f.significance)
                r["dof"] = f.dof
                if draw == 0:
                    r["fit_noise_free"] = dict(zip(f.names, f.x.tolist(), strict=True))
                    r["sigma_noise_free"] = dict(zip(f.names, f.sigma.tolist(), strict=True))
                r["t"].append(time.perf_counter() - t0)
        summary = {}
        for hname, r in res.items():
            chi2 = np.array(r["chi2"][1:] or r["chi2"][:1])   # noise-free only if no draws
            z = np.array(r["z"][1:] or r["z"][:1])
            p = chi2d.sf(chi2, r["dof"])
            summary[hname] = {"dof": r["dof"], "chi2_noise_free": r["chi2"][0],
                              "chi2_median": float(np.median(chi2)),
                              "accepted_fraction_p>=0.05": float(np.mean(p >= 0.05)),
                              "min_exclusion_sigma": float(np.min(z)),
                              "median_exclusion_sigma": float(np.median(z)),
                              "n_draws": int(chi2.size),
                              "fit_noise_free": r.get("fit_noise_free"),
                              "sigma_noise_free": r.get("sigma_noise_free"),
                              "mean_fit_time_s": float(np.mean(r["t"]))}
            s = summary[hname]
            print(f"truth {tname:12s} hyp {hname:12s} dof {s['dof']:2d}  chi2(noise-free) "
                  f"{s['chi2_noise_free']:.3g}  median chi2 {s['chi2_median']:.3g}  accepted "
                  f"{s['accepted_fraction_p>=0.05']:.2f}  min z {s['min_exclusion_sigma']:.3g}  "
                  f"fit {s['mean_fit_time_s']:.2f} s", flush=True)
        out[tname] = summary
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"hypotheses{a.tag}.json").write_text(json.dumps(
        {"draws": a.draws, "rubble_draws": a.rubble_draws, "rubble_starts": a.rubble_starts,
         "crb_tag": a.tag, "results": out}, indent=1, default=lambda v: None))


if __name__ == "__main__":
    main()
