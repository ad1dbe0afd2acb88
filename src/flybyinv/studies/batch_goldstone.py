"""Calibration of the default batch fit on the Goldstone plan (issue 16 item 2): 40 seeded draws.

``apophis-2029-goldstone`` — the real 2029 encounter (Earth J2 + Moon + Sun), Goldstone DSS-14
radar (position, velocity) and attitude tracks at 60 s over two passes, a 30-min gap at perigee,
the plan's baseline noise — simulated once (60 s output; the tracking samples are bit for bit
those of the scenario's 5 s output), then ``--draws`` noise draws of the two tracks
(``observe_tracking(rng=seed)``, seeds ``--first`` ...; the merge ``_combined`` of the 2029
study), each inverted by ``invert_inertia(obs, method="batch", rng=seed)`` with its defaults (the
force model from the data, as the front end passes it).

Reported (and written to ``--out``/results.json, the summary to ``--out``/README.md):

* the trusted fraction (status > 0), with its binomial 95 % upper bound on the untrusted rate;
* per ratio, the RMS and mean of error/sigma over the trusted draws; the RMS of n unit normals
  has a sampling spread of ~1/sqrt(2n) (11 % at n = 40), and the five ratios are correlated
  (Iyy/Ixx and Izz/Ixx at 0.99), so they move together;
* the Mahalanobis sum Q = sum d^T C^-1 d over the draws against chi2(5 n) (alpha 1e-3);
* the worst trusted |error|/sigma (the target: none above 4);
* seconds per fit (covariance and restarts included) and the start strategy's record.

The CI variant is ``tests/invert/inertia/test_batch_goldstone.py`` (the first 10 seeds).

    FLYBYINV_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python -m flybyinv.studies.batch_goldstone \
        [--draws 40] [--first 1] [--out docs/studies/batch-goldstone]
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np
from scipy import stats

from ..body.mass_model import RATIO_NAMES
from ..invert import invert_inertia
from ..scenarios import load_scenario, simulate
from ..scenarios.simulate import observe_tracking
from .study2029 import _combined

ALPHA = 1e-3


def goldstone_truth():
    """The scenario simulated once, 60 s output (the tracking cadence)."""
    return simulate(load_scenario("apophis-2029-goldstone").replace(
        propagation={"output_step": 60.0}, observation={"cadence": 60.0}))


def draw(sim, seed):
    """One noise draw of both tracks, merged into one Observations."""
    meta = {"scenario": sim.scenario.name}   # the model comes from the trajectory
    return _combined(observe_tracking(sim.scenario, sim.trajectory, sim.body.com_offset, meta,
                                      rng=seed))


def summarise(rows, truth) -> dict:
    ok = [r for r in rows if r["status"] > 0]
    n, n_all = len(ok), len(rows)
    z = np.array([r["error_over_sigma"] for r in ok])
    q = float(sum(r["mahalanobis"] for r in ok))
    k_bad = n_all - n
    upper = float(stats.beta.ppf(0.95, k_bad + 1, n_all - k_bad)) if n_all else 1.0
    return {
        "draws": n_all, "trusted": n, "trusted_fraction": n / n_all,
        "untrusted_rate_95_upper": upper,
        "rms_error_over_sigma": dict(zip(RATIO_NAMES, np.sqrt(np.mean(z ** 2, axis=0)).tolist())),
        "mean_error_over_sigma": dict(zip(RATIO_NAMES, np.mean(z, axis=0).tolist())),
        "rms_sampling_spread": float(1.0 / np.sqrt(2 * n)),
        "mahalanobis_q_over_dof": q / (5 * n),
        "mahalanobis_band": [float(stats.chi2.ppf(ALPHA / 2, 5 * n) / (5 * n)),
                             float(stats.chi2.isf(ALPHA / 2, 5 * n) / (5 * n))],
        "worst_trusted_abs_error_over_sigma": float(np.max(np.abs(z))),
        "trusted_beyond_4_sigma": int(np.sum(np.max(np.abs(z), axis=1) > 4.0)),
        "torque_degree": {str(d): sum(r["torque_degree"] == d for r in rows) for d in (2, 3)},
        "fallbacks": sum(r["fallback"] is not None for r in rows),
        "degree2_starts": {str(k): sum(r["degree2_starts"] == k for r in rows)
                           for k in sorted({r["degree2_starts"] for r in rows})},
        "seconds_per_fit": {"median": float(np.median([r["seconds"] for r in rows])),
                            "mean": float(np.mean([r["seconds"] for r in rows])),
                            "max": float(np.max([r["seconds"] for r in rows]))},
        "truth_ratios": np.asarray(truth).tolist(),
    }


def main():
    # one thread per process, set when run, never at import (an import in a test worker would
    # change the worker's numba thread count under the tests that follow)
    from .._worker_env import SINGLE_THREAD_ENV

    for key, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(key, value)
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=40)
    ap.add_argument("--first", type=int, default=1, help="first seed")
    ap.add_argument("--out", default="docs/studies/batch-goldstone")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite README.md from the results.json in --out")
    args = ap.parse_args()
    out = Path(args.out)
    if args.report_only:
        (out / "README.md").write_text(report(json.loads(
            (out / "results.json").read_text())["summary"], args))
        return
    t0 = time.perf_counter()
    sim = goldstone_truth()
    truth = np.asarray(sim.body.normalised_ratios)
    print(f"truth simulated in {time.perf_counter() - t0:.1f} s; ratios {truth}", flush=True)
    with warnings.catch_warnings():  # warm-up: numba caches, first-call set-up
        warnings.simplefilter("ignore")
        invert_inertia(draw(sim, 10_000), method="batch", rng=10_000)
    rows = []
    for seed in range(args.first, args.first + args.draws):
        obs = draw(sim, seed)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t = time.perf_counter()
            est = invert_inertia(obs, method="batch", rng=seed)
            dt = time.perf_counter() - t
        d = np.asarray(est.x) - truth
        z = d / np.sqrt(np.diag(est.covariance))
        st = est.meta.get("start_strategy") or {}
        rows.append({"seed": seed, "status": int(est.status), "message": est.message,
                     "x": np.asarray(est.x).tolist(), "error_over_sigma": z.tolist(),
                     "mahalanobis": float(d @ np.linalg.solve(est.covariance, d)),
                     "torque_degree": est.torque_degree, "seconds": dt,
                     "fallback": st.get("fallback"),
                     "degree2_starts": len(st.get("degree2", {}).get("starts", [])),
                     "propagations": st.get("propagations_total"),
                     "rule": est.meta.get("torque_degree_rule")})
        print(f"seed {seed:3d}: status {est.status:2d}, degree {est.torque_degree}, "
              f"{dt:5.2f} s, error/sigma {np.array2string(z, precision=2)}", flush=True)
    s = summarise(rows, truth)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps({"summary": s, "draws": rows}, indent=1,
                                                 default=float))
    (out / "README.md").write_text(report(s, args))
    print(json.dumps(s, indent=1))


def report(s, args) -> str:
    """The summary as Markdown (docs/studies/batch-goldstone/README.md)."""
    rms = ", ".join(f"{k} {v:.2f}" for k, v in s["rms_error_over_sigma"].items())
    mean = ", ".join(f"{k} {v:+.2f}" for k, v in s["mean_error_over_sigma"].items())
    lo, hi = s["mahalanobis_band"]
    deg = ", ".join(f"{v} at degree {k}" for k, v in s["torque_degree"].items())
    starts = ", ".join(f"{k} starts in {v}" for k, v in s["degree2_starts"].items())
    sec = s["seconds_per_fit"]
    last = args.first + args.draws - 1
    return "\n".join([
        "# The default batch fit on the Goldstone plan (issue 16 item 2)",
        "",
        (f"`python -m flybyinv.studies.batch_goldstone --draws {args.draws} --first {args.first}`: "
        f"the `apophis-2029-goldstone` truth simulated once, {s['draws']} noise draws of its two "
        f"tracks (seeds {args.first}-{last}), `invert_inertia(obs, method=\"batch\")` with its "
        "defaults (the staged start, docs/method-notes.md \"Starts of the batch fit\"). Every "
        "number is in `results.json`."),
        "",
        (f"* Trusted (status > 0): {s['trusted']}/{s['draws']} (95 % upper bound on the "
        f"untrusted rate: {100 * s['untrusted_rate_95_upper']:.1f} %)."),
        (f"* RMS of error/sigma per ratio, trusted draws: {rms}. The sampling spread of an RMS "
        f"over {s['trusted']} draws is ~{100 * s['rms_sampling_spread']:.0f} % (1/sqrt(2n)), so "
        f"the target band 0.8-1.25 reaches {0.2 / s['rms_sampling_spread']:.1f} spreads below 1 "
        f"and {0.25 / s['rms_sampling_spread']:.1f} above; the ratios are correlated (Iyy/Ixx "
        "with Izz/Ixx at 0.99) and move together."),
        f"* Mean error/sigma: {mean}.",
        (f"* Mahalanobis Q/dof = {s['mahalanobis_q_over_dof']:.2f} on {5 * s['trusted']} dof "
        f"(band at alpha {ALPHA:g}: {lo:.2f}-{hi:.2f})."),
        (f"* Worst trusted |error|/sigma: {s['worst_trusted_abs_error_over_sigma']:.2f}; trusted "
        f"beyond 4 sigma: {s['trusted_beyond_4_sigma']}."),
        (f"* Torque degree: {deg}; fall-backs to degree 2: {s['fallbacks']}; degree-2 pass: "
        f"{starts}."),
        (f"* Seconds per fit, covariance and restarts included (shared 2-core machine, one "
        f"thread): median {sec['median']:.2f}, mean {sec['mean']:.2f}, max {sec['max']:.2f}."),
        ""])


if __name__ == "__main__":
    main()
