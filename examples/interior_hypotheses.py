"""
Testing interior hypotheses against an estimate
===============================================

A bilobed Apophis (one lobe 30 % denser than the other) seen through an estimate with a
flyby-like covariance — the centre-of-mass offset, the five inertia ratios and the seven
observable degree-3 moments, at roughly the Cramér–Rao bound of the paper's baseline noise — is
tested against a homogeneous, a core–mantle and a bilobed interior on the built-in shape. Each
hypothesis is fitted (exact moments, multi-started) and judged by its chi-square p-value; the
homogeneous body is excluded, the bilobed one is consistent. The figure shows each
hypothesis's chi-square against the 99.7 % bound of its degrees of freedom.

Run:  python examples/interior_hypotheses.py
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import chi2

from flybyinv.body import apophis_like
from flybyinv.interior import (
    ShapeContext,
    bilobed,
    core_mantle,
    homogeneous,
    simulated,
    test_hypotheses,
)

# 1-sigma of (offset m, ratios, observable degree-3 moments m): the size of the bound of a
# 40,000 s perigee window under the paper's baseline noise (docs/interior.md)
sigma = np.r_[[0.3, 0.26, 0.17], [4e-7, 3e-7, 9e-8, 3e-8, 9e-8],
              [10.0, 8.5, 8.0, 11.5, 2.8, 7.8, 2.1]]
cov = np.diag(sigma**2)

ctx = ShapeContext(apophis_like())
truth = bilobed(split=0.0, contrast=0.3).bind(ctx)          # the body the estimate comes from
data = simulated(truth.raw_moments([]), cov, rng=1)         # one noisy estimate of its moments

result = test_hypotheses(data, ctx, [homogeneous(), core_mantle(), bilobed()], rng=0,
                         n_starts=2)
print(result.summary())

fits = result.fits
names = [f.name for f in fits]
values = [f.chi2 for f in fits]
bounds = [chi2.ppf(0.997, f.dof) for f in fits]
fig, ax = plt.subplots(figsize=(6.4, 3.2))
ax.bar(names, values, color="tab:blue", label="chi-square of the best fit")
ax.scatter(names, bounds, color="tab:red", marker="_", s=800, label="99.7 % bound")
ax.set_yscale("log")
ax.set_ylabel("chi-square")
ax.set_title("Which interiors the estimate allows")
ax.legend(fontsize=8)
fig.tight_layout()
plt.show()
