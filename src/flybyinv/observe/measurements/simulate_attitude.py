"""Photometry and spacecraft images of a propagated trajectory (issue 17, items 3 and 4).

:func:`observe_photometry`: a :class:`~.simulate.MeasurementTrack` of ``kind = "photometry"``
samples the cadence where an observatory sees the body above its mask at night (as astrometry)
and the body scatters light toward it; each sample's time is the light-time corrected epoch (the
trajectory sample itself: when the light left the body). Magnitudes from
:class:`~.photometry.PhotometryModel` at the truth's reference point and attitude; noise
``N(0, mag)`` per sample plus ``N(0, night_mag)`` per observatory-night (the zero point).

:func:`observe_imaging`: ``kind = "imaging"``, a companion spacecraft at ``spacecraft``'s
relative position (``{offset_m = [x, y, z]}``: station-keeping at a fixed offset in N from the
reference point, m; or ``{table = [[t, x, y, z], ...]}`` interpolated by cubic splines) takes an
image per cadence step with its camera pointed at the reference point (:func:`camera_pointing`);
``landmarks`` surface points of the shape (:func:`select_landmarks`) are recorded where seen
(in the field, facing the camera, lit, not hidden: :mod:`.imaging`). Noise ``N(0, px)`` per
coordinate.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from ...core.observe.occlusion import sees_direction
from ...errors import TrackingError
from ..stations import sun_direction
from .base import epoch_time, measurement_model
from .imaging import Camera, LandmarkImaging, project
from .optical import night_labels
from .photometry import Photometry
from .scattering import ScatteringLaw, facets_of


def camera_pointing(sc_position, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Camera attitudes (n, 4), camera -> N, scalar first, boresight (camera z) from the
    spacecraft at ``sc_position`` (n, 3, relative to the reference point, N) toward the
    reference point, camera x horizontal with respect to ``up`` (``x = unit(up × z)``; N's x
    axis instead when the boresight is within 1e-6 rad of ``up``), ``y = z × x``."""
    p = np.atleast_2d(np.asarray(sc_position, dtype=float))
    z = -p / np.linalg.norm(p, axis=1, keepdims=True)
    up = np.broadcast_to(np.asarray(up, dtype=float), z.shape)
    x = np.cross(up, z)
    bad = np.linalg.norm(x, axis=1) < 1e-6
    x[bad] = np.cross([1.0, 0.0, 0.0], z[bad])
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = np.cross(z, x)
    M = np.stack([x, y, z], axis=2)                    # columns: camera axes in N
    return Rotation.from_matrix(M).as_quat(scalar_first=True)


def select_landmarks(shape, n: int):
    """``n`` surface points spread over ``shape`` (positions (n, 3) m and outward normals
    (n, 3), B): vertices of its mesh chosen by farthest-point sampling from the first (a
    deterministic, nearly uniform spread), each with its area-weighted vertex normal."""
    from .scattering import _mesh_arrays

    v, f, _ = _mesh_arrays(shape)
    fac = facets_of(shape)
    normals = np.zeros_like(v)
    for j in range(3):
        np.add.at(normals, f[:, j], fac.normals * fac.areas[:, None])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    n = int(min(n, v.shape[0]))
    if n < 1:
        raise TrackingError("`landmarks` must be >= 1")
    chosen = [0]
    dist = np.linalg.norm(v - v[0], axis=1)
    for _ in range(n - 1):
        k = int(np.argmax(dist))
        chosen.append(k)
        dist = np.minimum(dist, np.linalg.norm(v - v[k], axis=1))
    idx = np.array(chosen)
    return v[idx].copy(), normals[idx].copy()


def spacecraft_positions(spec, t) -> np.ndarray:
    """Relative positions (n, 3) m, N, of the spacecraft at ``t`` (s) from ``spec`` (module
    docstring)."""
    t = np.asarray(t, dtype=float)
    if not isinstance(spec, dict) or (("offset_m" in spec) == ("table" in spec)):
        raise TrackingError("`spacecraft` must be a table with `offset_m = [x, y, z]` (m, N) or "
                            "`table = [[t, x, y, z], ...]` (s, m)")
    if "offset_m" in spec:
        off = np.asarray(spec["offset_m"], dtype=float)
        if off.shape != (3,) or not np.all(np.isfinite(off)) or np.linalg.norm(off) <= 0:
            raise TrackingError(f"`spacecraft.offset_m` must be three finite numbers (m), not "
                                f"all zero, got {spec['offset_m']!r}")
        return np.tile(off, (t.size, 1))
    tab = np.asarray(spec["table"], dtype=float)
    if tab.ndim != 2 or tab.shape[1] != 4 or tab.shape[0] < 2 or np.any(np.diff(tab[:, 0]) <= 0):
        raise TrackingError("`spacecraft.table` must be rows [t, x, y, z] with increasing t")
    if t.size and (t.min() < tab[0, 0] or t.max() > tab[-1, 0]):
        raise TrackingError(f"`spacecraft.table` covers {tab[0, 0]}..{tab[-1, 0]} s, not the "
                            "track's times")
    return CubicSpline(tab[:, 0], tab[:, 1:])(t)


def night_samples(trajectory, idx, track, stations, epoch, visible):
    """``(k, codes)``: the sample indices of ``idx`` each observatory of ``track`` sees (at
    night, above its mask: ``visible(trajectory, idx, [station], track, epoch)``), in time
    order, with the observing station's code; TrackingError naming the track when none does."""
    parts = []
    for code in track.stations:
        keep = visible(trajectory, idx, [stations[code]], track, epoch)
        parts += [(int(i), code) for i in idx[keep]]
    if not parts:
        raise TrackingError(f"track {track.name!r}: no observatory of {track.stations} sees "
                            "the body at night above its mask")
    parts.sort()
    return np.array([p[0] for p in parts]), np.array([p[1] for p in parts])


