"""The batch attitude fit on photometry (and imaging) vs on state vectors, same arc, same run
(issue 17: a photometry batch fit over the Goldstone passes <= 10 s).

Truth: ``apophis-2029-goldstone`` simulated once at 60 s (the real encounter, Earth J2 + Moon +
Sun, the tumbling uniform ellipsoid). The arc: its two Goldstone passes (8.8-13.1 h and
23.8-34 h after 13:30 TDB, a 30-min gap at perigee), 60 s cadence.

* state vectors: the plan's draw of seed 1 (radar position/velocity and attitude samples),
  ``invert_inertia(obs, method="batch")`` with its defaults (staged start, degree 3) — what
  ``python -m flybyinv.studies.batch_goldstone`` times;
* photometry: magnitudes every 60 s on the same samples from Palomar (675, beside Goldstone),
  0.01 mag. *A timing configuration, not an observing plan*: these passes are in California's
  daytime and after perigee the body is 14 deg from the Sun at phase ~166 deg, so ground
  photometry is impossible there (the feasible 2029 lightcurves are at night, Maunakea and
  La Palma before perigee: ``tests/invert/inertia/test_batch_measured.py``). The photometry-only fit on
  this arc is poorly conditioned (ratios' sigma ~0.5), so it is timed from the truth's start;
* photometry + imaging: the same magnitudes and a Ramses-like companion 9.4 km away imaging 100
  landmarks every 60 s (1 px), the fit started off the truth by a few sigma.

Prints the cold first photometry fit (compilation cached on disk: numba's start-up), then the
best of warm repeats of each fit, interleaved, and the ratios.

    FLYBYINV_NUM_THREADS=2 python bench/bench_photometry.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np
from _common import best_times_interleaved
from scipy.spatial.transform import Rotation

from flybyinv.invert import invert_inertia
from flybyinv.invert.inertia.batch_measured import batch_measured
from flybyinv.observe.measurements.simulate import MeasurementTrack, observe_measurements
from flybyinv.observe.noise import InstrumentNoise
from flybyinv.scenarios.simulate import build_shape
from flybyinv.studies.batch_goldstone import draw, goldstone_truth


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sim = goldstone_truth()
    obs = draw(sim, 1)
    segs = obs.meta["segments"]
    window, gaps = (segs[0][0], segs[-1][1]), [(segs[0][1] + 1.0, segs[1][0] - 1.0)]
    tracks = [MeasurementTrack("phot", "photometry", 60.0, ("675",), night_only=False,
                               min_elevation_deg=0.0, window=window, gaps=gaps,
                               noise=InstrumentNoise(mag=0.01)),
              MeasurementTrack("ramses", "imaging", 60.0, (), window=window, gaps=gaps,
                               spacecraft={"offset_m": [8000.0, 4000.0, 3000.0]},
                               landmarks=100, noise=InstrumentNoise(px=1.0))]
    out = observe_measurements(sim.trajectory, sim.body.com_offset, tracks, rng=1,
                               shape=build_shape(sim.scenario))
    phot, img = out["phot"][0], out["ramses"][0]
    tr = sim.trajectory
    t0 = float(min(phot.t[0], img.t[0]))
    i0 = int(np.searchsorted(tr.t, t0))
    truth = np.asarray(sim.body.normalised_ratios)
    orbit = {"r0": tr.r_c[i0], "v0": tr.v_c[i0], "t0": t0, "c": sim.body.com_offset}
    exact = {"q0": tr.q[i0], "omega0": tr.omega[i0], "ratios": truth}
    off = {"q0": (Rotation.from_quat(tr.q[i0], scalar_first=True)
                  * Rotation.from_rotvec([2e-3, -1e-3, 1e-3])).as_quat(scalar_first=True),
           "omega0": tr.omega[i0] * (1 + 1e-4), "ratios": truth * (1 + 1e-3)}
    print(f"arc: {len(segs)} passes, {obs.t.size} state samples; photometry {len(phot)} "
          f"magnitudes, imaging {img.images} images / {len(img)} landmark rows")

    def fit_states():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return invert_inertia(obs, method="batch", rng=1)

    def fit_phot():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return batch_measured([phot], orbit=orbit, start=exact, truth=truth)

    def fit_both():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return batch_measured([phot, img], orbit=orbit, start=off, truth=truth)

    w0 = time.perf_counter()
    est = fit_phot()
    print(f"cold first photometry fit: {time.perf_counter() - w0:.2f} s; status {est.status}, "
          f"sigma {np.array2string(np.sqrt(np.diag(est.covariance)), precision=2)}, "
          f"{est.nfev} evaluations, {est.meta['step_grid']['steps']} RK4 steps")
    est = fit_both()
    z = (est.x - truth) / np.sqrt(np.diag(est.covariance))
    print(f"photometry + imaging: status {est.status}, sigma "
          f"{np.array2string(np.sqrt(np.diag(est.covariance)), precision=2)}, error/sigma "
          f"{np.array2string(z, precision=2)}, {est.nfev} evaluations")
    times = best_times_interleaved({"state vectors": fit_states, "photometry": fit_phot,
                                    "photometry + imaging": fit_both}, repeat=args.repeat)
    for name, t in times.items():
        print(f"{name:22s} {t:7.3f} s")
    for name in ("photometry", "photometry + imaging"):
        print(f"ratio {name} / state vectors: {times[name] / times['state vectors']:.2f}")


if __name__ == "__main__":
    main()
