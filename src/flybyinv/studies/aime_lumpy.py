"""Study: the lumpy model's sampled posterior against its Gaussian, as a corner plot (issue 18).

AIME's test lump scaled to the built-in shape (as tests/interior/test_interior_posterior.py),
radius free, the flyby-sized covariance of the interior tests (seeded data, rng 3); the
least-squares fit (multi-start, seed 0), then emcee from it for ``--steps`` steps (default 1,400:
not converged -- tau ~ 235 steps along the ridge asks ~12,000 -- and the figure says so). Writes
``docs/studies/aime/lumpy-posterior.json`` (std / sigma, the comparison, the sampler's message)
and ``lumpy-samples.npz`` (the samples, the fit and its covariance); the corner plot
``lumpy-corner.{png,pdf}`` and the sentence on where the two differ are drawn from those files by
:mod:`flybyinv.report.aime_lumpy` (studies/ never import report/)::

    python -m flybyinv.studies.aime_lumpy [--steps 1400] [--out docs/studies/aime]
    python -m flybyinv.report.aime_lumpy [--out docs/studies/aime]
"""

from __future__ import annotations

import argparse
import json
import os
import warnings
from pathlib import Path

import numpy as np

from ..body import apophis_like
from ..interior import ShapeContext, fit_hypothesis, lumps, simulated
from ..interior.posterior import sample_hypothesis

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


def lumpy_posterior(steps: int = 1400):
    """The fit and the sampled posterior (module docstring): ``(summary, sampled, fit)``, the
    summary JSON-able (``compare`` holds :meth:`~flybyinv.invert.common.posterior.Posterior.
    compare_gaussian`'s arrays as lists)."""
    ctx = ShapeContext(apophis_like())
    truth = lumps(1).with_fixed(**{f"lump1__{k}": v for k, v in LUMP.items()}).bind(ctx)
    data = simulated(truth.raw_moments([]), _cov(), rng=3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = fit_hypothesis(data, lumps(1), ctx, rng=0)
    hp = sample_hypothesis(data, lumps(1), ctx, rng=1, fit=fit,
                           sampler_options={"max_steps": steps, "block": 350})
    p = hp.posterior
    cmp = hp.compare()
    rep = {"names": list(p.names), "status": hp.status, "message": hp.message,
           "n_steps": p.meta["n_steps"], "n_walkers": p.meta["n_walkers"],
           "std_ratio": dict(zip(p.names, cmp["ratio_std"].tolist())),
           "skewness": dict(zip(p.names, cmp["skewness"].tolist())),
           "differs": dict(zip(p.names, [bool(b) for b in cmp["differs"]])),
           "compare": {k: np.asarray(v).tolist() for k, v in cmp.items()},
           "load_average": list(os.getloadavg())}
    return rep, hp, fit


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1400)
    ap.add_argument("--out", default="docs/studies/aime")
    args = ap.parse_args(argv)
    rep, hp, fit = lumpy_posterior(args.steps)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "lumpy-samples.npz", samples=hp.posterior.samples, x=fit.x,
             covariance=fit.covariance, names=np.array(rep["names"]))
    (out / "lumpy-posterior.json").write_text(json.dumps(rep, indent=1))
    print(json.dumps({k: v for k, v in rep.items() if k != "compare"}, indent=1))
    print(f"corner plot: python -m flybyinv.report.aime_lumpy --out {out}")


if __name__ == "__main__":
    main()
