"""AIME's reference case as AIME defines it: truth, forward run, formal sigma, Monte Carlo (issue 18).

Dinsmore & de Wit (2022, "AIME", MNRAS 520, 3459; arXiv 2210.10754) test their toolkit on two
reference bodies (Sec. 3): the built-in scenarios ``aime-reference-asymmetric`` and
``aime-reference-symmetric`` carry its conventions (inertial frame X to perigee, Z the orbit
normal; R_E = 6370 km; z-y-z orientation with gamma0 = pi/8; published K22, K20; K3m = 0;
from D = 10 r_p to 10 r_p). :func:`aime_reference`

1. flies the scenario (the project's propagator, mass-moment torque of degree 3, RK4 at 5 s) and
   summarises the **forward run**: the spin period at the first and last sample, its extremes,
   and the pole change (angle between the first and last spin direction in N);
2. gives the **formal sigma** of the chosen parameter set (:mod:`flybyinv.invert.inertia.
   spin_sets`: ``aime`` -- AIME's ten with the initial spin known; ``full`` -- with the pole and
   rate, optionally under a Gaussian prior) at the truth: AIME's Fisher width, ``(J^T J)^-1`` of
   its likelihood (``pole_likelihood="aime"``) or of the noise's own covariance (``"noise"``);
3. with ``n_draws > 0``, draws spin-only data (2-minute cadence, sigma_theta = 0.01 rad,
   sigma_P/P = 1e-7; seeded, ``SeedSequence(seed).spawn``), fits each (LM from the truth: AIME
   found one minimum from 48 random starts) and reports the scatter with its sampling
   uncertainty ``1/sqrt(2 (n - 1))``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._progress import progress_bar
from ..dynamics.attitude import rotation_matrices as quats_to_matrices  # public, not core/
from ..dynamics.models import RK4, gravity_from_name
from ..dynamics.propagate import propagate
from ..errors import EstimationError
from ..invert.common.aime import aime_gamma, k2_from_ratios
from ..invert.inertia.spin_only import gamma_of
from ..invert.inertia.spin_sets import PARAMETER_SETS, SpinPrior, fit_spin
from ..observe.spin_only import SpinObservations, perturb_spin
from ..scenarios import load_scenario
from ..scenarios.simulate import build_scenario_body, initial_state

CASES = ("asymmetric", "symmetric")
SIGMA_THETA = 0.01
SIGMA_P_REL = 1e-7
A_AIME = 1000.0
CONVENTIONS_TABLE = (
    ("gamma0", "3rd z-y-z Euler angle of M = Rz(alpha) Ry(beta) Rz(gamma) (App. A.1)",
     "same (`convention='aime'`); or body x from the perigee direction (`'perigee'`)"),
    ("inertial frame", "X to perigee, Z orbit normal (App. A.1)", "same (orbit frame 'perigee')"),
    ("Earth", "point mass, GM 3.986004418e14, R_E 6370 km", "same (scenario)"),
    ("arc", "D = 10 r_p to 10 r_p, 2-min cadence (Sec. 2.1, 3)",
     "0 to 98,880 s, 120 s (first sample past 10 r_p)"),
    ("torque", "K_lm to l = 3, RK4 variable step", ("mass moments to degree 3, RK4 5 s (truth);"
     " 60 s (fit)")),
    ("pole term", "theta^2 / sigma_theta^2 (Eq. log-likelihood)",
     "same (`pole_likelihood='aime'`); or sigma_theta/sqrt(2) per component (`'noise'`)"),
    ("parameters", "gamma0, K22, K20, 7 K3m; spin known (Sec. 2.3)",
     "`aime` (same) or `full` (+ pole, rate; optional Gaussian prior)"),
)


def _forward(traj) -> dict:
    R = quats_to_matrices(np.ascontiguousarray(np.asarray(traj.q, float)))
    w_n = np.einsum("nij,nj->ni", R, np.asarray(traj.omega, float))
    period = 2 * math.pi / np.linalg.norm(w_n, axis=1) / 3600.0
    s = w_n / np.linalg.norm(w_n, axis=1, keepdims=True)
    pole = math.degrees(math.acos(float(np.clip(s[0] @ s[-1], -1, 1))))
    return {"period_start_h": float(period[0]), "period_end_h": float(period[-1]),
            "period_min_h": float(period.min()), "period_max_h": float(period.max()),
            "pole_change_deg": pole, "t_end_s": float(np.asarray(traj.t)[-1]),
            "n_samples": int(period.size)}


def aime_case(case="asymmetric") -> dict:
    """Fly ``aime-reference-<case>``: trajectory, truth (gamma0, K22, K20, K3m = 0), spin0."""
    if case not in CASES:
        raise EstimationError(f"`case` must be one of {CASES}, got {case!r}")
    sc = load_scenario(f"aime-reference-{case}")
    body = build_scenario_body(sc)
    p = sc.propagation
    traj = propagate(body, initial_state(sc), p["duration"],
                     gravity=gravity_from_name(p["gravity"], p["degree"]),
                     translation=p["translation"], integrator=RK4(p["dt"]),
                     output_step=p["output_step"], gm=sc.orbit["gm"])
    I = np.asarray(body.inertia_tensor)
    k22, k20 = k2_from_ratios(np.diag(I)[1:] / I[0, 0])
    q0 = np.asarray(traj.q[0])
    spin0 = quats_to_matrices(q0[None])[0] @ np.asarray(traj.omega[0])
    r0, v0 = np.asarray(traj.r_c[0]), np.asarray(traj.v_c[0])
    h = np.cross(r0, v0)
    e = np.cross(v0, h) / sc.orbit["gm"] - r0 / np.linalg.norm(r0)
    truth = {"gamma0": aime_gamma(q0), "K22": k22, "K20": k20,
             "gamma0_perigee": gamma_of(q0, e / np.linalg.norm(e))}
    return {"scenario": sc.name, "trajectory": traj, "truth": truth, "spin0": spin0,
            "gm": sc.orbit["gm"], "forward": _forward(traj)}


def spin_data(case_run, *, sigma_theta=SIGMA_THETA, sigma_p_rel=SIGMA_P_REL, rng=None,
              stride=1, window=None):
    """Spin-only observations of the case (AIME's noise model; noise-free without ``rng``):
    every ``stride``-th trajectory sample inside ``window`` ((t0, t1) s; default all)."""
    traj = case_run["trajectory"]
    t = np.asarray(traj.t, float)
    keep = np.ones(t.size, bool) if window is None else (t >= window[0]) & (t <= window[1])
    idx = np.flatnonzero(keep)[::int(stride)]
    R = quats_to_matrices(np.ascontiguousarray(np.asarray(traj.q, float)[idx]))
    w_true = np.einsum("nij,nj->ni", R, np.asarray(traj.omega, float)[idx])
    gen = np.random.default_rng(rng)
    w = perturb_spin(w_true, sigma_theta, sigma_p_rel, gen) if rng is not None else w_true
    eph = (np.asarray(traj.r_c[idx[0]], float), np.asarray(traj.v_c[idx[0]], float),
           float(t[idx[0]]))
    return SpinObservations(t=t[idx], omega_n=w, sigma_theta=sigma_theta,
                            sigma_p_rel=sigma_p_rel, ephemeris=eph, gm=case_run["gm"],
                            meta={"seed": rng if isinstance(rng, int) else None,
                                  "omega_n_true": w_true})


def truth_vector(case_run, parameters, convention="aime") -> np.ndarray:
    """The truth in a parameter set's order (K3m, pole tilts and rate change are zero)."""
    tr = case_run["truth"]
    g = tr["gamma0"] if convention == "aime" else tr["gamma0_perigee"]
    x = np.zeros(len(PARAMETER_SETS[parameters]))
    x[:3] = g, tr["K22"], tr["K20"]
    return x


def aime_reference(case="asymmetric", *, parameters="aime", n_draws=0, seed=0,
                   convention="aime", pole_likelihood="aime", pole_prior=None, rate_prior=None,
                   max_step=60.0, progress=False, case_run=None) -> dict:
    """Run AIME's reference case (module docstring); a JSON-able report.

    ``pole_prior`` (rad) and ``rate_prior`` (relative) give the ``full`` set a Gaussian prior on
    the initial spin (both or neither). ``case_run`` reuses :func:`aime_case`'s flight.
    """
    if parameters not in PARAMETER_SETS:
        raise EstimationError(f"`parameters` must be one of {', '.join(PARAMETER_SETS)}, got "
                              f"{parameters!r}")
    if isinstance(n_draws, bool) or not isinstance(n_draws, (int, np.integer)) or n_draws < 0:
        raise EstimationError(f"`n_draws` must be an integer >= 0, got {n_draws!r}")
    prior = None
    if (pole_prior is None) != (rate_prior is None):
        raise EstimationError("give both `pole_prior` (rad) and `rate_prior` (relative) or "
                              "neither")
    if pole_prior is not None:
        if parameters != "full":
            raise EstimationError("a spin prior needs `parameters`='full' (the 'aime' set "
                                  "holds the initial spin known)")
        prior = SpinPrior(pole_prior, rate_prior)
    run = case_run or aime_case(case)
    x_true = truth_vector(run, parameters, convention)
    names = PARAMETER_SETS[parameters]
    opts = {"parameters": parameters, "convention": convention, "pole_likelihood": pole_likelihood,
                "prior": prior, "a_aime": A_AIME, "max_step": max_step}
    t0 = time.perf_counter()
    fis = fit_spin(spin_data(run), run["spin0"], x_true, fisher_only=True, **opts)
    t_formal = time.perf_counter() - t0
    rep = {"case": case, "scenario": run["scenario"], "parameters": parameters,
           "names": list(names), "convention": convention, "pole_likelihood": pole_likelihood,
           "prior": fis.meta["prior"], "truth": dict(zip(names, x_true.tolist())),
           "formal_sigma": {n: float(fis.sigma[n]) for n in names},
           "forward": run["forward"], "sigma_theta_rad": SIGMA_THETA,
           "sigma_p_rel": SIGMA_P_REL, "cadence_s": 120.0, "a_aime_m": A_AIME,
           "n_draws": int(n_draws), "seed": seed, "wall_time_formal_s": t_formal,
           "conventions": [list(r) for r in CONVENTIONS_TABLE]}
    if n_draws:
        seeds = [int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(n_draws)]
        errs, sigs, status, walls = [], [], [], []
        with progress_bar(progress, n_draws, desc="AIME reference draws") as bar:
            for s in seeds:
                t1 = time.perf_counter()
                f = fit_spin(spin_data(run, rng=s), run["spin0"], x_true, **opts)
                walls.append(time.perf_counter() - t1)
                d = f.x - x_true
                # a body with K3m = 0 has a half-turn symmetry: gamma0 and gamma0 + pi
                d[0] = (d[0] + math.pi / 2) % math.pi - math.pi / 2
                errs.append(d)
                sigs.append([f.sigma[n] for n in names])
                status.append(f.status)
                if bar is not None:
                    bar.update(1)
        errs = np.array(errs)
        sc = errs.std(axis=0, ddof=1) if n_draws > 1 else np.full(len(names), np.nan)
        rep["mc_scatter"] = dict(zip(names, sc.tolist()))
        rep["mc_mean_error"] = dict(zip(names, errs.mean(axis=0).tolist()))
        rep["mc_scatter_relative_uncertainty"] = 1 / math.sqrt(2 * max(n_draws - 1, 1))
        rep["mc_status_counts"] = {str(k): status.count(k) for k in sorted(set(status))}
        rep["wall_time_one_fit_s"] = float(np.median(walls))
    return rep


def format_report(rep: dict) -> str:
    """Markdown tables of :func:`aime_reference`: conventions side by side, forward run, sigma."""
    lines = [f"## AIME reference case ({rep['scenario']}), parameters '{rep['parameters']}'", "",
             "| convention | AIME (Dinsmore & de Wit 2022) | flybyinv (this run) |",
             "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rep["conventions"]]
    lines += ["", (f"this run: gamma0 convention '{rep['convention']}', pole likelihood "
                   f"'{rep['pole_likelihood']}', prior {rep['prior']}; sigma_theta "
                   f"{rep['sigma_theta_rad']} rad, sigma_P/P {rep['sigma_p_rel']:g}, cadence "
                   f"{rep['cadence_s']:.0f} s, a_A {rep['a_aime_m']:.0f} m"), ""]
    f = rep["forward"]
    lines += [("| forward run | period start (h) | period end (h) | period min (h) | "
              "period max (h) | pole change (deg) |"), "|---|---|---|---|---|---|",
              (f"| 0 to {f['t_end_s']:.0f} s, {f['n_samples']} samples | "
               f"{f['period_start_h']:.6f} | {f['period_end_h']:.6f} | {f['period_min_h']:.6f} "
               f"| {f['period_max_h']:.6f} | {f['pole_change_deg']:.3f} |"), ""]
    mc = "mc_scatter" in rep
    head = "| parameter | truth | formal sigma |" + (" MC scatter | scatter / sigma |" if mc
                                                     else "")
    lines += [head, "|---" * (5 if mc else 3) + "|"]
    for n in rep["names"]:
        row = f"| {n} | {rep['truth'][n]:.6g} | {rep['formal_sigma'][n]:.4e} |"
        if mc:
            s = rep["mc_scatter"][n]
            row += f" {s:.4e} | {s / rep['formal_sigma'][n]:.3f} |"
        lines.append(row)
    if mc:
        lines += ["", (f"{rep['n_draws']} draws, seed {rep['seed']}: scatter / sigma uncertain by "
                       f"+-{100 * rep['mc_scatter_relative_uncertainty']:.0f} % "
                       f"(1/sqrt(2(n-1))); statuses {rep['mc_status_counts']}")]
    lines.append(f"formal sigma in {rep['wall_time_formal_s']:.2f} s")
    return "\n".join(lines)
