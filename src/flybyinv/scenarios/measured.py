"""A scenario's measurement tracks (``[[tracking.measurement]]``, issue 17): simulated along its
trajectory and written as the MPC's ADES (PSV: radar, astrometry), documented ECSV
(lightcurves, landmark images) and the orbit as a SPICE SPK kernel.

Noise: drawn with the tables' ``noise`` levels unless the scenario's ``observation.noise`` is
none (``flybyinv simulate --noise none``); the values' sigmas — what the ADES file reports and
the fits weight with — are always the tables' stated precision. The seed is
``observation.seed + 1`` (its own stream, so adding a measurement track leaves the state
observations' noise as it was).
"""

from __future__ import annotations

from pathlib import Path

MEASUREMENTS_FILE = "measurements.psv"
LIGHTCURVE_FILE = "lightcurves.ecsv"
IMAGES_FILE = "images.ecsv"
SPK_FILE = "trajectory.bsp"
ATTITUDE_KINDS = ("photometry", "landmark_imaging")
"""Kinds written as ECSV, not ADES."""


def observe_measurement_tracks(scenario, trajectory, com_offset, meta: dict, *,
                               draw_noise: bool, rng=None, shape=None) -> dict | None:
    """``{kind: value}`` of the scenario's measurement tracks (same-kind tracks joined), or
    None without any; ``shape``: the body's shape (photometry and imaging see it).

    Raises
    ------
    TrackingError
        Two imaging tracks (each spacecraft has its own landmark catalogue and camera).
    """
    if scenario.tracking is None or not scenario.tracking.get("measurement"):
        return None
    from ..errors import TrackingError
    from ..observe.measurements.base import join
    from ..observe.measurements.simulate import observe_measurements
    from ..observe.tracking_config import measurement_tracks_from_dict

    tracks = measurement_tracks_from_dict(scenario.tracking)
    if sum(t.kind == "imaging" for t in tracks) > 1:
        raise TrackingError(f"{scenario.source}: one imaging track per scenario (a spacecraft "
                            "with its camera and landmark catalogue)")
    seed = scenario.observation["seed"] + 1 if rng is None else rng
    out = observe_measurements(trajectory, com_offset, tracks, rng=seed, draw_noise=draw_noise,
                               meta=meta, shape=shape)
    by_kind = {}
    for values in out.values():
        for v in values:
            by_kind.setdefault(v.kind, []).append(v)
    return {kind: join(vs) for kind, vs in by_kind.items()}


def write_measurement_files(sim, folder: Path) -> dict:
    """Write ``measurements.psv`` (ADES: radar and astrometry), ``lightcurves.ecsv`` and
    ``images.ecsv`` (photometry and landmark imaging,
    :mod:`flybyinv.observe.measurements.ecsv`; the lightcurve with the truth's geometry) and
    ``trajectory.bsp`` (SPK) into ``folder`` when the simulation has measurements;
    ``{role: file name}``."""
    if not sim.measurements:
        return {}
    import numpy as np

    from ..core.observe.observables import reference_point_state
    from ..observe.measurements.ades import write_ades
    from ..observe.measurements.ecsv import write_imaging, write_lightcurve
    from ..observe.measurements.spk import write_spk

    folder = Path(folder)
    files = {}
    ades = [v for k, v in sim.measurements.items() if k not in ATTITUDE_KINDS]
    if ades:
        write_ades(folder / MEASUREMENTS_FILE, ades)
        files["measurements"] = MEASUREMENTS_FILE
    if "photometry" in sim.measurements:
        ph = sim.measurements["photometry"]
        k = np.asarray(ph.meta["attitude_samples"])
        tr = sim.trajectory
        r, _ = reference_point_state(tr.r_c[k], tr.v_c[k], tr.q[k], tr.omega[k],
                                     sim.body.com_offset)
        write_lightcurve(folder / LIGHTCURVE_FILE, ph, positions=r, attitude=tr.q[k])
        files["lightcurves"] = LIGHTCURVE_FILE
    if "landmark_imaging" in sim.measurements:
        write_imaging(folder / IMAGES_FILE, sim.measurements["landmark_imaging"])
        files["images"] = IMAGES_FILE
    write_spk(folder / SPK_FILE, sim.trajectory)
    files["spk"] = SPK_FILE
    return files
