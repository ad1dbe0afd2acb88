"""The batch inertia fit (issue 9, Speed): steps from the dynamics vs today's sample grid.

Baseline, in the same run on the same draws: the batch fit as it was, ``dense=False,
max_step=5.0, share_start=False, start_stride=1`` (RK4 at the 5 s cadence with the samples on
the nodes; the closed-form start from every sample; with ``moments3="auto"`` the degree-2 refit
recomputes the joint orbit fit and the closed-form start). New: the defaults (graded RK4 steps
with Hermite dense output, checked to a whitened error norm <= 0.01; the closed-form start from
every 4th sample; the degree-2 refit starts from the degree-3 solution on the same orbit and
grid).

Case: the paper's Section 3.3 configuration, rubble-pile Apophis (``paper-apophis-rubble-pile``),
5 s cadence, baseline noise (relative 1e-7 position / velocity / omega, 1e-4 rad attitude), on the
paper's 40,000 s window (8001 samples) and on the 1e5 s arc (20,001 samples, up to ~300 s before
perigee).
Printed: seconds per fit (including the covariance, mean over ``--draws`` seeds after one warm-up
fit), the ratio, the step grid, and the agreement of the two estimates in units of the formal
sigma (issue target: < 0.05 sigma on every ratio over 20 draws, ``--agree 20``). ``--campaign N``
also times an N-draw batch campaign end to end (store included) on ``--workers`` processes
(issue target: 100 draws in <= 5 min on 2 cores; ``--campaign-baseline``: the baseline too).

Goldstone case (``--goldstone N``, issue 16 item 2): the real 2029 encounter tracked from
Goldstone (``apophis-2029-goldstone``: two passes at 60 s with a 30-min gap at perigee, J2 + Moon
+ Sun, the scenario's baseline noise), the truth simulated once and N noise draws
(``observe_tracking(rng=seed)``), ``invert_inertia(obs, method="batch")`` with its defaults
(the staged start of :mod:`flybyinv.invert.inertia.batch_starts`) against the old single start
(``starts="closed-form"``) in the same run: seconds per fit including the covariance and every
restart, the propagations, and how many are trusted (issue target: <= 2 s per fit).

    FLYBYINV_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python bench/bench_batch.py [--draws 3]
        [--agree 20] [--no-long] [--campaign 100 --workers 2 [--campaign-baseline]]
        [--goldstone 5 [--goldstone-only]] [--solver 20]

``--solver N`` (issue 23): the fit by Gauss-Newton (the default) against the LM path it
replaced, on N draws of the 40,000 s window in the same run (time and agreement).
"""

from __future__ import annotations

import os

# one thread everywhere (numba and BLAS), as a campaign worker runs: set before numpy loads
for _k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS",
           "FLYBYINV_NUM_THREADS"):
    os.environ.setdefault(_k, "1")

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from _common import paper_window_campaign

from flybyinv.invert import invert_inertia
from flybyinv.observe import NoiseModel, observe
from flybyinv.scenarios import load_scenario, simulate

BASELINE = {"dense": False, "max_step": 5.0, "share_start": False, "start_stride": 1}
NEW: dict = {}



def _fit(obs, body, seed, opts):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        est = invert_inertia(obs, method="batch", truth=body, rng=seed, **opts)
        return est, time.perf_counter() - t0


