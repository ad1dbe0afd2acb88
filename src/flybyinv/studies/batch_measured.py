"""Calibration of the batch attitude fit on photometry + imaging, 2029 geometry (issue 17 item 6):
``--draws`` seeded noise draws, the numbers of ``tests/invert/inertia/test_batch_measured.py``
written out (the set-up of both: :mod:`flybyinv.studies.measured_setup`).

Truth, measurements and start as that test (its module docstring): ``apophis-2029-goldstone`` at
60 s; ground photometry at night (Maunakea, Haleakala, La Palma; 300 s, 0.01 mag + 0.02 mag per
observatory-night) and a Ramses-like companion's images (100 landmarks, 600 s, 1 px) over the
34 h arc; orbit and offset given. Draw ``i`` uses ``SeedSequence(17).spawn(draws)[i]``.

Reported (``--out``/results.json and README.md): RMS and mean of error/sigma per ratio (sampling
spread of an RMS of n unit normals ~1/sqrt(2n)), the Mahalanobis sum against chi2(5n), the worst
|error|/sigma, the statuses, the sigmas of photometry alone and imaging alone, and seconds per fit.

    FLYBYINV_NUM_THREADS=2 python -m flybyinv.studies.batch_measured [--draws 50] \
        [--out docs/studies/batch-measured]
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np
from scipy import stats

from ..body.mass_model import RATIO_NAMES
from ..invert.inertia.batch_measured import BatchMeasuredOptions, batch_measured
from .measured_setup import make_plan, noisy  # the set-up its test uses too

ALPHA = 1e-3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=50)
    ap.add_argument("--out", default="docs/studies/batch-measured")
    args = ap.parse_args()
    _, _, clean, orbit, start, truth = make_plan()
    warnings.simplefilter("ignore")
    alone = {}
    for kind in ("photometry", "landmark_imaging"):
        e = batch_measured([clean[kind]], orbit=orbit, start=start, truth=truth,
                           options=BatchMeasuredOptions(max_nfev=20))
        alone[kind] = {"status": e.status, "sigma": np.sqrt(np.diag(e.covariance)).tolist(),
                       "n": len(clean[kind])}
    rows = []
    for i, ss in enumerate(np.random.SeedSequence(17).spawn(args.draws)):
        rng = np.random.default_rng(ss)
        data = [noisy(clean[k], rng) for k in ("photometry", "landmark_imaging")]
        w0 = time.perf_counter()
        est = batch_measured(data, orbit=orbit, start=start, truth=truth)
        d = est.x - truth
        rows.append({"draw": i, "status": est.status, "seconds": time.perf_counter() - w0,
                     "error_over_sigma": (d / np.sqrt(np.diag(est.covariance))).tolist(),
                     "mahalanobis": float(d @ np.linalg.solve(est.covariance, d)),
                     "sigma": np.sqrt(np.diag(est.covariance)).tolist(), "nfev": est.nfev,
                     "chi2_reduced": est.meta["fit"]["chi2_reduced"]})
        print(i, est.status, np.round(rows[-1]["error_over_sigma"], 2), flush=True)
    z = np.array([r["error_over_sigma"] for r in rows])
    n = len(rows)
    q = sum(r["mahalanobis"] for r in rows)
    summary = {
        "draws": n, "status_1": sum(r["status"] == 1 for r in rows),
        "rms_error_over_sigma": dict(zip(RATIO_NAMES, np.sqrt(np.mean(z ** 2, 0)).tolist())),
        "mean_error_over_sigma": dict(zip(RATIO_NAMES, np.mean(z, 0).tolist())),
        "rms_sampling_spread": float(1 / np.sqrt(2 * n)),
        "mahalanobis_q_over_dof": q / (5 * n),
        "mahalanobis_band": [float(stats.chi2.ppf(ALPHA / 2, 5 * n) / (5 * n)),
                             float(stats.chi2.isf(ALPHA / 2, 5 * n) / (5 * n))],
        "worst_abs_error_over_sigma": float(np.abs(z).max()),
        "sigma_ratios_median": np.median([r["sigma"] for r in rows], axis=0).tolist(),
        "seconds_per_fit": {"median": float(np.median([r["seconds"] for r in rows])),
                            "max": float(max(r["seconds"] for r in rows))},
        "alone": alone,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps({"summary": summary, "draws": rows},
                                                 indent=1))
    rms = summary["rms_error_over_sigma"]
    mean = summary["mean_error_over_sigma"]
    lines = [
        "# The batch attitude fit on photometry + imaging, 2029 geometry (issue 17 item 6)", "",
        (f"`python -m flybyinv.studies.batch_measured --draws {n}`: the truth, measurements and start "
         "of `tests/invert/inertia/test_batch_measured.py` (its docstring), draws "
         "`SeedSequence(17).spawn(n)`. Every number is in `results.json`."), "",
        f"* Status 1 (converged, observable, model accepted): {summary['status_1']}/{n}.",
        ("* RMS of error/sigma per ratio: " + ", ".join(f"{k} {v:.2f}" for k, v in rms.items())
         + f" (sampling spread of an RMS over {n} draws ~{summary['rms_sampling_spread']:.2f})."),
        "* Mean error/sigma: " + ", ".join(f"{k} {v:+.2f}" for k, v in mean.items()) + ".",
        (f"* Mahalanobis Q/dof = {summary['mahalanobis_q_over_dof']:.2f} on {5 * n} dof (band "
         f"at alpha {ALPHA:g}: {summary['mahalanobis_band'][0]:.2f}-"
         f"{summary['mahalanobis_band'][1]:.2f}); worst |error|/sigma "
         f"{summary['worst_abs_error_over_sigma']:.2f}."),
        "* Median sigma of the ratios: " + ", ".join(
            f"{k} {v:.2e}" for k, v in zip(RATIO_NAMES, summary["sigma_ratios_median"])) + ".",
        ("* Alone (noise-free, same start): photometry ({} magnitudes) status {}, sigma {}; "
         "imaging ({} rows) status {}, sigma {}.").format(
            alone["photometry"]["n"], alone["photometry"]["status"],
            ", ".join(f"{s:.2g}" for s in alone["photometry"]["sigma"]),
            alone["landmark_imaging"]["n"], alone["landmark_imaging"]["status"],
            ", ".join(f"{s:.2g}" for s in alone["landmark_imaging"]["sigma"])),
        (f"* Seconds per fit (shared 2-core machine): median "
         f"{summary['seconds_per_fit']['median']:.2f}, max "
         f"{summary['seconds_per_fit']['max']:.2f}."),
    ]
    (out / "README.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
