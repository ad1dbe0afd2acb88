"""Study: the lumpy model's sampled posterior against its Gaussian, as a corner plot (issue 18).

AIME's test lump scaled to the built-in shape (as tests/interior/test_interior_posterior.py),
radius free, the flyby-sized covariance of the interior tests (seeded data, rng 3); the
least-squares fit (multi-start, seed 0), then emcee from it for ``--steps`` steps (default 1,400:
not converged -- tau ~ 235 steps along the ridge asks ~12,000 -- and the figure says so). Writes
``docs/studies/aime/lumpy-corner.{png,pdf}`` and ``lumpy-posterior.json`` (std / sigma, the
comparison, the sampler's message).

    python bench/study_aime_lumpy.py [--steps 1400] [--out docs/studies/aime]
"""

from __future__ import annotations

import argparse
import json
import os
import warnings
from pathlib import Path

import numpy as np

from flybyinv.body import apophis_like
from flybyinv.interior import ShapeContext, fit_hypothesis, lumps, simulated
from flybyinv.interior.posterior import sample_hypothesis
from flybyinv.report.corner import corner_figure, gaussian_statement

SCALE = 225.0 / 1839.0
LUMP = {"x": 500 * SCALE, "y": 0.0, "z": 0.0, "radius": 300 * SCALE, "contrast": 0.5}
SIGMA = np.r_[[0.3, 0.26, 0.17], [4e-7, 3e-7, 9e-8, 3e-8, 9e-8],
              [10.0, 8.5, 8.0, 11.5, 2.8, 7.8, 2.1]]


def _cov():
    """The interior tests' covariance (tests/interior/conftest.py, same seed)."""
    a = np.random.default_rng(12).normal(size=(15, 15))
    m = a @ a.T + 15 * np.eye(15)
    corr = m / np.sqrt(np.outer(np.diag(m), np.diag(m)))
    return corr * np.outer(SIGMA, SIGMA)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=1400)
    ap.add_argument("--out", default="docs/studies/aime")
    args = ap.parse_args()
    ctx = ShapeContext(apophis_like())
    truth = lumps(1).with_fixed(**{f"lump1__{k}": v for k, v in LUMP.items()}).bind(ctx)
    data = simulated(truth.raw_moments([]), _cov(), rng=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_hypothesis(data, lumps(1), ctx, rng=0)
    hp = sample_hypothesis(data, lumps(1), ctx, rng=1, fit=fit,
                           sampler_options={"max_steps": args.steps, "block": 350})
    p = hp.posterior
    cmp = hp.compare()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    conv = "" if hp.status > 0 else " (NOT converged)"
    paths = corner_figure(p.samples, list(p.names), fit.x, fit.covariance, out / "lumpy-corner",
                          title=f"lumpy model, radius free: emcee{conv} (grey) vs the fit's "
                                f"Gaussian (red, 1 and 2 sigma)")
    rep = {"names": list(p.names), "status": hp.status, "message": hp.message,
           "n_steps": p.meta["n_steps"], "n_walkers": p.meta["n_walkers"],
           "std_ratio": dict(zip(p.names, cmp["ratio_std"].tolist())),
           "skewness": dict(zip(p.names, cmp["skewness"].tolist())),
           "differs": dict(zip(p.names, [bool(b) for b in cmp["differs"]])),
           "statement": gaussian_statement(cmp, converged=hp.status > 0),
           "figures": [str(x) for x in paths],
           "load_average": list(os.getloadavg())}
    (out / "lumpy-posterior.json").write_text(json.dumps(rep, indent=1))
    print(json.dumps(rep, indent=1))


if __name__ == "__main__":
    main()
