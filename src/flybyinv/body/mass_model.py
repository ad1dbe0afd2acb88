"""The asteroid as a mass-point cloud and its mass properties (paper Sec. 2.3, docs/design.md §5)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._values import frozen_array
from ..core.multiindex import (
    MAX_DEGREE,
    index_of,
    inertia_integrals,
    inertia_tensor_from_integrals,
    n_indices,
)

RATIO_NAMES = ("Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx", "Iyz/Ixx")


def normalised_ratios(inertia_tensor: np.ndarray) -> np.ndarray:
    """The paper's five ratios ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` of an inertia tensor."""
    I = np.asarray(inertia_tensor, dtype=np.float64)
    return np.array([I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]) / I[0, 0]


ZERO_RATIO = 1e-6
"""A true ratio below this in magnitude has no meaningful relative error; its error is the
absolute error of the ratio, i.e. relative to Ixx. Such a ratio is a product of inertia that is
zero to the precision of the shape: a symmetric body's (zero to rounding), or a model published in
its principal axes (the convex Apophis model's exact polyhedron products are 2e-9..1.2e-7 of Ixx,
the digits of its file), far below the 1e-4..1e-2 of the paper's Table 3."""


def ratio_errors(estimate, truth) -> tuple[np.ndarray, np.ndarray]:
    """Errors of estimated ratios in the paper's form: ``(errors (5,), absolute (5,) bool)``.

    Relative ``(x - t)/|t|``, except absolute ``x - t`` where ``|t| < ZERO_RATIO``."""
    x = np.asarray(estimate, dtype=np.float64)
    t = np.asarray(truth, dtype=np.float64)
    absolute = np.abs(t) < ZERO_RATIO
    return np.where(absolute, x - t, (x - t) / np.where(absolute, 1.0, np.abs(t))), absolute


def inertia_from_ratios(ratios, ixx: float = 1.0) -> np.ndarray:
    """Inertia tensor (3, 3) from the five ratios, scaled so that ``Ixx = ixx``."""
    ryy, rzz, rxy, rxz, ryz = np.asarray(ratios, dtype=np.float64)
    return ixx * np.array([[1.0, rxy, rxz], [rxy, ryy, ryz], [rxz, ryz, rzz]])


@dataclass(frozen=True)
class MassProperties:
    """Exact mass properties of a solid (a uniform polyhedron or ellipsoid, or given numbers).

    Attributes
    ----------
    total_mass : float
        kg.
    volume : float
        m^3.
    com_offset : ndarray (3,)
        Centre of mass relative to the reference point, in B (m): the ``c`` of docs/design.md §5.
    inertia_tensor : ndarray (3, 3)
        About the centre of mass, B axes, kg m^2 (``I_xy = -integral of rho x y``).
    inertia_integrals : ndarray (35,) or None
        ``T_alpha = integral rho d^alpha dV`` about the centre of mass up to degree 4 (kg
        m^|alpha|), graded order; first moments exactly 0. None where not known.
    source : str
        How they were obtained (``"polyhedron"``, ``"closed form"``, ``"inertia"``, ...).
    """

    total_mass: float
    volume: float
    com_offset: np.ndarray
    inertia_tensor: np.ndarray
    inertia_integrals: np.ndarray | None = None
    source: str = "exact"
    meta: dict = field(default_factory=dict)

    @property
    def normalised_ratios(self) -> np.ndarray:
        """The paper's five ratios ``Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx, Iyz/Ixx``."""
        return normalised_ratios(self.inertia_tensor)

    @property
    def principal_moments(self) -> np.ndarray:
        """Principal moments A <= B <= C (kg m^2)."""
        return np.linalg.eigvalsh(self.inertia_tensor)

    @property
    def bulk_density(self) -> float:
        """``M / V`` (kg/m^3)."""
        return self.total_mass / self.volume


