"""The 2029 photometry + imaging set-up of the batch attitude fit (issue 17 item 6), shared by its
test (``tests/invert/inertia/test_batch_measured.py``, whose docstring states the plan) and its
calibration study (:mod:`flybyinv.studies.batch_measured`).

Truth: ``apophis-2029-goldstone`` simulated once at 60 s; ground photometry at night
(Maunakea, Haleakala, La Palma; 300 s, 0.01 mag + 0.02 mag per observatory-night) and a
Ramses-like companion's images (100 landmarks, 600 s, 1 px) over the 34 h arc; the fit's start
off the truth (attitude 2 mrad, angular velocity 1e-4 relative, ratios 1e-3 relative) with the
truth's orbit and offset given.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from ..observe.measurements.simulate import MeasurementTrack, observe_measurements
from ..observe.noise import InstrumentNoise
from ..scenarios import load_scenario, simulate
from ..scenarios.simulate import build_shape

OFFSET_M = [8000.0, 4000.0, 3000.0]
"""The companion's fixed offset from the body (m, N frame): 9.4 km."""


def tracks():
    """Ground photometry at three observatories and the companion's landmark imaging."""
    return [MeasurementTrack("lightcurves", "photometry", 300.0, ("568", "F51", "950"),
                             noise=InstrumentNoise(mag=0.01, night_mag=0.02)),
            MeasurementTrack("ramses", "imaging", 600.0, (), spacecraft={"offset_m": OFFSET_M},
                             landmarks=100, noise=InstrumentNoise(px=1.0))]


def make_plan():
    """``(sim, shape, clean values {kind: value}, orbit, start, truth ratios)``."""
    sc = load_scenario("apophis-2029-goldstone").replace(
        propagation={"output_step": 60.0}, observation={"cadence": 60.0})
    sim = simulate(sc)
    shape = build_shape(sc)
    out = observe_measurements(sim.trajectory, sim.body.com_offset, tracks(), rng=0,
                               draw_noise=False, shape=shape)
    clean = {v.kind: v for vs in out.values() for v in vs}
    tr = sim.trajectory
    t0 = min(float(v.t[0]) for v in clean.values())
    i0 = int(np.searchsorted(tr.t, t0))
    orbit = {"r0": tr.r_c[i0], "v0": tr.v_c[i0], "t0": float(tr.t[i0]),
             "c": np.asarray(sim.body.com_offset)}
    truth = np.asarray(sim.body.normalised_ratios)
    q0 = (Rotation.from_quat(tr.q[i0], scalar_first=True)
          * Rotation.from_rotvec([2e-3, -1e-3, 1e-3])).as_quat(scalar_first=True)
    start = {"q0": q0, "omega0": tr.omega[i0] * (1 + 1e-4), "ratios": truth * (1 + 1e-3)}
    return sim, shape, clean, orbit, start, truth


def noisy(value, rng):
    """A noise draw of ``value`` by its own law: white per sample (and per component), plus
    the photometric zero point per observatory-night."""
    s = value.sigma
    err = s * rng.standard_normal(s.shape)
    if value.kind == "photometry" and value.sigma_session_mag:
        g = value.groups()
        common = value.sigma_session_mag * rng.standard_normal(g.max() + 1)
        err[:, 0] += np.where(g >= 0, common[np.maximum(g, 0)], 0.0)
    return value.with_values(value.values + err)
