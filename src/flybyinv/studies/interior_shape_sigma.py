"""The interior test with the shape model's own error carried (``--shape-sigma``): which of the
paper's interiors stay distinguishable when the shape is known to 0.1, 1 or 5 m (RMS, smooth)?

    python -m flybyinv.studies.interior_shape_sigma      (minutes)

One noisy draw (seed 1) per truth at the Cramér–Rao covariance of the baseline-noise perigee
window; hypotheses homogeneous, bilobed and core-mantle.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

from ..body import apophis_like
from ..interior import (
    ShapeContext,
    bilobed,
    core_mantle,
    homogeneous,
    simulated,
    test_hypotheses,
)
from ..interior.shape_error import with_shape_error
from .interior_hypotheses import truths

OUT = Path("docs/studies/interior")
"""Where the interior studies read and write (relative to the repository root, where they run)."""
CASES = {"homogeneous": "paper-apophis-homogeneous", "bilobed": "paper-apophis-bilobed",
         "rubble-pile": "paper-apophis-rubble-pile"}


def main(argv=None):
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    shape = apophis_like()
    ctx = ShapeContext(shape)
    th, _ = truths(shape)
    for tn in ("bilobed", "rubble-pile", "homogeneous"):
        cov = np.array(json.loads((OUT / f"crb_{CASES[tn]}.json").read_text())["covariance"])
        d0 = simulated(th[tn].bind(ctx).raw_moments([]), cov, rng=1)
        for sm in (0.1, 1.0, 5.0):
            t = time.perf_counter()
            d = with_shape_error(d0, ctx, sm, n_draws=200)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = test_hypotheses(d, ctx, [homogeneous(), bilobed(), core_mantle()], rng=0)
            z = {f.name: f"{f.significance:.1f} sigma ({v})"
                 for f, v in zip(res.fits, res.verdicts.values(), strict=True)}
            print(f"truth {tn}, shape error {sm} m: {z}  [{time.perf_counter() - t:.0f} s]",
                  flush=True)
            for f in res.fits:
                if len(f.names):
                    print("    ", f.name, {n: f"{x:.4g} ± {s:.2g}"
                                          for n, x, s in zip(f.names, f.x, f.sigma, strict=True)})


if __name__ == "__main__":
    main()