@dataclass(frozen=True, slots=True)
class MassModel:
    """A rigid body as N mass points in its body frame B.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Mass-point positions ``rho_i`` in B relative to the shape's reference point (m).
    masses : ndarray, shape (n,)
        Point masses ``m_i`` (kg), all > 0.
    name : str
        Human-readable label (shape + density model).
    meta : dict
        Provenance: shape source, density model and parameters, grid spacing, seed.
    exact : MassProperties, optional
        Exact mass properties of the solid the cloud stands for (a polyhedron, a closed form, or
        numbers the user gave), with ``inertia_integrals`` to degree ``MAX_DEGREE``. When given,
        they *are* the body: ``com_offset``, ``inertia_tensor`` and ``inertia_integrals`` come
        from them, and the points are only an approximation of it (figures; the direct sum refuses
        such a body, see :func:`flybyinv.dynamics.propagate`). ``total_mass`` must equal the
        masses' sum to 1e-12.

    Derived on construction (read-only): ``total_mass`` (kg), ``com_offset`` ``c`` (m, B; the
    vector from the reference point to the centre of mass, the paper's ``rho_c``),
    ``inertia_tensor`` about the centre of mass in B (kg m^2), and ``inertia_integrals``
    ``T_alpha = sum m d^alpha`` about the centre of mass up to degree ``MAX_DEGREE`` in the graded
    order of :mod:`flybyinv.core.multiindex` -- the cloud's own sums, or ``exact``'s values;
    :attr:`moments_source` says which (``"cloud"`` or e.g. ``"polyhedron"``).
    """

    points: np.ndarray
    masses: np.ndarray
    name: str = "body"
    meta: dict = field(default_factory=dict)
    exact: MassProperties | None = None
    total_mass: float = field(init=False)
    com_offset: np.ndarray = field(init=False)
    inertia_tensor: np.ndarray = field(init=False)
    inertia_integrals: np.ndarray = field(init=False)

    def __post_init__(self):
        pts = frozen_array("points", self.points, (-1, 3))
        m = frozen_array("masses", self.masses, (pts.shape[0],))
        if pts.shape[0] < 4:
            raise ValueError(f"`points` must hold at least 4 mass points, got {pts.shape[0]}")
        if np.any(m <= 0):
            raise ValueError("`masses` must all be positive")
        total = float(np.sum(m))
        if self.exact is None:
            com = np.sum(m[:, None] * pts, axis=0) / total  # c = sum(m_i rho_i) / M (docs/design.md §5)
            T = inertia_integrals(pts - com, m, MAX_DEGREE)
            T[index_of(1, 0, 0):index_of(1, 0, 0) + 3] = 0.0  # first moments vanish about the COM
        else:
            ex = self.exact
            if not isinstance(ex, MassProperties) or ex.inertia_integrals is None:
                raise ValueError("`exact` must be MassProperties with `inertia_integrals`")
            if ex.inertia_integrals.shape != (n_indices(MAX_DEGREE),):
                raise ValueError(f"`exact.inertia_integrals` must hold the "
                                 f"{n_indices(MAX_DEGREE)} integrals of degree <= {MAX_DEGREE}")
            if abs(ex.total_mass - total) > 1e-12 * total:
                raise ValueError(f"`exact.total_mass` ({ex.total_mass:.15g} kg) differs from "
                                 f"the sum of `masses` ({total:.15g} kg)")
            total, com, T = float(ex.total_mass), np.array(ex.com_offset), np.array(
                ex.inertia_integrals)
        set_ = object.__setattr__
        set_(self, "points", pts)
        set_(self, "masses", m)
        set_(self, "total_mass", total)
        set_(self, "com_offset", frozen_array("com_offset", com, (3,)))
        set_(self, "inertia_integrals", frozen_array("inertia_integrals", T, (T.size,)))
        set_(self, "inertia_tensor",
             frozen_array("inertia_tensor", inertia_tensor_from_integrals(T), (3, 3)))
        set_(self, "meta", dict(self.meta))

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def moments_source(self) -> str:
        """``"cloud"`` (the points' own sums) or the exact source (``"polyhedron"``, ...)."""
        return "cloud" if self.exact is None else self.exact.source

    def cloud_model(self) -> MassModel:
        """The same points as a body of their own: mass properties are the cloud's sums."""
        if self.exact is None:
            return self
        meta = dict(self.meta, moments_source="cloud")
        return MassModel(self.points, self.masses, self.name, meta)

    @property
    def points_about_com(self) -> np.ndarray:
        """``d_i = rho_i - c`` (n, 3), m, in B."""
        return self.points - self.com_offset

    @property
    def principal_moments(self) -> np.ndarray:
        """Principal moments A <= B <= C (kg m^2)."""
        return np.linalg.eigvalsh(self.inertia_tensor)

    @property
    def principal_axes(self) -> np.ndarray:
        """Columns are the unit principal axes in B, ordered as :attr:`principal_moments`,
        forming a right-handed frame."""
        _, vecs = np.linalg.eigh(self.inertia_tensor)
        if np.linalg.det(vecs) < 0:
            vecs[:, 2] *= -1.0
        return vecs

    @property
    def normalised_ratios(self) -> np.ndarray:
        """The paper's five ratios ``Iyy/Ixx, Izz/Ixx, Ixy/Ixx, Ixz/Ixx, Iyz/Ixx``."""
        return normalised_ratios(self.inertia_tensor)

    def to_dict(self) -> dict:
        """Mass properties as plain JSON-ready values (SI units)."""
        return {
            "name": self.name,
            "n_points": self.n_points,
            "moments_source": self.moments_source,
            "points_role": ("the mass model (its own sums)" if self.exact is None else
                            f"an illustration only: the mass properties are the solid's "
                            f"({self.moments_source}); the direct sum flies cloud_model()"),
            "total_mass_kg": self.total_mass,
            "com_offset_m": self.com_offset.tolist(),
            "inertia_tensor_kg_m2": self.inertia_tensor.tolist(),
            "principal_moments_kg_m2": self.principal_moments.tolist(),
            "principal_axes": self.principal_axes.T.tolist(),
            "normalised_ratios": dict(zip(RATIO_NAMES, self.normalised_ratios.tolist())),
            "meta": self.meta,
        }
