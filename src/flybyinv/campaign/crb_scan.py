"""Cramér–Rao bounds of a campaign's configurations and the scan behind the required-accuracy map.

The Fisher information of independent Gaussian data is a sum over sources, and a source's
information scales as ``1 / level^2`` (its sigmas are ``level × |x|`` for relative noise, the
level itself for absolute noise). So four bounds per (window, cadence, kind) at level 1, one per
source (:func:`flybyinv.invert.crb.cramer_rao_bound` with ``data=(source,)``), give the bound of
any combination of levels: ``F = sum_s F_s / level_s^2``. A source with level 0 is perfect data
(infinite information in its directions): no finite Fisher matrix represents it, so such a
configuration gets no bound (stored as NULL) rather than a wrong one.
"""

from __future__ import annotations

import warnings

import numpy as np

from ._fields import SOURCES
from .store import OFFSET_PARAMS, RATIO_PARAMS


def inverse_information(F: np.ndarray) -> np.ndarray:
    """``F^-1`` by SVD of the diagonally scaled matrix; inf on unobservable directions."""
    d = np.sqrt(np.abs(np.diag(F)))
    d[d == 0] = 1.0
    U, s, Vt = np.linalg.svd(F / np.outer(d, d))
    keep = s > 1e-14 * s[0]
    cov = (Vt.T[:, keep] / s[keep]) @ U[:, keep].T / np.outer(d, d)
    if not np.all(keep):
        bad = np.abs(Vt[~keep]).max(axis=0) > 1e-6
        cov[bad, :] = np.inf
        cov[:, bad] = np.inf
    return cov


def source_information(sim, window, cadence, kind, moments3) -> tuple[dict, tuple]:
    """Fisher information of each source at level 1, and the parameter names."""
    from ..invert.crb import cramer_rao_bound

    out, names = {}, None
    for src in SOURCES:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            b = cramer_rao_bound(sim, noise={src: 1.0, "kind": kind}, window=window,
                                 cadence=cadence, moments3=moments3, data=(src,))
        out[src] = np.asarray(b.information)
        names = b.names
    return out, names


def bound_sigmas(info: dict, names: tuple, levels: dict) -> dict | None:
    """1-sigma bounds (ratios, offset) for noise ``levels``; None when a level is 0."""
    if any(levels[s] <= 0 for s in SOURCES):
        return None
    F = sum(info[s] / levels[s] ** 2 for s in SOURCES)
    sig = np.sqrt(np.clip(np.diag(inverse_information(F)), 0.0, None))
    idx = [names.index(n) for n in RATIO_PARAMS] + [names.index(n) for n in OFFSET_PARAMS]
    return dict(zip(RATIO_PARAMS + OFFSET_PARAMS, sig[idx].tolist()))


def scan_factors(accuracy: dict) -> np.ndarray:
    lo, hi = np.log10(accuracy["scan_min"]), np.log10(accuracy["scan_max"])
    n = round((hi - lo) * accuracy["points_per_decade"]) + 1
    return np.round(np.logspace(lo, hi, n), 12)


def crb_rows(campaign, s: int, sim, windows: list) -> tuple[list, list, list]:
    """Store rows for scenario ``s``: configurations, their bounds, and the one-source scans
    (other sources at baseline) on the window of the ``baseline`` configuration (else the
    first)."""
    from pathlib import Path

    scen = Path(campaign.scenarios[s]).stem
    conf_rows, crb, scan, cache = [], [], [], {}

    def info_for(c):
        conf = campaign.configurations[c]
        key = (tuple(windows[c]), conf.cadence, conf.kind)
        if key not in cache:
            cache[key] = source_information(sim, windows[c], conf.cadence, conf.kind,
                                            campaign.crb_moments3)
        return cache[key]

    for c, conf in enumerate(campaign.configurations):
        n = conf.noise
        conf_rows.append((s, c, scen, conf.name, conf.sweep, conf.source, conf.factor, conf.kind,
                          conf.cadence, windows[c][0], windows[c][1], n["position"],
                          n["velocity"], n["attitude"], n["angular_velocity"]))
        if not campaign.estimators_for(conf.name) or not campaign.crb_enabled:
            continue
        # the bound assumes the docs/design.md §9 noise law (white, per component); another law of
        # the omega noise gets no bound rather than a wrong one
        sig = (bound_sigmas(*info_for(c), n) if conf.angular_velocity_law == "per-component"
               else None)
        for p in RATIO_PARAMS + OFFSET_PARAMS:
            crb.append((s, c, p, None if sig is None else sig[p]))
    names = [c.name for c in campaign.configurations]
    ref = names.index("baseline") if "baseline" in names else 0
    if campaign.crb_enabled and all(campaign.baseline[x] > 0 for x in SOURCES):
        info, pnames = info_for(ref)
        for src in SOURCES:
            for f in scan_factors(campaign.accuracy):
                levels = dict(campaign.baseline)
                levels[src] = campaign.baseline[src] * float(f)
                sig = bound_sigmas(info, pnames, levels)
                for p, v in sig.items():
                    scan.append((s, src, float(f), levels[src], p, v))
    return conf_rows, crb, scan
