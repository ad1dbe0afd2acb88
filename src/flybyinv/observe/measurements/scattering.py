"""The scattering law of the photometry model and the facets of its shape (issue 17, item 3).

Disc-integrated brightness as lightcurve-inversion codes compute it (Kaasalainen, Torppa &
Muinonen 2001, Icarus 153, 37, Eqs. 13-14; Kaasalainen & Torppa 2001, Icarus 153, 24): the body
is a closed triangle mesh in B, each facet of area ``A_j`` and outward normal ``n_j``; with unit
vectors ``s`` (to the Sun) and ``o`` (to the observer) in B, ``mu0 = n . s``, ``mu = n . o`` and
the phase angle ``alpha = acos(s . o)``::

    S(mu, mu0, alpha) = f(alpha) [mu mu0 / (mu + mu0) + c mu mu0]      Lommel–Seeliger + Lambert
    f(alpha)          = 1 + A0 exp(-alpha / D) + k alpha                 phase function (Eq. 14)
    L                 = sum_j A_j S(mu_j, mu0_j, alpha)   over facets lit and visible   (m^2)
    m = m0 - 2.5 log10(L / 1 m^2) + 5 log10(r_sun Delta / au^2)                      (mag)

``c`` (``lambert_weight``, Kaasalainen et al.'s 0.1 by default) mixes in the Lambert term;
``r_sun`` and ``Delta`` are the body's distances to the Sun and the observer. ``m0``
(``zero_point_mag``) is the magnitude of one square metre of Lommel–Seeliger area at 1 au from
both: 30.87 makes a 340 m sphere's zero-phase ``H = 19.1`` (Apophis' ``H = 19.09``). The
defaults ``A0 = 0`` and ``k = 0`` (f = 1) leave out the phase function's own shape: it changes
the magnitudes with the phase angle alone, not with the attitude, and a fit of real data would
fit ``A0, D, k`` (or take them from a phase curve) — here truth and fit share the law.

"Lit and visible": for a convex mesh exactly ``mu > 0 and mu0 > 0``. A non-convex mesh also
shades and hides facets behind other parts of itself; ``shadowing="rays"`` tests each facet's
centroid toward the Sun and the observer against every other triangle
(:mod:`flybyinv.core.observe.occlusion`), ``"auto"`` (default) does that when the mesh is not
convex (its volume below its convex hull's by more than 1e-9). Ignoring it on the built-in
apophis-like shape costs 0.02-0.03 mag RMS at phase angles below 60 deg, 0.07-0.10 mag at
90-150 deg (up to 0.47 mag; docs/measurements.md) — far above 0.01 mag photometry.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import asdict, dataclass

import numpy as np

from ...core.observe.photometry import facet_geometry
from ...errors import ObservationFileError

SHADOWING = ("auto", "none", "rays")


@dataclass(frozen=True)
class ScatteringLaw:
    """Lommel–Seeliger + Lambert scattering with an exponential-linear phase function (module
    docstring). ``lambert_weight`` c (>= 0), ``phase_a0`` A0 (>= 0), ``phase_d_rad`` D (rad,
    > 0), ``phase_k_per_rad`` k (1/rad), ``zero_point_mag`` m0 (mag)."""

    lambert_weight: float = 0.1
    phase_a0: float = 0.0
    phase_d_rad: float = 0.1
    phase_k_per_rad: float = 0.0
    zero_point_mag: float = 30.87

    def __post_init__(self):
        for name in ("lambert_weight", "phase_a0", "phase_d_rad", "phase_k_per_rad",
                     "zero_point_mag"):
            value = getattr(self, name)
            if isinstance(value, bool) or not (isinstance(value, (int, float))
                                               and math.isfinite(value)):
                raise ValueError(f"scattering law: `{name}` must be a finite number, got "
                                 f"{value!r}")
            object.__setattr__(self, name, float(value))
        if self.lambert_weight < 0 or self.phase_a0 < 0 or self.phase_d_rad <= 0:
            raise ValueError("scattering law: `lambert_weight` and `phase_a0` must be >= 0 and "
                             "`phase_d_rad` > 0")

    name = "lommel-seeliger+lambert"

    def phase(self, alpha):
        """``f(alpha)`` and ``df/dalpha`` (alpha in rad)."""
        alpha = np.asarray(alpha, dtype=float)
        e = self.phase_a0 * np.exp(-alpha / self.phase_d_rad)
        return 1.0 + e + self.phase_k_per_rad * alpha, -e / self.phase_d_rad \
            + self.phase_k_per_rad

    def to_dict(self) -> dict:
        return {"law": self.name, **asdict(self)}

    @classmethod
    def from_dict(cls, d, *, where: str = "scattering") -> ScatteringLaw:
        if d is None:
            return cls()
        if isinstance(d, ScatteringLaw):
            return d
        if not isinstance(d, dict):
            raise ObservationFileError(f"`{where}` must be a table, got {d!r}")
        d = dict(d)
        law = d.pop("law", cls.name)
        if law != cls.name:
            raise ObservationFileError(f"`{where}.law` is {law!r}; this flybyinv knows "
                                       f"{cls.name!r}")
        try:
            return cls(**d)
        except (TypeError, ValueError) as exc:
            raise ObservationFileError(f"`{where}`: {exc}") from None


@dataclass(frozen=True, eq=False)
class Facets:
    """The facets of a shape, in B: ``normals`` (m, 3), ``areas`` (m,) m^2, ``centroids``
    (m, 3) m, ``triangles`` (m, 3, 3) m, ``convex`` (bool), ``key`` (a digest of the mesh)."""

    normals: np.ndarray
    areas: np.ndarray
    centroids: np.ndarray
    triangles: np.ndarray
    convex: bool
    key: str
    name: str = "mesh"


def _mesh_arrays(shape):
    """``(vertices, faces, name)`` of a MeshShape, an Ellipsoid (its icosphere mesh), a trimesh
    or a ``(vertices, faces)`` pair."""
    if hasattr(shape, "vertices") and hasattr(shape, "faces"):
        return np.asarray(shape.vertices, float), np.asarray(shape.faces), getattr(
            shape, "name", "mesh")
    if hasattr(shape, "mesh"):
        mesh = shape.mesh
        return np.asarray(mesh.vertices, float), np.asarray(mesh.faces), getattr(
            shape, "name", "shape")
    try:
        v, f = shape
    except (TypeError, ValueError):
        raise TypeError("`shape` must be a MeshShape, an Ellipsoid, a trimesh or a (vertices, "
                        f"faces) pair, got {type(shape).__name__}") from None
    return np.asarray(v, float), np.asarray(f), "mesh"


def _is_convex(vertices, faces, volume) -> bool:
    import trimesh

    hull = trimesh.Trimesh(vertices, faces, process=False).convex_hull
    return bool(volume >= hull.volume * (1.0 - 1e-9))


_FACETS: dict = {}


def facets_of(shape) -> Facets:
    """The :class:`Facets` of ``shape`` (module docstring), cached by the mesh's digest."""
    if isinstance(shape, Facets):
        return shape
    v, f, name = _mesh_arrays(shape)
    v = np.ascontiguousarray(v, dtype=np.float64)
    f = np.ascontiguousarray(f, dtype=np.int64)
    key = hashlib.sha256(v.tobytes() + f.tobytes()).hexdigest()[:16]
    if key not in _FACETS:
        normals, areas, centroids = facet_geometry(v, f)
        volume = float(np.sum(np.einsum("ij,ij->i", centroids, normals) * areas) / 3.0)
        if not volume > 0:
            raise ValueError(f"shape {name!r}: the mesh encloses no volume or is inside out")
        tri = np.ascontiguousarray(v[f])
        if len(_FACETS) >= 8:
            _FACETS.pop(next(iter(_FACETS)))
        _FACETS[key] = Facets(normals, areas, centroids, tri, _is_convex(v, f, volume), key,
                              str(name))
    return _FACETS[key]


def lit_visible_mask(facets: Facets, sun_b, obs_b, shadowing: str):
    """The per-sample facet mask for :func:`~flybyinv.core.observe.photometry.scattered_area`:
    an empty array (no mask) for ``"none"`` or a convex mesh under ``"auto"``, else the ray test."""
    if shadowing not in SHADOWING:
        raise ValueError(f"`shadowing` must be one of {SHADOWING}, got {shadowing!r}")
    if shadowing == "none" or (shadowing == "auto" and facets.convex):
        return np.zeros((0, 0), dtype=np.uint8)
    from ...core.observe.occlusion import lit_and_visible

    return lit_and_visible(facets.triangles, facets.normals, facets.centroids,
                           np.ascontiguousarray(sun_b), np.ascontiguousarray(obs_b))
