"""Cramér–Rao covariances of (offset, ratios, degree-3 moments) for the paper's three Apophis
interiors at the paper's baseline noise on the perigee window, saved for the interior study.

    python -m flybyinv.studies.interior_crb [--window 40000] [--cadence 5]

Writes ``docs/studies/interior/crb_<case>.json`` (joint covariance of the 15 measured quantities
in :class:`flybyinv.interior.data.MomentData` layout: offset, ratios, u3). Minutes per case.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ..body.mass_model import RATIO_NAMES
from ..dynamics import time_of_perigee
from ..invert.crb import COM_NAMES, cramer_rao_bound
from ..scenarios import initial_state, load_scenario, simulate

CASES = ("paper-apophis-homogeneous", "paper-apophis-bilobed", "paper-apophis-rubble-pile")
OUT = Path("docs/studies/interior")
"""Where the interior studies read and write (relative to the repository root, where they run)."""


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--window", type=float, default=40_000.0)
    ap.add_argument("--cadence", type=float, default=5.0)
    ap.add_argument("--cases", nargs="*", default=list(CASES))
    ap.add_argument("--tag", default="", help="suffix of the output files")
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    for name in a.cases:
        t0 = time.perf_counter()
        scen = load_scenario(name)
        ini = initial_state(scen)
        tp = time_of_perigee(np.array(ini.r_c), np.array(ini.v_c), scen.orbit["gm"])
        half = 0.5 * a.window
        duration = float(np.ceil((tp + half) / 5.0) * 5.0 + 10.0)
        sim = simulate(scen.replace(propagation={"duration": duration}))
        t_peri = float(np.round((tp - half) / 5.0) * 5.0)
        window = (t_peri, t_peri + a.window)
        crb = cramer_rao_bound(sim, window=window, cadence=a.cadence, moments3=True)
        keep = [*COM_NAMES, *RATIO_NAMES, *[f"u{i}" for i in range(7)]]
        idx = [crb.names.index(k) for k in keep]
        cov = crb.covariance[np.ix_(idx, idx)]
        out = {"case": name, "window_s": list(window), "cadence_s": a.cadence,
               "noise": "paper-baseline", "names": keep, "covariance": cov.tolist(),
               "sigma": np.sqrt(np.diag(cov)).tolist(), "wall_time_s": time.perf_counter() - t0}
        (OUT / f"crb_{name}{a.tag}.json").write_text(json.dumps(out, indent=1))
        print(name, f"{out['wall_time_s']:.0f} s", np.array(out["sigma"]))


if __name__ == "__main__":
    main()
