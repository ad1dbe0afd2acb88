"""interior/: from estimated moments to the interior (issue 12).

Consumes the estimates of :mod:`flybyinv.invert` (offset, inertia ratios, degree-3 moments with
their covariance) and a shape, and answers what a planetary scientist asks of them:

* :func:`test_hypotheses` -- fit density hypotheses (:mod:`.hypotheses`: homogeneous,
  core-mantle, bilobed, lumps, rubble pile) and report chi^2, p-value, AIC/BIC, fitted
  parameters with sigma and which are excluded at what significance;
* :func:`fit_hypothesis` -- one hypothesis, e.g. the lumpy model ``lumps(n)``;
* :func:`fem_map` -- a finite-element density map with posterior sigma per cell and the
  resolution matrix (which density patterns the moments see).

Every hypothesis is piecewise uniform and its moments are exact (:mod:`.moments`: polyhedra,
clipped polyhedra and balls; no point clouds). Frame B, SI units, reference point at the B
origin (docs/design.md §3, §5).
"""

from .compare import HypothesisTest, default_hypotheses, test_hypotheses
from .data import MomentData, from_estimates, read_estimate_json, simulated
from .fem import CellModel, DensityMap, cell_model, fem_map
from .fit import FIT_STATUS, HypothesisFit, fit_hypothesis
from .hypotheses import Hypothesis, ShapeContext
from .registry import HYPOTHESES, bilobed, core_mantle, homogeneous, lumps, rubble_pile

__all__ = ["FIT_STATUS", "HYPOTHESES", "CellModel", "DensityMap", "Hypothesis", "HypothesisFit",
           "HypothesisTest", "MomentData", "ShapeContext", "bilobed", "cell_model",
           "core_mantle", "default_hypotheses", "fem_map", "fit_hypothesis", "from_estimates",
           "homogeneous", "lumps", "read_estimate_json", "rubble_pile", "simulated",
           "test_hypotheses"]
