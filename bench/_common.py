"""Shared helpers for the benchmarks: timing and a test body built without data files."""

from __future__ import annotations

import time

import numpy as np


def best_time(fn, repeat: int = 5, number: int = 1) -> float:
    """Best wall time of ``number`` calls (s per call) over ``repeat`` rounds, after a warm-up."""
    fn()
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def ellipsoid_body(n_target: int = 20_000):
    """Uniform tri-axial ellipsoid (Table 2: 120, 250, 170 m; 4.6e10 kg) filled with ~n points."""
    from flybyinv.body.mass_model import MassModel

    a, b, c = 120.0, 250.0, 170.0
    spacing = (4.0 / 3.0 * np.pi * a * b * c / n_target) ** (1 / 3)
    g = np.arange(-b, b + spacing, spacing) + spacing / 2
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    P = np.c_[X.ravel(), Y.ravel(), Z.ravel()]
    P = P[(P[:, 0] / a) ** 2 + (P[:, 1] / b) ** 2 + (P[:, 2] / c) ** 2 <= 1]
    return MassModel(P, np.full(len(P), 4.6e10 / len(P)), name="bench-ellipsoid")


def paper_initial():
    from flybyinv.dynamics import InitialState, flyby_initial_orbit

    r0, v0 = flyby_initial_orbit(5.2504e8, 5029.0, 3.8e7)
    axis = np.array([0.3, 0.2, 0.93])
    return InitialState(r0, v0, [0.9, 0.1, -0.3, 0.2], 5.82e-5 * axis / np.linalg.norm(axis))


def best_times_interleaved(fns: dict, repeat: int = 15) -> dict:
    """Best wall time (s) of each callable in ``fns`` over ``repeat`` rounds that call them in turn.

    Interleaving exposes every contender to the same machine conditions (other processes, clock
    changes), so that ratios taken from one run stay meaningful on a busy machine. Each callable
    is called once first as a warm-up.
    """
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, np.inf)
    for _ in range(repeat):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def paper_window_campaign(name: str, method: str, draws: int, options: dict | None = None):
    """A one-estimator campaign on the paper's rubble pile, window and cadence (0-40,000 s at
    5 s, baseline noise, seed 1), parsed: the campaign the throughput benchmarks time."""
    from flybyinv.campaign.spec import parse_campaign

    est = {"name": method, "family": "inertia", "method": method}
    if options:
        est["options"] = dict(options)
    data = {"campaign": {"name": name, "scenarios": ["paper-apophis-rubble-pile"], "seed": 1,
                         "draws": int(draws)},
            "observation": {"cadence": 5.0, "window": [0.0, 40000.0]},
            "estimator": [est], "configuration": [{"name": "baseline"}]}
    return parse_campaign(data, source=name)
