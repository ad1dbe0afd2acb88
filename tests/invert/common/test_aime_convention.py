"""AIME's K_lm forms against the regular solid harmonics built from scipy's Legendre functions.

AIME's own code defines ``R_lm = lpmv(m, l, cos theta) / (l + m)! r^l e^{i m phi}`` (scipy's
``lpmv`` carries the Condon-Shortley phase); the real moments are Re for m >= 0 and Im of the
+|m| harmonic for m < 0. The polynomial rows of :mod:`flybyinv.invert.common.aime` must equal it
at any point to rounding (tolerance 1e-12 relative to the harmonic's scale r^l).
"""

import math

import numpy as np
from scipy.special import lpmv

from flybyinv.core.multiindex import multi_indices
from flybyinv.invert.common.aime import K2_NAMES, K3_NAMES, harmonic_forms


def _solid_harmonic(l, m, p):
    x, y, z = p
    r = math.sqrt(x * x + y * y + z * z)
    val = lpmv(abs(m), l, z / r) / math.factorial(l + abs(m)) * r ** l \
        * np.exp(1j * abs(m) * math.atan2(y, x))
    return val.real if m >= 0 else val.imag


def _monomials(p, degree):
    x, y, z = p
    return np.array([x ** a * y ** b * z ** c for a, b, c in multi_indices(degree)
                     if a + b + c == degree])


def _lm(name):
    body = name[1:]
    return int(body[0]), int(body[1:])


def test_forms_are_aimes_solid_harmonics():
    r2, r3 = harmonic_forms()
    rng = np.random.default_rng(7)
    for p in rng.normal(size=(20, 3)) * 300.0:
        scale = float(np.linalg.norm(p))
        for forms, names, degree in ((r2, K2_NAMES, 2), (r3, K3_NAMES, 3)):
            mono = _monomials(p, degree)
            for row, name in zip(forms, names):
                l, m = _lm(name)
                assert l == degree
                ref = _solid_harmonic(l, m, p)
                assert abs(row @ mono - ref) <= 1e-12 * scale ** l, name
