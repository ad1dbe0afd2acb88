"""What the interior stage consumes: estimated moments with their covariance.

:class:`MomentData` is the vector of measured quantities an interior hypothesis must explain, in
one fixed layout of up to three blocks (docs/design.md §5 conventions, body frame B):

* ``offset``: centre-of-mass offset ``c`` from the reference point (3, m);
* ``ratios``: ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` about the centre of mass (5);
* ``moments3``: the seven observable coordinates ``u = B3^T (T3 / Ixx)`` (m) of the degree-3
  moments on the orthonormal basis ``B3`` of :func:`flybyinv.invert.common.moments3.observable_basis`
  (the three trace combinations ``sum m d_i |d|^2`` give no torque and are never measured).

Blocks from different estimators are taken as independent (their cross-covariance is not in the
estimate files); blocks from one estimate keep their joint covariance.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._values import frozen_array
from ..body.mass_model import RATIO_NAMES
from ..errors import InteriorError
from ..invert.common.moments3 import observable_basis
from .moments import observables

BLOCKS = ("offset", "ratios", "moments3")
BLOCK_NAMES = {"offset": ("rho_x", "rho_y", "rho_z"), "ratios": RATIO_NAMES,
               "moments3": tuple(f"u3_{k}" for k in range(7))}
BLOCK_UNITS = {"offset": "m", "ratios": "1", "moments3": "m"}


@dataclass(frozen=True)
class MomentData:
    """Measured moments and their covariance (see the module docstring for the layout).

    Attributes
    ----------
    blocks : tuple of str
        Which of ``BLOCKS`` are present, in that order.
    y : ndarray (k,)
        Values (m for the offset and degree-3 coordinates; dimensionless ratios).
    covariance : ndarray (k, k)
        Covariance of ``y`` (symmetric positive definite).
    source : str
        Where the numbers came from (file or estimator), for messages.
    meta : dict
        Free-form provenance.
    """

    blocks: tuple
    y: np.ndarray
    covariance: np.ndarray
    source: str = "estimate"
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        blocks = tuple(self.blocks)
        bad = [b for b in blocks if b not in BLOCKS]
        if bad or not blocks:
            raise InteriorError(f"{self.source}: `blocks` must be a non-empty subset of {BLOCKS}, "
                                f"got {list(blocks)}")
        blocks = tuple(b for b in BLOCKS if b in blocks)
        k = sum(len(BLOCK_NAMES[b]) for b in blocks)
        y = np.asarray(self.y, dtype=float)
        cov = np.asarray(self.covariance, dtype=float)
        if y.shape != (k,) or cov.shape != (k, k):
            raise InteriorError(f"{self.source}: blocks {list(blocks)} need `y` ({k},) and "
                                f"`covariance` ({k}, {k}); got {y.shape} and {cov.shape}")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(cov))):
            raise InteriorError(f"{self.source}: `y` and `covariance` must be finite")
        cov = 0.5 * (cov + cov.T)
        sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        try:        # Cholesky of the correlation matrix: blocks differ by ~1e8 in scale
            if np.any(sd <= 0):
                raise np.linalg.LinAlgError
            chol = sd[:, None] * np.linalg.cholesky(cov / np.outer(sd, sd))
        except np.linalg.LinAlgError:
            raise InteriorError(f"{self.source}: `covariance` is not positive definite; an "
                                "estimate whose covariance is singular cannot test a "
                                "hypothesis") from None
        object.__setattr__(self, "blocks", blocks)
        object.__setattr__(self, "y", frozen_array("y", y, (k,)))
        object.__setattr__(self, "covariance", frozen_array("covariance", cov, (k, k)))
        object.__setattr__(self, "_chol_inv", np.linalg.inv(chol))
        object.__setattr__(self, "meta", dict(self.meta))

    @property
    def names(self) -> tuple:
        return tuple(n for b in self.blocks for n in BLOCK_NAMES[b])

    @property
    def sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))

    @property
    def n(self) -> int:
        """Number of constraints."""
        return int(self.y.size)

    def predict(self, raw) -> np.ndarray:
        """The quantities of ``self.blocks`` implied by mass moments ``raw`` (20,)."""
        return predict_blocks(raw, self.blocks)

    def whiten(self, r) -> np.ndarray:
        """``L^-1 r`` with ``L L^T = covariance`` (residual or Jacobian rows)."""
        return self._chol_inv @ np.asarray(r, dtype=float)

    def to_dict(self) -> dict:
        return {"blocks": list(self.blocks), "names": list(self.names), "y": self.y.tolist(),
                "sigma": self.sigma.tolist(), "source": self.source}


_B3 = None


def _basis() -> np.ndarray:
    """``observable_basis()`` computed once (it is a constant)."""
    global _B3
    if _B3 is None:
        _B3 = observable_basis()
    return _B3


def predict_blocks(raw, blocks) -> np.ndarray:
    """Offset, ratios and degree-3 coordinates (as in :class:`MomentData`) of mass moments."""
    c, ratios, m3 = observables(raw)
    parts = {"offset": c, "ratios": ratios}
    if "moments3" in blocks:
        parts["moments3"] = _basis().T @ m3
    return np.concatenate([parts[b] for b in blocks])


def _cov_or_fail(family: str, est: dict, source: str, dim: int) -> np.ndarray:
    cov = est.get("covariance")
    if cov is None:
        reason = est.get("covariance_reason") or "no reason given"
        raise InteriorError(f"{source}: the {family} estimate has no covariance ({reason}); "
                            "a hypothesis test needs one -- rerun the inversion with an "
                            "estimator that gives it (e.g. --method batch)")
    cov = np.array(cov, dtype=float)
    if cov.shape != (dim, dim):
        raise InteriorError(f"{source}: the {family} covariance must be ({dim}, {dim}), got "
                            f"{cov.shape}")
    return cov


def from_estimate_dicts(inertia: dict | None = None, com_offset: dict | None = None, *,
                        source: str = "estimate", use_moments3: bool = True) -> MomentData:
    """:class:`MomentData` from estimate dicts (``InertiaEstimate.to_dict()``,
    ``ComOffsetEstimate.to_dict()``, or the ``inertia`` / ``com_offset`` entries that
    ``flybyinv invert --json`` prints). Raises :class:`~flybyinv.errors.InteriorError` when an
    estimate given has no covariance."""
    ys, covs, blocks = [], [], []
    if com_offset is not None:
        ys.append(np.array(com_offset["x"], dtype=float))
        covs.append(_cov_or_fail("centre-of-mass offset", com_offset, source, 3))
        blocks.append("offset")
    if inertia is not None:
        ys.append(np.array(inertia["x"], dtype=float))
        covs.append(_cov_or_fail("inertia-ratio", inertia, source, 5))
        blocks.append("ratios")
        m3 = (inertia.get("meta") or {}).get("moments3")
        if use_moments3 and m3 and m3.get("covariance") is not None:
            B = observable_basis()
            ys.append(B.T @ np.array(m3["x"], dtype=float))
            covs.append(B.T @ np.array(m3["covariance"], dtype=float) @ B)
            blocks.append("moments3")
    if not blocks:
        raise InteriorError(f"{source}: no `inertia` or `com_offset` estimate found")
    from scipy.linalg import block_diag
    return MomentData(tuple(blocks), np.concatenate(ys), block_diag(*covs), source=source)


def from_estimates(inertia=None, com_offset=None, *, use_moments3: bool = True) -> MomentData:
    """:class:`MomentData` from :class:`~flybyinv.invert.InertiaEstimate` and/or
    :class:`~flybyinv.invert.ComOffsetEstimate` objects (degree-3 moments from
    ``inertia.meta['moments3']`` when the batch fit had ``moments3=True``)."""
    return from_estimate_dicts(None if inertia is None else inertia.to_dict(),
                               None if com_offset is None else com_offset.to_dict(),
                               source=getattr(inertia or com_offset, "method", "estimate"),
                               use_moments3=use_moments3)


def read_estimate_json(path, *, use_moments3: bool = True) -> MomentData:
    """:class:`MomentData` from a JSON file as ``flybyinv invert --json`` writes it (either
    estimate may be missing; a single estimate dict with ``family`` is accepted too)."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InteriorError(f"{p}: cannot read an estimate JSON ({exc})") from None
    if not isinstance(d, dict):
        raise InteriorError(f"{p}: expected a JSON object with `inertia` and/or `com_offset`")
    if "family" in d:
        d = {"inertia" if d["family"] == "inertia" else "com_offset": d}
    return from_estimate_dicts(d.get("inertia"), d.get("com_offset"), source=str(p),
                               use_moments3=use_moments3)


def simulated(raw_truth, covariance, blocks=BLOCKS, rng=None, source="simulated") -> MomentData:
    """Moments of a known body (mass moments ``raw_truth``) with Gaussian noise of
    ``covariance`` drawn from ``rng`` (``rng=None``: noise-free, ``y`` = truth)."""
    y = predict_blocks(raw_truth, blocks)
    cov = np.asarray(covariance, dtype=float)
    if rng is not None:
        y = y + np.random.default_rng(rng).multivariate_normal(np.zeros(y.size), cov)
    return MomentData(tuple(blocks), y, cov, source=source)
