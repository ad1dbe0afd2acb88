"""Cost of the Fig. 10 readings (issue 21): one fit per reading, swarm against closed form, and
the small readings campaign that ``flybyinv reproduce`` runs.

Measures, on the paper's rubble pile and window (0-40,000 s at 5 s, baseline noise, one draw):

1. the wall time of ``invert_inertia(method="paper-pso")`` for each reading of the built-in
   ``paper-fig10-readings`` campaign with the swarm (``search="pso"``, the paper's 2000
   iterations and 50 particles, converging in ~400) and in closed form (``search="exact"``),
   best of ``--repeat``;
2. ``--campaign``: the small readings campaign (10 draws) end to end on 2 local workers and its
   report (:func:`flybyinv.studies.fig10.run_fig10`, :func:`fig10_results`,
   :func:`~flybyinv.report.fig10_readings.write_fig10_report`): what ``flybyinv reproduce``
   adds to its Section 3.3.

Usage::

    python bench/bench_fig10.py [--repeat 3] [--campaign]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

from _common import best_time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--campaign", action="store_true")
    args = ap.parse_args()

    from flybyinv.invert import invert_inertia
    from flybyinv.observe import NoiseModel, observe
    from flybyinv.report.fig10_readings import write_fig10_report
    from flybyinv.scenarios import load_scenario, simulate
    from flybyinv.studies.fig10 import fig10_campaign, fig10_results, fig10_store, run_fig10

    sc = load_scenario("paper-apophis-rubble-pile").replace(
        propagation={"duration": 40000.0}, observation={"window": [0.0, 40000.0]})
    sim = simulate(sc)
    obs = observe(sim.trajectory, sim.body.com_offset, cadence=5.0, window=(0.0, 40000.0),
                  noise=NoiseModel.paper_baseline(), rng=1)
    print(f"{'reading':<12} {'pso (s)':>9} {'exact (s)':>10}")
    for e in fig10_campaign(full=True).estimators:
        if e.options.get("search") == "exact":
            continue
        opts = dict(e.options)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t_pso = best_time(lambda o=opts: invert_inertia(obs, rng=0, **o), args.repeat)
            t_ex = best_time(lambda o=opts: invert_inertia(obs, rng=0, search="exact", **o),
                             args.repeat)
        print(f"{e.name:<12} {t_pso:9.3f} {t_ex:10.4f}")
    if args.campaign:
        with tempfile.TemporaryDirectory() as tmp:
            t0, c0 = time.perf_counter(), time.process_time()
            run = run_fig10(Path(tmp), workers=2, progress=False)
            t1 = time.perf_counter()
            write_fig10_report(fig10_results(fig10_store(tmp)), Path(tmp) / "report")
            t2 = time.perf_counter()
        print(f"small readings campaign: {run.ran} draws in {t1 - t0:.1f} s (2 workers), "
              f"report {t2 - t1:.1f} s; parent CPU {time.process_time() - c0:.1f} s")


if __name__ == "__main__":
    main()