def _window(sim, window, draws, agree):
    obs_of = {}

    def obs(seed):
        if seed not in obs_of:
            obs_of[seed] = observe(sim.trajectory, sim.body, window=window, cadence=5.0,
                                   noise=NoiseModel.paper_baseline(), rng=seed)
        return obs_of[seed]

    print(f"\nwindow [{window[0]:.0f}, {window[1]:.0f}] s, {obs(100).t.size} samples")
    for opts in (BASELINE, NEW):  # warm-up (numba caches, first-call set-up)
        _fit(obs(100), sim.body, 100, opts)
    n = max(draws, agree)
    rows = []
    for seed in range(n):
        old, t_old = _fit(obs(seed), sim.body, seed, BASELINE)
        new, t_new = _fit(obs(seed), sim.body, seed, NEW)
        sig = np.sqrt(np.diag(old.covariance))
        truth = np.asarray(old.truth, dtype=float)
        rows.append((t_old, t_new, (new.x - old.x) / sig, (old.x - truth) / sig,
                     (new.x - truth) / sig, np.sqrt(np.diag(new.covariance)) / sig - 1, old,
                     new))
        print(f"  draw {seed:2d}: baseline {t_old:5.2f} s ({old.meta['propagations']:2d} "
              f"propagations), new {t_new:5.2f} s ({new.meta['propagations']:2d}); "
              f"|new - baseline| max {np.max(np.abs(rows[-1][2])):.4f} sigma", flush=True)
    t_old = np.mean([r[0] for r in rows[:draws]])
    t_new = np.mean([r[1] for r in rows[:draws]])
    new = rows[-1][7]
    g = new.meta["step_grid"]
    print(f"  step grid (new): {g['steps']} steps, largest {g['largest_step_s']:.0f} s, "
          f"kappa {g['kappa']}, whitened error norm {g['error_norm']:.2g} (tol {g['tol']}); "
          f"torque degree {new.torque_degree}, start '{new.meta['start']}'")
    print(f"  seconds per fit incl. covariance (mean of {draws}): baseline {t_old:.2f} s, "
          f"new {t_new:.2f} s; speed-up {t_old / t_new:.1f}x (same run)")
    if agree:
        d = np.array([r[2] for r in rows[:agree]])
        e_old = np.array([r[3] for r in rows[:agree]])
        e_new = np.array([r[4] for r in rows[:agree]])
        ds = np.array([r[5] for r in rows[:agree]])
        print(f"  agreement over {agree} draws, (new - baseline) / sigma per ratio: max |.| "
              f"{np.array2string(np.abs(d).max(axis=0), precision=4)}, overall "
              f"{np.abs(d).max():.4f} (target < 0.05)")
        print(f"  sigma: new / baseline - 1, max |.| {np.abs(ds).max():.1e}")
        print(f"  error / sigma RMS per ratio: baseline "
              f"{np.array2string(np.sqrt((e_old ** 2).mean(axis=0)), precision=2)}, new "
              f"{np.array2string(np.sqrt((e_new ** 2).mean(axis=0)), precision=2)}")
    return t_old, t_new


OLD_START = {"starts": "closed-form"}
"""The Goldstone baseline: the degree-3 fit from the closed form, as before issue 16."""


def _goldstone(draws):
    """Seconds per fit, staged default vs the old single start, on the Goldstone plan."""
    from flybyinv.scenarios.simulate import observe_tracking
    from flybyinv.studies.study2029 import _combined
    print("\nsimulating apophis-2029-goldstone (once; 60 s output, the tracking samples are "
          "those of the 5 s output bit for bit) ...", flush=True)
    sim = simulate(load_scenario("apophis-2029-goldstone").replace(
        propagation={"output_step": 60.0}, observation={"cadence": 60.0}))
    meta = {"gm": sim.scenario.orbit["gm"], "epoch_tdb": sim.trajectory.meta["epoch_tdb"],
            "perturbations": sim.trajectory.meta["perturbations"]}

    def obs(seed):
        return _combined(observe_tracking(sim.scenario, sim.trajectory, sim.body.com_offset,
                                          meta, rng=seed))

    o = obs(1000)
    print(f"Goldstone plan: {o.t.size} samples, passes {o.meta['segments']}")
    for opts in (OLD_START, NEW):  # warm-up
        _fit(o, sim.body, 1000, opts)
    rows = []
    for seed in range(1, draws + 1):
        o = obs(seed)
        old, t_old = _fit(o, sim.body, seed, OLD_START)
        new, t_new = _fit(o, sim.body, seed, NEW)
        sig = np.sqrt(np.diag(new.covariance))
        z = np.max(np.abs(new.x - np.asarray(new.truth)) / sig)
        st = new.meta.get("start_strategy") or {}
        n2 = len(st.get("degree2", {}).get("starts", []))
        rows.append((t_old, t_new, old.status, new.status))
        print(f"  draw {seed:2d}: old start {t_old:5.2f} s (status {old.status:2d}, "
              f"{old.meta['propagations']:2d} propagations), staged {t_new:5.2f} s (status "
              f"{new.status:2d}, degree {new.torque_degree}, {n2} degree-2 starts, "
              f"{st.get('propagations_total')} propagations, max |error|/sigma {z:.2f})",
              flush=True)
    t_old = float(np.mean([r[0] for r in rows]))
    t_new = float(np.mean([r[1] for r in rows]))
    print(f"  seconds per fit incl. covariance and restarts (mean of {draws}): old start "
          f"{t_old:.2f} s ({sum(r[2] > 0 for r in rows)}/{draws} trusted), staged "
          f"{t_new:.2f} s ({sum(r[3] > 0 for r in rows)}/{draws} trusted); staged / old "
          f"{t_new / t_old:.2f} (same run); target <= 2 s")
    return t_old, t_new


