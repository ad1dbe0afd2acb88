"""Real-date encounters: an earlier start by backward propagation, the perigee of a sampled
trajectory, and how far each force model departs from the others over the pass."""

from __future__ import annotations

import dataclasses

import numpy as np
from astropy.time import TimeDelta
from scipy.optimize import brentq

from .. import GM_EARTH
from ..body.mass_model import MassModel
from .ephemeris import iso_tdb
from .initial import InitialState
from .models import DOP853
from .perturbations import Perturbations
from .propagate import propagate
from .trajectory import Trajectory


def shift_start(body: MassModel, initial: InitialState, perturbations: Perturbations,
                offset: float, *, gravity=None, gm: float = GM_EARTH, rtol: float = 1e-13
                ) -> tuple[InitialState, Perturbations]:
    """The state ``offset`` s from the epoch (negative: earlier), by propagating with the full
    force model (DOP853 at ``rtol``), and the same perturbations re-anchored at that moment.

    Returns ``(initial_state, perturbations)`` whose ``t = 0`` is ``epoch + offset``.
    """
    if perturbations.epoch is None:
        raise ValueError("`perturbations.epoch` is required to move the start of a real-date "
                         "scenario")
    if offset == 0:
        return initial, perturbations
    tr = propagate(body, initial, float(offset), gravity=gravity, gm=gm,
                   integrator=DOP853(rtol=rtol), perturbations=perturbations,
                   t_eval=np.array([float(offset)]))
    new = InitialState(tr.r_c[0], tr.v_c[0], tr.q[0], tr.omega[0])
    epoch = perturbations.epoch + TimeDelta(float(offset), format="sec")
    return new, dataclasses.replace(perturbations, epoch=epoch)


def perigee(traj: Trajectory) -> tuple[float, float]:
    """Time (s) and distance (m) of the closest approach in a sampled trajectory.

    The root of ``r . v`` between the two samples that bracket it, on the cubic Hermite
    interpolant of ``r_c`` through their positions and velocities (error ~ ``|jerk'| h^4 / 384``:
    sub-millimetre at 5 s sampling near the 2029 perigee).
    """
    rv = np.einsum("ij,ij->i", traj.r_c, traj.v_c)
    idx = np.flatnonzero((rv[:-1] < 0) & (rv[1:] >= 0))
    if idx.size == 0:
        i = int(np.argmin(traj.distance))
        return float(traj.t[i]), float(traj.distance[i])
    i = int(idx[np.argmin(traj.distance[idx])])
    t0, h = traj.t[i], traj.t[i + 1] - traj.t[i]
    p0, p1 = traj.r_c[i], traj.r_c[i + 1]
    m0, m1 = traj.v_c[i] * h, traj.v_c[i + 1] * h

    def pos(s):
        return ((2 * s**3 - 3 * s**2 + 1) * p0 + (s**3 - 2 * s**2 + s) * m0
                + (-2 * s**3 + 3 * s**2) * p1 + (s**3 - s**2) * m1)

    def dpos(s):
        return ((6 * s**2 - 6 * s) * p0 + (3 * s**2 - 4 * s + 1) * m0
                + (-6 * s**2 + 6 * s) * p1 + (3 * s**2 - 2 * s) * m1)

    s = brentq(lambda s: pos(s) @ dpos(s), 0.0, 1.0, xtol=1e-14)
    return float(t0 + s * h), float(np.linalg.norm(pos(s)))


def force_model_departures(body: MassModel, initial: InitialState, perturbations: Perturbations,
                           t_end: float, *, gravity=None, gm: float = GM_EARTH,
                           rtol: float = 1e-12, output_step: float = 5.0,
                           pass_half_width: float = 8 * 3600.0) -> dict:
    """How far the full force model's orbit departs from two-body, from J2-only and from the
    full model less each term, over ``[0, t_end]`` from the same initial state.

    Returns a JSON-ready dict: per model its perigee (``time_s``, ``time_tdb``, ``distance_m``)
    and, against the full model, the largest and final centre-of-mass separations (m), the
    largest within ``pass_half_width`` s of the full model's perigee (the pass), and the
    separation at that perigee.
    """
    names = perturbations.names
    models = {"full": perturbations,
              "two-body": dataclasses.replace(perturbations, earth_j2=False, moon=False,
                                              sun=False)}
    if "earth_j2" in names:
        models["j2-only"] = dataclasses.replace(perturbations, moon=False, sun=False)
    for term in names:
        models[f"without-{term}"] = dataclasses.replace(perturbations, **{term: False})
    runs = {k: propagate(body, initial, t_end, gravity=gravity, gm=gm,
                         integrator=DOP853(rtol=rtol), output_step=output_step, perturbations=p)
            for k, p in models.items()}
    full = runs["full"]
    tp_full, _ = perigee(full)
    i_p = int(np.argmin(np.abs(full.t - tp_full)))
    in_pass = np.abs(full.t - tp_full) <= pass_half_width
    out = {"terms": list(names), "t_end_s": float(t_end),
           "pass_half_width_s": float(pass_half_width), "models": {}}
    for k, tr in runs.items():
        tp, rp = perigee(tr)
        sep = np.linalg.norm(tr.r_c - full.r_c, axis=1)
        entry = {"perigee": {"time_s": tp, "distance_m": rp}}
        if perturbations.epoch is not None:
            entry["perigee"]["time_tdb"] = iso_tdb(perturbations.epoch
                                                   + TimeDelta(tp, format="sec"))
        if k != "full":
            entry.update(max_separation_m=float(sep.max()),
                         time_of_max_separation_s=float(tr.t[int(np.argmax(sep))]),
                         final_separation_m=float(sep[-1]),
                         max_separation_in_pass_m=float(sep[in_pass].max()),
                         separation_at_perigee_m=float(sep[i_p]))
        out["models"][k] = entry
    return out


def format_departures(dep: dict) -> str:
    """A few lines of text for :func:`force_model_departures` (the CLI's printout)."""
    lines = [f"force model ({' + '.join(dep['terms']) or 'two-body'}) over 0..{dep['t_end_s']:g} s:"]
    for k, e in dep["models"].items():
        p = e["perigee"]
        when = p.get("time_tdb") or f"{p['time_s']:.2f} s"
        line = f"  {k:<18} perigee {p['distance_m'] / 1e3:12.3f} km at {when}"
        if "max_separation_m" in e:
            line += (f"; off the full model by {e['separation_at_perigee_m'] / 1e3:.3f} km at "
                     f"perigee, {e['max_separation_in_pass_m'] / 1e3:.3f} km within "
                     f"+-{dep['pass_half_width_s'] / 3600:g} h, "
                     f"{e['final_separation_m'] / 1e3:.3f} km at the end")
        lines.append(line)
    return "\n".join(lines)