def observe_photometry(trajectory, track, stations, base_model, idx, state_at, visible, *,
                       gen, z_scale, shape, extra):
    """The :class:`Photometry` of one track (module docstring); ``visible(trajectory, idx,
    stations, track, epoch)``: the mask of the samples a station sees (at night)."""
    epoch = base_model.epoch
    k, codes = night_samples(trajectory, idx, track, stations, epoch, visible)
    t = trajectory.t[k]                     # light-time corrected epochs: the samples themselves
    state = state_at(k, t)
    ep = epoch_time(base_model)
    lon = np.array([stations[c].longitude_deg for c in codes])
    session = night_labels(t, lon, ep)
    noise = track.noise
    m = Photometry(t=t, station=codes, magnitude=np.zeros(t.size), sigma_mag=noise.mag,
                   session=session, sigma_session_mag=noise.night_mag, shape=shape,
                   scattering=ScatteringLaw.from_dict(track.scattering),
                   shadowing=track.shadowing, stations=stations, model=base_model,
                   meta={**extra, "attitude_samples": k.tolist()})
    model = measurement_model(m)
    clean = model.predict(state)[:, 0]
    lit = np.isfinite(clean)
    if not np.any(lit):
        raise TrackingError(f"track {track.name!r}: the body shows no lit face to "
                            f"{track.stations}")
    if not np.all(lit):
        m, clean, k = m.take(lit), clean[lit], k[lit]
        m = replace(m, meta={**m.meta, "attitude_samples": k.tolist()})
    err = z_scale * noise.mag * gen.standard_normal(len(m))
    groups = m.groups()
    common = z_scale * noise.night_mag * gen.standard_normal(groups.max() + 1)
    err += np.where(groups >= 0, common[np.maximum(groups, 0)], 0.0)
    return m.with_values(clean + err)


def observe_imaging(trajectory, track, base_model, idx, state_at, *, gen, z_scale, shape,
                    extra):
    """The :class:`LandmarkImaging` of one track (module docstring)."""
    camera = Camera.from_dict(track.camera, where=f"track {track.name!r} camera")
    t_img = trajectory.t[idx]
    p_sc = spacecraft_positions(track.spacecraft, t_img)
    cam_q = camera_pointing(p_sc)
    lm, lm_n = select_landmarks(shape, track.landmarks)
    state = state_at(idx, t_img)
    R = np.array([Rotation.from_quat(q, scalar_first=True).as_matrix() for q in state.q])
    C = np.transpose(Rotation.from_quat(cam_q, scalar_first=True).as_matrix(), (0, 2, 1))
    sun_n = sun_direction(base_model.epoch, t_img)
    fac = facets_of(shape)
    near = None if fac.convex else np.argmin(np.linalg.norm(
        fac.centroids[None, :, :] - lm[:, None, :], axis=2), axis=1)
    rows = []
    for i in range(t_img.size):
        pos = np.einsum("ij,kj->ki", R[i], lm)                        # landmarks in N
        d = pos - p_sc[i]
        n_n = lm_n @ R[i].T
        seen = np.einsum("ki,ki->k", n_n, -d) > 0                      # facing the camera
        if track.require_lit:
            seen &= n_n @ sun_n[i] > 0
        uv, xc = project(camera, np.broadcast_to(C[i], (lm.shape[0], 3, 3)), d)
        seen &= (xc[:, 2] > 0) & (uv[:, 0] >= 0) & (uv[:, 0] < camera.width_px) \
            & (uv[:, 1] >= 0) & (uv[:, 1] < camera.height_px)
        if not fac.convex:
            seen &= _unhidden(fac, near, lm_n, R[i].T @ -p_sc[i] / np.linalg.norm(p_sc[i]))
            if track.require_lit:
                seen &= _unhidden(fac, near, lm_n, R[i].T @ sun_n[i])
        for j in np.flatnonzero(seen):
            rows.append((i, j))
    if not rows:
        raise TrackingError(f"track {track.name!r}: no landmark is ever seen")
    img = np.array([r[0] for r in rows])
    which = np.array([r[1] for r in rows])
    n = img.size
    m = LandmarkImaging(t=t_img[img], landmark=which, landmarks=lm, u=np.zeros(n),
                        v=np.zeros(n), sc_position=p_sc[img], camera_q=cam_q[img],
                        sigma_px=track.noise.px, camera=camera,
                        spacecraft=track.name,
                        model=base_model, meta={**extra, "attitude_samples":
                                                idx[img].tolist()})
    sub = type(state)(state.t[img], state.r[img], state.v[img], state.q[img], state.omega[img])
    clean = measurement_model(m).predict(sub)
    err = z_scale * track.noise.px * gen.standard_normal((n, 2))
    return m.with_values(clean + err)


def _unhidden(fac, near, normals, d_b):
    """Landmarks whose ray toward ``d_b`` (unit, B) leaves the body: the facet ``near`` each
    landmark sees ``d_b`` (:func:`~flybyinv.core.observe.occlusion.sees_direction`; a landmark
    facing away is left to the facing test)."""
    out = np.empty(fac.normals.shape[0], dtype=np.uint8)
    sees_direction(fac.triangles, fac.normals, fac.centroids, np.ascontiguousarray(d_b), out)
    return (out[near] == 1) | (normals @ d_b <= 0)