def _solver(sim, draws):
    """Issue 23: the continuous-arc fit by Gauss-Newton (default) against MINPACK's LM (the
    path before), interleaved on the same draws of the 40,000 s window: seconds per fit
    including the covariance (start, orbit and both torque degrees), propagations, and the
    agreement in units of sigma (target: one fit <= 0.25 s, answers within 0.05 sigma)."""
    from flybyinv.invert.inertia import batch_fit

    def fit(o, seed, solver):
        batch_fit.ArcFit.solver = solver
        try:
            return _fit(o, sim.body, seed, NEW)
        finally:
            batch_fit.ArcFit.solver = "gn"

    def obs(seed):
        return observe(sim.trajectory, sim.body, window=(0.0, 40000.0), cadence=5.0,
                       noise=NoiseModel.paper_baseline(), rng=seed)

    o = obs(1000)
    fit(o, 1000, "lm")
    fit(o, 1000, "gn")
    t_lm, t_gn, dx, ds = [], [], [], []
    for seed in range(draws):
        o = obs(seed)
        a, ta = fit(o, seed, "lm")
        b, tb = fit(o, seed, "gn")
        sa, sb = np.sqrt(np.diag(a.covariance)), np.sqrt(np.diag(b.covariance))
        t_lm.append(ta)
        t_gn.append(tb)
        dx.append(np.max(np.abs(b.x - a.x) / sa))
        ds.append(np.max(np.abs(sb / sa - 1)))
        print(f"  draw {seed:2d}: LM {ta:.3f} s, Gauss-Newton {tb:.3f} s (degree "
              f"{b.torque_degree}, {b.meta['propagations']} propagations in the last "
              f"degree's fit vs {a.meta['propagations']}); |dx| {dx[-1]:.1e} sigma", flush=True)
    lm, gn = float(np.median(t_lm)), float(np.median(t_gn))
    print(f"  solver, 40,000 s window, {draws} draws (median s per fit incl. covariance): LM "
          f"{lm:.3f} s, Gauss-Newton {gn:.3f} s, ratio {lm / gn:.2f}x (same run; target <= "
          f"0.25 s); max |GN - LM| {max(dx):.1e} sigma (target < 0.05), sigma ratio - 1 "
          f"{max(ds):.1e}")


def _campaign(draws, workers, tag, options):
    from flybyinv.campaign.run import run_campaign
    c = paper_window_campaign(f"bench-batch-{tag}", "batch", draws, options)
    store = Path(tempfile.mkdtemp(prefix="bench-batch-")) / f"{tag}.sqlite"
    t0 = time.perf_counter()
    r = run_campaign(c, store, progress=False, workers=workers)
    return r, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--draws", type=int, default=3, help="timed draws per window")
    ap.add_argument("--agree", type=int, default=0,
                    help="draws on the 40,000 s window for the agreement (20 for the target)")
    ap.add_argument("--no-long", action="store_true", help="skip the 1e5 s arc")
    ap.add_argument("--campaign", type=int, default=0, help="draws of a timed batch campaign")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--campaign-baseline", action="store_true",
                    help="also run the campaign with the baseline options")
    ap.add_argument("--goldstone", type=int, default=0,
                    help="timed draws on the Goldstone plan (staged vs old start)")
    ap.add_argument("--goldstone-only", action="store_true", help="skip the paper's arcs")
    ap.add_argument("--solver", type=int, default=0,
                    help="draws of the Gauss-Newton vs LM comparison (issue 23), then stop")
    args = ap.parse_args()
    if args.goldstone:
        _goldstone(args.goldstone)
        if args.goldstone_only:
            return
    print("simulating the rubble-pile flyby (paper-apophis-rubble-pile, 1e5 s) ...", flush=True)
    sim = simulate(load_scenario("paper-apophis-rubble-pile"))
    if args.solver:
        _solver(sim, args.solver)
        return
    out = {"40k": _window(sim, (0.0, 40000.0), args.draws, args.agree)}
    if not args.no_long:
        out["1e5"] = _window(sim, (0.0, 1.0e5), args.draws, 0)
    print("\nsummary (seconds per fit incl. covariance, same run): " + "; ".join(
        f"{k}: {o:.2f} -> {n:.2f} s ({o / n:.1f}x)" for k, (o, n) in out.items())
        + "; target <= 2 s")
    if args.campaign:
        runs = [("new", NEW)] + ([("baseline", BASELINE)] if args.campaign_baseline else [])
        for tag, options in runs:
            r, wall = _campaign(args.campaign, args.workers, tag, options)
            print(f"campaign, {tag}: {r.ran} batch draws, 40,000 s window, {args.workers} "
                  f"workers, end to end with the store: {wall:.0f} s "
                  f"({wall / max(r.ran, 1):.2f} s per draw)"
                  + ("; target 100 draws <= 300 s on 2 cores" if tag == "new" else ""))
    print("note: timings on a shared, loaded machine vary by tens of per cent between runs")


if __name__ == "__main__":
    main()
