"""The corner plot of the lumpy model's sampled posterior against its Gaussian
(:mod:`flybyinv.studies.aime_lumpy`), drawn from the study's files; never recomputes.

    python -m flybyinv.report.aime_lumpy [--out docs/studies/aime]

Reads ``lumpy-posterior.json`` and ``lumpy-samples.npz`` in ``--out``, writes
``lumpy-corner.{png,pdf}`` there and adds the sentence on where the two differ (``statement``)
and the figures' paths (``figures``) to the JSON.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .corner import corner_figure, gaussian_statement


def write_lumpy_figure(out) -> dict:
    """Draw ``lumpy-corner.{png,pdf}`` in ``out`` from the study's files; the updated report."""
    out = Path(out)
    rep = json.loads((out / "lumpy-posterior.json").read_text())
    z = np.load(out / "lumpy-samples.npz")
    converged = rep["status"] > 0
    conv = "" if converged else " (NOT converged)"
    paths = corner_figure(z["samples"], [str(n) for n in z["names"]], z["x"], z["covariance"],
                          out / "lumpy-corner",
                          title=f"lumpy model, radius free: emcee{conv} (grey) vs the fit's "
                                f"Gaussian (red, 1 and 2 sigma)")
    rep["statement"] = gaussian_statement(rep["compare"], converged=converged)
    rep["figures"] = [str(x) for x in paths]
    (out / "lumpy-posterior.json").write_text(json.dumps(rep, indent=1))
    return rep


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/studies/aime")
    args = ap.parse_args(argv)
    rep = write_lumpy_figure(args.out)
    print(rep["statement"])
    print("wrote " + ", ".join(rep["figures"]))


if __name__ == "__main__":
    main()
