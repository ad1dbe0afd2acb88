"""What ``flybyinv invert`` prints and records of an estimate, and the exit codes it reads from
its trust checks; shared by the state-vector path (``cli/invert.py``) and the instrument-file
path (``cli/invert_measured.py``)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from ..errors import FlybyinvError
from ._shared import shape_from_arg

EXIT_UNTRUSTED = 1
EXIT_AT_BOUND = 3


def _shape_record(shape) -> dict:
    """What ``--json`` records of the body's shape, for ``flybyinv interior`` to check its own
    shape against (volume, bounding-box extents, longest extent; m)."""
    return {"name": shape.name, "volume_m3": float(shape.volume),
            "extents_m": [float(e) for e in shape.extents],
            "longest_extent_m": float(shape.longest_extent)}


def _body_record(spec: str, units: str) -> dict | None:
    """The shape of ``--body`` as :func:`_shape_record`; None for a body given by its inertia
    numbers (no shape)."""
    if not spec.endswith(".json"):
        return _shape_record(shape_from_arg(spec, units))
    from ..scenarios import build_shape, parse_scenario
    try:
        scen = parse_scenario(json.loads(Path(spec).read_text())["scenario"]["raw"], source=spec)
        return _shape_record(build_shape(scen))
    except (FlybyinvError, ValueError, KeyError):
        return None


STATUS_AT_BOUND = -4
"""The estimators' shared status "at a search bound" (``flybyinv.invert.common.trust``)."""


def _at_bound(est) -> bool:
    """Whether an estimate sits at a bound of its search box: the shared status -4, a
    non-empty ``meta['bound_hits']``, a -4 entry in ``flags``, or a message saying so."""
    meta = est.meta or {}
    flags = est.flags
    if (est.status == STATUS_AT_BOUND or meta.get("at_bound") or meta.get("bound_hits")
            or any(isinstance(f, dict) and f.get("status") == STATUS_AT_BOUND for f in flags)):
        return True
    return re.search(r"\b(at|on|near) (a|the) \S*\s?\S*\s?bound", est.message.lower()) is not None


def _untrusted_beyond_bound(est) -> bool:
    """Whether an estimate fails a trust check other than the bound (not observable, model
    rejected, biased, force-model mismatch, no covariance ...): a status <= 0 other than -4, a
    negative flag other than -4, or no formal covariance (a number without a sigma is not
    trusted: the paper's PSO estimators)."""
    flags = est.flags
    other_flag = any(isinstance(f, dict) and f.get("status", 0) < 0
                     and f.get("status") != STATUS_AT_BOUND for f in flags)
    return ((not est.success and est.status != STATUS_AT_BOUND) or other_flag
            or est.covariance is None)


def _trust(est) -> dict:
    """``{"trusted": bool, "reason": str}`` as the exit code reads it."""
    if est.covariance is None:
        return {"trusted": False, "reason": "no formal covariance: "
                + (est.covariance_reason or "not computed by this estimator")}
    if _untrusted_beyond_bound(est) or _at_bound(est):
        return {"trusted": False, "reason": est.message}
    return {"trusted": True, "reason": est.message}


def _labels(est) -> dict:
    """Units and relative/absolute kind of the value, σ and error of each component."""
    import numpy as np

    from ..body.mass_model import ZERO_RATIO

    if est.names and est.names[0].startswith("rho"):
        return {"value_unit": "m", "sigma_kind": "absolute", "sigma_unit": "m",
                "error_kind": ["absolute"] * len(est.names), "error_unit": ["m"] * len(est.names),
                "error_definition": "x - truth (m)"}
    absolute = est.meta.get("errors_absolute")
    if absolute is None:
        absolute = ([False] * len(est.names) if est.truth is None
                    else (np.abs(np.asarray(est.truth)) < ZERO_RATIO).tolist())
    return {"value_unit": "1 (ratio to Ixx)", "sigma_kind": "absolute",
            "sigma_unit": "1 (ratio to Ixx)",
            "error_kind": ["absolute" if a else "relative" for a in absolute],
            "error_unit": ["1 (ratio to Ixx)" if a else "1 (fraction of |truth|)"
                           for a in absolute],
            "error_definition": "(x - truth) / |truth|, or x - truth where |truth| < "
                                f"{ZERO_RATIO:g}"}


def _print_table(title: str, est) -> None:

    lab = _labels(est)
    print(f"{title}  [{est.method}, status {est.status}, {est.nit} iterations, "
          f"{est.wall_time:.2f} s: {est.message}]")
    meta = est.meta or {}
    print(f"  force model {est.force_model or '?'} ({meta.get('force_model_source', '?')}"
          f"; data: {meta.get('data_force_model') or '?'})")
    sigma = est.sigma
    if sigma is not None and meta.get("noise_free_data"):
        print("  (noise-free data: no σ — the formal covariance at the rounding floor is not a "
              "statistical uncertainty)")
        sigma = None
    head = f"  {'':8s} {'estimate':>17s}"
    if sigma is not None:
        head += f"  {'1σ (abs)':>10s}"
    if est.errors is not None:
        head += f"  {'error':>11s} {'kind':8s}"
        if sigma is not None:
            head += f"  {'(x-truth)/σ':>11s}"
    print(head + f"   [value and σ in {lab['value_unit']}]")
    if sigma is None and not meta.get("noise_free_data"):
        print(f"  (no formal σ: {est.covariance_reason or 'not computed by this estimator'}; "
              "not trusted)")
    for k, name in enumerate(est.names):
        row = f"  {name:8s} {est.x[k]:+17.10g}"
        if sigma is not None:
            row += f"  {sigma[k]:10.2e}"
        if est.errors is not None:
            kind = lab["error_kind"][k]
            unit = " m" if lab["value_unit"] == "m" else ""
            row += f"  {est.errors[k]:+11.3e} {('abs' + unit) if kind == 'absolute' else 'rel':8s}"
            if sigma is not None and est.truth is not None:
                z = (est.x[k] - est.truth[k]) / sigma[k] if sigma[k] > 0 else float("nan")
                row += f"  {z:+11.2f}"
        print(row.rstrip())
