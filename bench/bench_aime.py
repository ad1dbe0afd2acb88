"""Benchmark: AIME's reference case (issue 18 speed targets), ratios measured in one run.

1. formal sigma of AIME's ten parameters (one propagation with variational equations at the
   truth, 60 s RK4): target <= 2 s;
2. one likelihood evaluation (one propagation without sensitivities) -- the unit of every
   sampler -- against AIME's published cost: the paper's fits ran ~1e4 emcee iterations of 32
   walkers (Sec. 2.3, ``N_WALKERS = 32`` in its fit script) for "tens of CPU-hours" (the
   issue's reading of AIME; its repository's timing table gives 18 h on MIT Supercloud for a
   degree-2 fit): ~1e5 s / 3.2e5 evaluations ~ 0.3 s per evaluation, taken as AIME's cost;
3. ``--mcmc``: a converged emcee run of the 10-parameter problem (chain >= 50 tau) with a pool of
   ``--workers`` processes: target <= 10 min on 2 cores.

    FLYBYINV_NUM_THREADS=1 NUMBA_NUM_THREADS=1 python bench/bench_aime.py [--mcmc --workers 2]
"""

from __future__ import annotations

import argparse
import time

from _common import best_time

from flybyinv.invert.inertia.spin_sets import SpinModel, fit_spin
from flybyinv.studies.aime import aime_case, spin_data, truth_vector

AIME_SECONDS_PER_EVALUATION = 0.3
"""AIME's cost per likelihood evaluation (s), from its published totals (module docstring)."""

_MODEL = {}


def _log_post(theta):
    return _MODEL["m"].log_posterior(theta)


def _init(obs, spin0):
    _MODEL["m"] = SpinModel(obs, spin0, parameters="aime", max_step=120.0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--mcmc", action="store_true", help="also the converged 10-parameter emcee")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    run = aime_case("asymmetric")
    obs = spin_data(run, rng=0)
    x = truth_vector(run, "aime")
    fit_spin(obs, run["spin0"], x, fisher_only=True)          # warm-up (compilation)
    formal = best_time(lambda: fit_spin(obs, run["spin0"], x, fisher_only=True))
    model = SpinModel(obs, run["spin0"], parameters="aime", max_step=120.0)
    model.log_likelihood(x)
    one = best_time(lambda: model.log_likelihood(x))
    print(f"formal sigma of AIME's case (10 parameters, Fisher at the truth): {formal:.3f} s; "
          f"target <= 2 s: {'met' if formal <= 2 else 'NOT met'}")
    print(f"one likelihood evaluation: {one * 1e3:.1f} ms; AIME's published cost "
          f"~{AIME_SECONDS_PER_EVALUATION:.1f} s: speed-up x{AIME_SECONDS_PER_EVALUATION / one:.0f}"
          f" per evaluation")
    if args.mcmc:
        from multiprocessing import get_context

        f = fit_spin(obs, run["spin0"], x, max_step=120.0)
        from flybyinv.invert.common.posterior import sample_mcmc

        t = time.perf_counter()
        with get_context("fork").Pool(args.workers, initializer=_init,
                                      initargs=(obs, run["spin0"])) as pool:
            post = sample_mcmc(_log_post, f.x, f.covariance, names=f.names, rng=0, pool=pool,
                               n_walkers=22, max_steps=20000)
        wall = time.perf_counter() - t
        print(f"emcee, 10 parameters, {args.workers} workers: {wall:.0f} s, {post.message}; "
              f"target <= 600 s: {'met' if wall <= 600 and post.success else 'NOT met'}")
        print("sampled std / Fisher sigma: " + ", ".join(
            f"{n} {s / f.sigma[n]:.3f}" for n, s in zip(post.names, post.std)))


if __name__ == "__main__":
    main()
