"""The asteroid as a mass-point cloud and its mass properties (paper Sec. 2.3, design.md)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._values import frozen_array
from ..core.multiindex import MAX_DEGREE, index_of, inertia_integrals, inertia_tensor_from_integrals

RATIO_NAMES = ("Iyy/Ixx", "Izz/Ixx", "Ixy/Ixx", "Ixz/Ixx", "Iyz/Ixx")


def normalised_ratios(inertia_tensor: np.ndarray) -> np.ndarray:
    """The paper's five ratios ``[Iyy, Izz, Ixy, Ixz, Iyz] / Ixx`` of an inertia tensor."""
    I = np.asarray(inertia_tensor, dtype=np.float64)
    return np.array([I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]) / I[0, 0]


ZERO_RATIO = 1e-9
"""A true ratio below this in magnitude (a symmetric body's off-diagonal, zero to rounding) has no
meaningful relative error; its error is the absolute error of the ratio, i.e. relative to Ixx."""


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

    Derived on construction (read-only): ``total_mass`` (kg), ``com_offset`` ``c`` (m, B; the
    vector from the reference point to the centre of mass, the paper's ``rho_c``),
    ``inertia_tensor`` about the centre of mass in B (kg m^2), and ``inertia_integrals``
    ``T_alpha = sum m d^alpha`` about the centre of mass up to degree ``MAX_DEGREE`` in the graded
    order of :mod:`flybyinv.core.multiindex`.
    """

    points: np.ndarray
    masses: np.ndarray
    name: str = "body"
    meta: dict = field(default_factory=dict)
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
        com = np.sum(m[:, None] * pts, axis=0) / total  # c = sum(m_i rho_i) / M (design.md)
        T = inertia_integrals(pts - com, m, MAX_DEGREE)
        T[index_of(1, 0, 0):index_of(1, 0, 0) + 3] = 0.0  # first moments vanish about the COM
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
            "total_mass_kg": self.total_mass,
            "com_offset_m": self.com_offset.tolist(),
            "inertia_tensor_kg_m2": self.inertia_tensor.tolist(),
            "principal_moments_kg_m2": self.principal_moments.tolist(),
            "principal_axes": self.principal_axes.T.tolist(),
            "normalised_ratios": dict(zip(RATIO_NAMES, self.normalised_ratios.tolist())),
            "meta": self.meta,
        }
