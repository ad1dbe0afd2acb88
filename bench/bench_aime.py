"""Benchmark: AIME's reference case (issue 18 speed targets), ratios measured in one run.

1. formal sigma of AIME's ten parameters (one propagation with variational equations at the
   truth, 60 s RK4): target <= 2 s;
2. one likelihood evaluation (one propagation without sensitivities) -- the unit of every
   sampler -- against AIME's published cost: the paper's fits ran ~1e4 emcee iterations of 32
   walkers (Sec. 2.3, ``N_WALKERS = 32`` in its fit script) for "tens of CPU-hours" (the
   issue's reading of AIME): ~1e5 s / 3.2e5 evaluations ~ 0.3 s per evaluation. That cost is
   NOT sourced: no per-evaluation cost or CPU-hour total was found in AIME's paper or in the
   readme files of its repository read here (docs/aime.md), so the ratio printed is against
   this estimate and says so;
3. ``--mcmc``: a converged emcee run of the 10-parameter problem (chain >= 50 tau) with a pool of
   ``--workers`` processes: target <= 10 min on 2 cores;
4. ``--batch``: a converged emcee run of the batch attitude fit (11 unknowns, 45 samples at 240 s
   around perigee, paper-baseline noise; :mod:`flybyinv.invert.inertia.batch_posterior`), its
   sampled std against the least-squares sigma.

The machine may be shared: ``uptime`` (the load average) is printed beside every timing.

    FLYBYINV_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python bench/bench_aime.py [--mcmc --workers 2]
        [--batch]
"""

from __future__ import annotations

import argparse
import os
import time

from _common import best_time

from flybyinv.invert.inertia.spin_sets import SpinModel, fit_spin
from flybyinv.studies.aime import aime_case, spin_data, truth_vector

AIME_SECONDS_PER_EVALUATION = 0.3
"""An ESTIMATE of AIME's cost per likelihood evaluation (s) from the issue's "tens of CPU-hours"
(not found in AIME's own material; module docstring)."""

_MODEL = {}


def _log_post(theta):
    return _MODEL["m"].log_posterior(theta)


def _init(obs, spin0):
    _MODEL["m"] = SpinModel(obs, spin0, parameters="aime", max_step=120.0)


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg()) + \
        f" on {os.cpu_count()} cores"


def _batch() -> None:
    import numpy as np

    from flybyinv.invert.common.validate import observation_window
    from flybyinv.invert.inertia.batch_posterior import sample_batch
    from flybyinv.observe import NoiseModel, observe
    from flybyinv.scenarios import load_scenario
    from flybyinv.scenarios.simulate import build_scenario_body

    run = aime_case("asymmetric")
    traj = run["trajectory"]
    body = build_scenario_body(load_scenario(run["scenario"]))
    window = (44160.0, 54720.0)
    obs = observe(traj, body.com_offset, cadence=240.0, window=window,
                  noise=NoiseModel.paper_baseline(), rng=3, meta={"gm": run["gm"]})
    win = observation_window(obs, None)
    i0 = round(window[0] / 120.0)
    orbit = {"r0": np.asarray(traj.r_c[i0]), "v0": np.asarray(traj.v_c[i0]), "t0": win.t[0]}
    print(f"batch fit sampler, before: {_load()}")
    t = time.perf_counter()
    bp = sample_batch(win, gm=run["gm"], rng=0, orbit=orbit,
                      sampler_options={"max_steps": 6000, "block": 200})
    wall = time.perf_counter() - t
    p = bp.posterior
    print(f"batch fit emcee (11 unknowns, {win.t.size} samples): {wall:.0f} s, {p.n_calls} "
          f"evaluations ({1e3 * p.wall_time / p.n_calls:.1f} ms each), {bp.message}; n_eff "
          f"{p.n_eff:.0f}; after: {_load()}")
    cmp = bp.compare(n_sigma=3.0)
    print("sampled std / LS sigma: " + ", ".join(
        f"{n} {r:.3f}" for n, r in zip(bp.names, cmp["ratio_std"])) +
        f" (+-{cmp['ratio_std_unc'].max():.3f}); differs at 3 sigma: "
        f"{[n for n, d in zip(bp.names, cmp['differs']) if d]}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mcmc", action="store_true", help="also the converged 10-parameter emcee")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--batch", action="store_true", help="only the batch fit's converged emcee")
    args = ap.parse_args()
    if args.batch:
        _batch()
        return
    run = aime_case("asymmetric")
    obs = spin_data(run, rng=0)
    x = truth_vector(run, "aime")
    fit_spin(obs, run["spin0"], x, fisher_only=True)          # warm-up (compilation)
    formal = best_time(lambda: fit_spin(obs, run["spin0"], x, fisher_only=True))
    model = SpinModel(obs, run["spin0"], parameters="aime", max_step=120.0)
    model.log_likelihood(x)
    one = best_time(lambda: model.log_likelihood(x))
    print(_load())
    print(f"formal sigma of AIME's case (10 parameters, Fisher at the truth): {formal:.3f} s; "
          f"target <= 2 s: {'met' if formal <= 2 else 'NOT met'}")
    print(f"one likelihood evaluation: {one * 1e3:.1f} ms; AIME's per-evaluation cost is not "
          f"published (not found); against the issue's 'tens of CPU-hours' read as "
          f"~{AIME_SECONDS_PER_EVALUATION:.1f} s (an unverified estimate): "
          f"x{AIME_SECONDS_PER_EVALUATION / one:.0f}")
    if args.mcmc:
        from multiprocessing import get_context

        f = fit_spin(obs, run["spin0"], x, max_step=120.0)
        _init(obs, run["spin0"])   # the walkers' starts are checked in this process too
        from flybyinv.invert.common.posterior import sample_mcmc

        print(f"emcee start: {_load()}")
        t = time.perf_counter()
        with get_context("fork").Pool(args.workers, initializer=_init,
                                      initargs=(obs, run["spin0"])) as pool:
            post = sample_mcmc(_log_post, f.x, f.covariance, names=f.names, rng=0, pool=pool,
                               n_walkers=22, max_steps=20000)
        wall = time.perf_counter() - t
        print(f"emcee end: {_load()}")
        print(f"emcee, 10 parameters, {args.workers} workers: {wall:.0f} s, {post.message}; "
              f"target <= 600 s: {'met' if wall <= 600 and post.success else 'NOT met'}")
        print("sampled std / Fisher sigma: " + ", ".join(
            f"{n} {s / f.sigma[n]:.3f}" for n, s in zip(post.names, post.std)))


if __name__ == "__main__":
    main()
