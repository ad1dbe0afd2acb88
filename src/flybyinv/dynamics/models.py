"""Strategy objects: which gravity model, which translation model, which integrator.

They carry their settings and capability flags; :func:`flybyinv.dynamics.propagate` checks them
before any kernel runs. String aliases (``"moments"``, ``"direct-sum"``, ``"rk4"``, ``"dop853"``)
are accepted by :func:`gravity_from_name` / :func:`integrator_from_name` for the CLI and TOML.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.multiindex import MAX_DEGREE


@dataclass(frozen=True, slots=True)
class MassMomentGravity:
    """Earth point mass acting on the body's inertia integrals up to ``degree`` (0..4).

    Degree 0 is a point-mass body (no torque); 2 is the MacCullagh quadrupole; 4 (default) agrees
    with the direct sum to rounding at flyby distances. Cost independent of the cloud size.
    """

    degree: int = MAX_DEGREE
    kind: str = "mass-moments"

    def __post_init__(self):
        if not isinstance(self.degree, (int, np.integer)) or not 0 <= self.degree <= MAX_DEGREE:
            raise ValueError(f"`degree` must be an integer in 0..{MAX_DEGREE}, got {self.degree!r}")


@dataclass(frozen=True, slots=True)
class DirectSumGravity:
    """The paper's mass-point cloud sum (Eqs. 1–2): exact for the cloud, cost ∝ points."""

    kind: str = "direct-sum"


@dataclass(frozen=True, slots=True)
class RK4:
    """Fixed-step classical Runge–Kutta, the paper's integrator (step ``dt`` s, default 5 s)."""

    dt: float = 5.0
    adaptive: bool = False

    def __post_init__(self):
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"`dt` must be a positive finite number of seconds, got {self.dt!r}")


@dataclass(frozen=True, slots=True)
class DOP853:
    """Adaptive Dormand–Prince 8(5,3) with dense output, for reference accuracy.

    ``rtol`` is relative; ``atol`` defaults to ``rtol`` times the size of each block of the initial
    state (``|r_c|``, ``|v_c|``, 1 for q, ``|omega|``), i.e. a mixed norm in which every block is held to
    ``rtol`` of its own scale. ``max_step`` (s) bounds the step (default: unbounded, as scipy).
    """

    rtol: float = 1e-13
    atol: float | None = None
    max_step: float = math.inf
    max_steps: int = 2_000_000
    adaptive: bool = True

    def __post_init__(self):
        if not (math.isfinite(self.rtol) and 2.3e-16 <= self.rtol < 1):
            raise ValueError(f"`rtol` must be in [2.3e-16, 1), got {self.rtol!r}")
        if self.atol is not None and not (math.isfinite(self.atol) and self.atol > 0):
            raise ValueError(f"`atol` must be positive and finite, got {self.atol!r}")
        if not self.max_step > 0:
            raise ValueError(f"`max_step` must be positive, got {self.max_step!r}")

    def atol_vector(self, y0: np.ndarray) -> np.ndarray:
        if self.atol is not None:
            return np.full(13, float(self.atol))
        block = [max(float(np.linalg.norm(y0[a:b])), 1e-300) for a, b in ((0, 3), (3, 6), (10, 13))]
        scales = np.concatenate([np.full(3, block[0]), np.full(3, block[1]), np.ones(4),
                                 np.full(3, block[2])])
        return self.rtol * scales


TRANSLATIONS = ("coupled", "kepler")


def gravity_from_name(name: str, degree: int = MAX_DEGREE):
    """``"moments"`` / ``"mass-moments"`` or ``"direct-sum"`` → a gravity model."""
    if name in ("moments", "mass-moments"):
        return MassMomentGravity(degree)
    if name == "direct-sum":
        return DirectSumGravity()
    raise ValueError(f"unknown gravity model {name!r}; allowed: 'mass-moments', 'direct-sum'")


def integrator_from_name(name: str, **settings):
    """``"rk4"`` (``dt=``) or ``"dop853"`` (``rtol=``, ``atol=``, ``max_step=``) → integrator."""
    if name == "rk4":
        return RK4(**settings)
    if name == "dop853":
        return DOP853(**settings)
    raise ValueError(f"unknown integrator {name!r}; allowed: 'rk4', 'dop853'")
