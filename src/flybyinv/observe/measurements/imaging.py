"""Spacecraft imaging: pixel coordinates of surface landmarks in a companion's camera (issue 17,
item 4; a Ramses-like spacecraft accompanying the body through the encounter).

Value :class:`LandmarkImaging`: one row per landmark seen in one image, rows of an image sharing
its time ``t`` (s past the TDB epoch). Per row: ``landmark`` (index into ``landmarks``, their
positions in B relative to the reference point, m), the measured pixel coordinates ``u``,
``v`` (px) and their 1-sigma ``sigma_px``, the spacecraft's position relative to the reference
point ``sc_position`` (N, m: its navigation) and the camera's attitude ``camera_q``
(camera -> N, scalar first: its star tracker). The :class:`Camera` is a pinhole of focal
length ``focal_length_m``, pixel pitch ``pixel_pitch_m`` and ``width_px`` x ``height_px``
pixels, its principal point at the image centre.

Model (pinhole): the landmark's line of sight from the camera and its image, with ``R`` the
body's attitude (B -> N) and ``C = R_cam^T`` (N -> camera; camera axes: x along the image rows'
``u``, y along ``v``, z the boresight)::

    d = R l - p_sc                               (N, m)
    (x, y, z) = C d,    u = u_0 + k x / z,   v = v_0 + k y / z,   k = f / pitch  (px/rad)

Partials with respect to the attitude (``q -> q ⊗ exp(dphi)``: ``d(R l) = -R [l]× dphi``) and to
the spacecraft's relative position (``dd/dp_sc = -I``)::

    d(u, v)/dphi = -k J C R [l]×,   d(u, v)/dp_sc = -k J C,   J = [[1/z, 0, -x/z^2], [0, 1/z, -y/z^2]]

The relative position being given, the pixels do not depend on the geocentric orbit (``"r"``,
``"v"`` blocks zero): imaging informs the attitude (and, were the relative trajectory fitted,
the spacecraft's position, ``"sc_position"``). Checked against a pinhole projection written in
``tests/observe/test_measurements_imaging.py``.

Which landmarks an image holds (:mod:`.simulate_attitude`): those in the field of view, facing
the camera (outward normal toward it), lit (normal toward the Sun) and, on a non-convex shape,
not hidden by another part of the body (the ray test of :mod:`flybyinv.core.observe.occlusion`
from the landmark toward the camera and the Sun). Left out: the camera's distortion (a
calibrated camera's residual distortion is sub-pixel), light time (<= 0.1 ms at 20 km) and the
body's rotation over it (< 1e-8 rad), the spacecraft's motion over the exposure.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import ClassVar

import numpy as np

from ..._values import frozen_array
from ...core.rotation import quats_to_matrices
from ...errors import ObservationFileError
from .base import MeasurementModel, Measurements, ReferenceState, register_model


@dataclass(frozen=True)
class Camera:
    """A pinhole camera: ``focal_length_m``, ``pixel_pitch_m`` (m), ``width_px``,
    ``height_px``. The defaults are of the class of Hera's Asteroid Framing Camera (1020 px,
    150 mm, 14 µm: a 5.5 deg field, 93 µrad per pixel)."""

    focal_length_m: float = 0.150
    pixel_pitch_m: float = 14e-6
    width_px: int = 1020
    height_px: int = 1020
    name: str = "framing camera"

    def __post_init__(self):
        for key in ("focal_length_m", "pixel_pitch_m"):
            v = getattr(self, key)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0):
                raise ValueError(f"camera: `{key}` must be a number > 0, got {v!r}")
            object.__setattr__(self, key, float(v))
        for key in ("width_px", "height_px"):
            v = getattr(self, key)
            if isinstance(v, bool) or not (isinstance(v, (int, np.integer)) and v > 0):
                raise ValueError(f"camera: `{key}` must be an integer > 0, got {v!r}")
            object.__setattr__(self, key, int(v))

    @property
    def scale_px(self) -> float:
        """``k = f / pitch``: pixels per radian at the boresight."""
        return self.focal_length_m / self.pixel_pitch_m

    @property
    def centre_px(self) -> tuple:
        """Principal point ``(u_0, v_0)`` (px): the image centre (pixel ``i`` spans
        ``[i, i + 1)``)."""
        return 0.5 * self.width_px, 0.5 * self.height_px

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d, *, where: str = "camera") -> Camera:
        if d is None:
            return cls()
        if isinstance(d, Camera):
            return d
        try:
            return cls(**dict(d))
        except (TypeError, ValueError) as exc:
            raise ObservationFileError(f"`{where}`: {exc}") from None


@dataclass(frozen=True, kw_only=True, repr=False)
class LandmarkImaging(Measurements):
    """Landmark pixel coordinates (module docstring). ``landmark`` (n,) int; ``landmarks``
    (k, 3) m, B; ``u``, ``v``, ``sigma_px`` (n,) px; ``sc_position`` (n, 3) m, N;
    ``camera_q`` (n, 4) camera -> N; ``camera``; ``spacecraft`` (a name)."""

    kind: ClassVar[str] = "landmark_imaging"
    dim: ClassVar[int] = 2
    component_names: ClassVar[tuple] = ("u", "v")
    units: ClassVar[tuple] = ("px", "px")

    landmark: np.ndarray
    landmarks: np.ndarray
    u: np.ndarray
    v: np.ndarray
    sc_position: np.ndarray
    camera_q: np.ndarray
    sigma_px: np.ndarray | float = 0.0
    camera: Camera = field(default_factory=Camera)
    spacecraft: str = "companion"

    def __post_init__(self):
        n = self._check_common()
        set_ = object.__setattr__
        lm = frozen_array("landmarks", self.landmarks, (-1, 3))
        set_(self, "landmarks", lm)
        idx = np.broadcast_to(np.asarray(self.landmark), (n,)).astype(np.int64).copy()
        if n and (idx.min() < 0 or idx.max() >= lm.shape[0]):
            k = int(np.argmax((idx < 0) | (idx >= lm.shape[0])))
            raise ValueError(f"`landmark` of row {k} is {idx[k]}; the catalogue holds "
                             f"{lm.shape[0]} landmarks")
        idx.setflags(write=False)
        set_(self, "landmark", idx)
        set_(self, "u", frozen_array("u", self.u, (n,)))
        set_(self, "v", frozen_array("v", self.v, (n,)))
        set_(self, "sigma_px", self._positive("sigma_px", self.sigma_px, n))
        set_(self, "sc_position", frozen_array("sc_position", self.sc_position, (n, 3)))
        cq = np.array(self.camera_q, dtype=float).reshape(n, 4)
        norm = np.linalg.norm(cq, axis=1)
        if n and not np.all(np.abs(norm - 1.0) < 1e-6):
            raise ValueError("`camera_q` must hold unit quaternions (camera -> N)")
        set_(self, "camera_q", frozen_array("camera_q", cq / norm[:, None], (n, 4)))
        if not isinstance(self.camera, Camera):
            set_(self, "camera", Camera.from_dict(self.camera))

    @property
    def values(self):
        return np.stack([self.u, self.v], axis=1)

    @property
    def sigma(self):
        return np.stack([self.sigma_px, self.sigma_px], axis=1)

    def whitener(self, floor=None):
        from ..whitening import BlockWhitener

        s = np.maximum(self.sigma_px, 1e-12 if floor is None else floor)
        return BlockWhitener.diagonal(np.stack([s, s], axis=1))

    def with_values(self, values, sigma=None):
        values = np.asarray(values)
        kw = {} if sigma is None else {"sigma_px": np.asarray(sigma)[:, 0]}
        return replace(self, u=values[:, 0], v=values[:, 1], **kw)

    def geometry_parts(self) -> tuple:
        return (self.landmark.tobytes(), self.landmarks.tobytes(), self.sc_position.tobytes(),
                self.camera_q.tobytes(), tuple(self.camera.to_dict().items()))

    @property
    def images(self) -> int:
        """Number of images (distinct times)."""
        return int(np.unique(self.t).size)


def project(camera: Camera, C, d):
    """Pinhole image of lines of sight ``d`` (n, 3) N through ``C`` (n, 3, 3) N -> camera:
    ``(uv (n, 2) px, camera coordinates (n, 3) m)``."""
    xc = np.einsum("kij,kj->ki", C, d)
    u0, v0 = camera.centre_px
    k = camera.scale_px
    uv = np.stack([u0 + k * xc[:, 0] / xc[:, 2], v0 + k * xc[:, 1] / xc[:, 2]], axis=1)
    return uv, xc


@register_model
class LandmarkImagingModel(MeasurementModel):
    """``predict``: (n, 2) pixels; ``partials``: ``{"r", "v"}`` (zero), ``"phi"``,
    ``"sc_position"`` (module docstring)."""

    kind = "landmark_imaging"
    needs_attitude = True

    def __init__(self, measurements: LandmarkImaging):
        super().__init__(measurements)
        m = measurements
        self.C = np.ascontiguousarray(np.transpose(quats_to_matrices(
            np.ascontiguousarray(m.camera_q)), (0, 2, 1)))
        self.l_b = np.ascontiguousarray(m.landmarks[m.landmark])

    def _solve(self, state):
        if state.q is None:
            raise ValueError("landmark imaging needs the attitude: ReferenceState.q")
        m = self.measurements
        R = quats_to_matrices(np.ascontiguousarray(state.q, dtype=float))
        d = np.einsum("kij,kj->ki", R, self.l_b) - m.sc_position
        uv, xc = project(m.camera, self.C, d)
        return R, uv, xc

    def predict(self, state: ReferenceState):
        return self._solve(state)[1]

    def partials(self, state: ReferenceState):
        R, _, xc = self._solve(state)
        n = len(self.measurements)
        k = self.measurements.camera.scale_px
        z = xc[:, 2]
        J = np.zeros((n, 2, 3))
        J[:, 0, 0] = J[:, 1, 1] = k / z
        J[:, 0, 2] = -k * xc[:, 0] / z ** 2
        J[:, 1, 2] = -k * xc[:, 1] / z ** 2
        JC = np.einsum("kij,kjl->kil", J, self.C)               # d(u, v)/dd, (n, 2, 3)
        lx = np.zeros((n, 3, 3))                                 # [l]×
        l_b = self.l_b
        lx[:, 0, 1], lx[:, 0, 2], lx[:, 1, 2] = -l_b[:, 2], l_b[:, 1], -l_b[:, 0]
        lx[:, 1, 0], lx[:, 2, 0], lx[:, 2, 1] = l_b[:, 2], -l_b[:, 1], l_b[:, 0]
        d_phi = -np.einsum("kij,kjl,klm->kim", JC, R, lx)
        zero = np.zeros((n, 2, 3))
        return {"r": zero, "v": zero.copy(), "phi": d_phi, "sc_position": -JC}

    def check_visible(self, state: ReferenceState) -> None:
        """Every landmark in front of the camera (z > 0)."""
        _, _, xc = self._solve(state)
        behind = ~(xc[:, 2] > 0)
        if np.any(behind):
            k = int(np.argmax(behind))
            raise ObservationFileError(f"{self.measurements.row(k)}: landmark "
                                       f"{self.measurements.landmark[k]} is behind the camera")
