"""How well must the shape be known for the interior test to mean anything? (issue 12)

The hypothesis test compares measured moments with those of a density model *in a given shape*.
A shape error changes the predicted moments like an interior change does. This study stretches
the built-in Apophis-like shape along one axis by a relative ``eps`` (0.1 m at 1e-3 on ~110 m
half-widths... see the printout) and reports the chi^2 of the homogeneous truth tested against
the homogeneous hypothesis in the stretched shape, with the Cramér–Rao covariance of the
baseline-noise perigee window (``docs/studies/interior/crb_paper-apophis-homogeneous.json``),
and the same for the bilobed truth against the bilobed hypothesis (free split and contrast).

    python -m flybyinv.studies.interior_shape
"""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

import numpy as np

from ..body import apophis_like
from ..body.shapes import MeshShape
from ..interior import ShapeContext, bilobed, fit_hypothesis, homogeneous, simulated
from ..interior.fit import chi2_significance

OUT = Path("docs/studies/interior")
"""Where the interior studies read and write (relative to the repository root, where they run)."""


def main(argv=None):
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    shape = apophis_like()
    ctx = ShapeContext(shape)
    cov = np.array(json.loads((OUT / "crb_paper-apophis-homogeneous.json").read_text())
                   ["covariance"])
    half_z = 0.5 * (ctx.bounds[1, 2] - ctx.bounds[0, 2])
    rows = []
    for truth_name, truth, hyp in (("homogeneous", homogeneous(), homogeneous()),
                                   ("bilobed", bilobed(split=0.0, contrast=0.3), bilobed())):
        data = simulated(truth.bind(ctx).raw_moments([]), cov)
        for eps in (1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2):
            v = np.array(shape.vertices) * np.array([1.0, 1.0, 1.0 + eps])
            wrong = ShapeContext(MeshShape(v, shape.faces, "stretched"))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f = fit_hypothesis(data, hyp, wrong, rng=0)
            _, z = chi2_significance(f.chi2, f.dof)
            rows.append({"truth": truth_name, "eps": eps, "dz_m": eps * half_z, "chi2": f.chi2,
                         "dof": f.dof, "exclusion_sigma": z})
            print(f"truth {truth_name:11s} stretch z by {eps:.0e} ({eps * half_z:.2e} m): "
                  f"chi2 {f.chi2:.3g} on {f.dof} dof -> true hypothesis excluded at {z:.3g} sigma",
                  flush=True)
    (OUT / "shape_error.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
