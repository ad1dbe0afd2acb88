"""Monte Carlo study of the issue-4 estimators against the paper's (seeded, resumable by seed).

For each body (default: the paper's rubble-pile Apophis and the uniform ellipsoid) the flyby is
simulated once (1.51e5 s from the paper's initial state, RK4 5 s, degree-4 mass-moment gravity,
coupled orbit) and observed on two windows:

* ``perigee``: 100,000 s centred on perigee (t_p ± 50,000 s, t_p ≈ 100,298 s), 5 s cadence;
* ``paper``: the paper's 0–40,000 s (beyond 3e8 m), 5 s cadence.

Per window: noise-free errors of every estimator; then ``--draws`` baseline-noise draws (position
and velocity 1e-7, attitude 1e-4 rad, angular velocity 1e-7; seed = draw index, the *same* noisy
observations for every estimator) of

* inertia: "linear" (closed form), "integral", "batch", the paper's Euler residual + PSO
  (``paper-pso``, its default prior box (1, 3) for the diagonal) and the exact least-squares
  minimiser of the same stencil residual (``paper-ls``);
* centre of mass: "joint" at 5 s and at one observation per 600 s, and the paper's Kepler fit
  (its objective minimised by bounded least squares, ``paper-ls``; the PSO on a few draws);

with the Cramér–Rao bound of the same tracking. Prints a table, writes ``results.json`` and
``study.png`` / ``study.pdf`` into ``--out``.

Usage::

    python -m flybyinv.studies.estimators --out study_out --draws 50 --workers 2
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from .estimators_summary import noise_free_table, print_table, summarise

GM = 3.986004418e14
BODIES = ("paper-apophis-rubble-pile", "paper-ellipsoid-uniform")
CADENCE_SPARSE = 600.0
PRIOR_SIGMA = float(os.environ.get("STUDY_PRIOR_SIGMA", "0.5"))
"""1-sigma (m) of the shape-model octupole prior of the "batch_prior" variant (0: off)."""
_SIM = {}
_PRIOR = {}


def shape_prior_moments3():
    """T3 / Ixx (m) of the homogeneous-density body of the rubble pile's shape: what a shape
    model alone predicts for the octupole (paper assumption 4)."""
    if "m" not in _PRIOR:
        from ..invert import moments3 as M3
        from ..scenarios import build_scenario_body, load_scenario
        _PRIOR["m"] = M3.normalised_moments3(build_scenario_body(
            load_scenario("paper-apophis-homogeneous")))
    return _PRIOR["m"]


def simulate_body(name):
    """The truth of one scenario over 1.51e5 s (cached per process)."""
    if name not in _SIM:
        from ..scenarios import load_scenario, simulate
        sc = load_scenario(name).replace(propagation={"duration": 1.51e5},
                                         observation={"window": [0.0, 1.51e5]})
        _SIM[name] = simulate(sc)
    return _SIM[name]


def windows(sim):
    from ..dynamics import time_of_perigee
    tr = sim.trajectory
    tp = time_of_perigee(np.array(tr.r_c[0]), np.array(tr.v_c[0]), GM)
    t0 = 5.0 * round((tp - 5.0e4) / 5.0)
    return {"perigee": (t0, t0 + 1.0e5), "paper": (0.0, 4.0e4)}, tp


def moments3_for(name, window_name):
    """Octupole unknowns for the asymmetric body near perigee (far away they are unobservable:
    the bound of the ratios grows ~20x when they are added there, and the octupole torque is
    below the noise)."""
    return name == "paper-apophis-rubble-pile" and window_name == "perigee"


def _window_obs(sim, window, noise=None, seed=0, cadence=5.0):
    from ..invert.common import validate as V
    from ..observe import NoiseModel, observe
    noise = NoiseModel.none() if noise is None else noise
    obs = observe(sim.trajectory, sim.body.com_offset, cadence=cadence, window=window,
                  noise=noise, rng=seed, meta={"gm": GM})
    return obs, V.observation_window(obs, None)


def _box(body):
    p = np.asarray(body.points)
    return np.stack([p.min(axis=0), p.max(axis=0)], axis=1)


def _single_thread():
    import numba
    numba.set_num_threads(1)


def run_one(task):
    """One (body, window, seed) draw: every estimator on the same observations."""
    name, wname, seed, noise_free = task
    warnings.simplefilter("ignore")
    from ..invert import moments3 as M3
    from ..invert.inertia.batch import batch
    from ..invert.inertia.euler_pso import paper_pso
    from ..invert.inertia.integral import integral
    from ..invert.inertia.linear import linear
    from ..invert.offset.joint import joint, paper_objective_lsq
    from ..observe import NoiseModel
    sim = simulate_body(name)
    body = sim.body
    wins, _ = windows(sim)
    window = wins[wname]
    noise = None if noise_free else NoiseModel.paper_baseline()
    _, win = _window_obs(sim, window, noise, seed)
    _, win_sparse = _window_obs(sim, window, noise, seed, cadence=CADENCE_SPARSE)
    # noise-free: the inversion model matches the truth (octupole estimated for the asymmetric
    # body on both windows); with noise: moments3_for()
    m3 = moments3_for(name, wname) or (noise_free and name == "paper-apophis-rubble-pile")
    m3_truth = M3.normalised_moments3(body)
    truth = np.array(body.normalised_ratios)
    c_true = np.array(body.com_offset)
    box = _box(body)
    out = {"body": name, "window": wname, "seed": seed, "noise_free": noise_free}

    def rec(key, est, t):
        d = {"x": np.asarray(est.x).tolist(), "wall_s": t, "status": int(est.status)}
        sig = est.meta.get("sigma")
        if sig is not None:
            d["sigma"] = list(map(float, sig))
        fit = est.meta.get("fit")
        if fit:
            d["chi2_reduced"] = fit["chi2_reduced"]
            d["model_error_suspected"] = fit["model_error_suspected"]
        if est.meta.get("moments3"):
            d["moments3_err"] = est.meta["moments3"].get("errors")
            d["moments3_sigma"] = est.meta["moments3"].get("sigma")
        out[key] = d

    t = time.perf_counter()
    cj = joint(win, gm=GM, bounds=box)
    rec("joint", cj, time.perf_counter() - t)
    t = time.perf_counter()
    cjs = joint(win_sparse, gm=GM, bounds=box)
    rec("joint_600s", cjs, time.perf_counter() - t)
    t = time.perf_counter()
    rho, _ = paper_objective_lsq(win, gm=GM, bounds=box)
    out["paper_com_ls"] = {"x": rho.tolist(), "wall_s": time.perf_counter() - t}
    rho, _ = paper_objective_lsq(win_sparse, gm=GM, bounds=box)
    out["paper_com_ls_600s"] = {"x": rho.tolist()}
    common = {"moments3": m3, "moments3_truth": m3_truth}
    for key, fn, kw in (("linear", linear, {"com_offset": cj.x, **common}),
                        ("integral", integral, {"com_offset": cj.x, **common}),
                        ("batch", batch, {"orbit": cj, **common})):
        t = time.perf_counter()
        est = fn(win, gm=GM, truth=truth, **kw)
        rec(key, est, time.perf_counter() - t)
        if key == "linear":
            out[key]["spacing"] = est.meta["stencil_spacing"]
        if key == "integral":
            out[key]["window_intervals"] = est.meta["window_intervals"]
        if key == "batch":
            out[key]["lsq_status"] = est.meta["lsq_status"]
    if m3:  # the same batch without the octupole: the model-error floor and its flag
        t = time.perf_counter()
        est = batch(win, gm=GM, truth=truth, orbit=cj, moments3=False)
        rec("batch_no_m3", est, time.perf_counter() - t)
        if PRIOR_SIGMA > 0:  # octupole prior from the shape model (homogeneous density)
            t = time.perf_counter()
            est = batch(win, gm=GM, truth=truth, orbit=cj, moments3=True,
                        moments3_prior=(shape_prior_moments3(), PRIOR_SIGMA))
            rec("batch_prior", est, time.perf_counter() - t)
    t = time.perf_counter()
    est = paper_pso(win, gm=GM, truth=truth, gen=np.random.default_rng(seed), seed=seed,
                    diag_bounds=(1.0, 3.0) if truth[0] > 1 else (1.0 / 3.0, 3.0))
    rec("paper_pso", est, time.perf_counter() - t)
    out["paper_pso"]["pso_wall_s"] = est.meta["pso_wall_time_s"]
    out["paper_ls"] = {"x": est.meta["least_squares_x"]}
    out["truth"] = {"ratios": truth.tolist(), "c": c_true.tolist()}
    return out


def crb_all(names, draws_cadence=(5.0, CADENCE_SPARSE)):
    from ..invert.crb import cramer_rao_bound
    from ..observe import NoiseModel
    out = {}
    for name in names:
        sim = simulate_body(name)
        wins, _ = windows(sim)
        for wname, w in wins.items():
            for cad in draws_cadence:
                c = cramer_rao_bound(sim, noise=NoiseModel.paper_baseline(), window=w,
                                     cadence=cad, moments3=moments3_for(name, wname))
                out[f"{name}|{wname}|{cad:g}"] = {"ratios_sigma": c.ratios_sigma.tolist(),
                                                  "com_sigma": c.com_sigma.tolist()}
    return out


def timing(name):
    """One batch fit of the 1e5 s perigee arc at 5 s, the closed form and the paper's PSO."""
    warnings.simplefilter("ignore")
    from ..invert.inertia.batch import batch
    from ..invert.inertia.euler_pso import EulerResidual, paper_pso, prepare
    from ..invert.inertia.linear import linear
    from ..observe import NoiseModel
    sim = simulate_body(name)
    wins, _ = windows(sim)
    _, win = _window_obs(sim, wins["perigee"], NoiseModel.paper_baseline(), 12345)
    m3 = moments3_for(name, "perigee")
    batch(win, gm=GM, moments3=m3)  # warm-up (compilation)
    t = time.perf_counter()
    batch(win, gm=GM, moments3=m3)
    t_batch = time.perf_counter() - t
    t = time.perf_counter()
    linear(win, gm=GM, moments3=m3)
    t_linear = time.perf_counter() - t
    t_pso, t_search = [], []
    for seed in range(5):
        t = time.perf_counter()
        est = paper_pso(win, gm=GM, gen=np.random.default_rng(seed), seed=seed,
                        diag_bounds=(1.0, 3.0))
        t_pso.append(time.perf_counter() - t)
        t_search.append(est.meta["pso_wall_time_s"])
    t_pso, t_search = float(np.median(t_pso)), float(np.median(t_search))
    omega, omega_dot, r_b, _, _ = prepare(win)
    fit = EulerResidual(omega, omega_dot, r_b, GM)
    Rt, rhs = fit.r_factor[:5, :5].copy(), -fit.r_factor[:5, 5].copy()
    reps = 20000
    t = time.perf_counter()
    for _ in range(reps):
        np.linalg.solve(Rt, rhs)  # the same minimiser: theta = -R_theta^-1 R[:5, 5]
    t_solve = (time.perf_counter() - t) / reps
    t = time.perf_counter()
    for _ in range(2000):
        fit.least_squares()
    t_solve_scipy = (time.perf_counter() - t) / 2000
    return {"batch_fit_s": t_batch, "linear_total_s": t_linear, "paper_pso_total_s": t_pso,
            "paper_pso_search_s": t_search,
            "closed_form_solve_same_residual_s": t_solve,
            "closed_form_solve_scipy_triangular_s": t_solve_scipy,
            "speedup_solve_vs_pso_search": t_search / t_solve,
            "speedup_solve_vs_pso_total": t_pso / t_solve,
            "threads": int(os.environ.get("NUMBA_NUM_THREADS", os.cpu_count() or 1))}


def paper_com_pso_check(name, n_draws, max_iter):
    """The paper's PSO on Eq. 16 on a few draws, beside the bounded least-squares minimiser."""
    warnings.simplefilter("ignore")
    from ..invert.offset.joint import paper_objective_lsq
    from ..invert.offset.kepler_fit import paper_pso
    from ..observe import NoiseModel
    sim = simulate_body(name)
    wins, _ = windows(sim)
    box = _box(sim.body)
    rows = []
    for seed in range(n_draws):
        _, win = _window_obs(sim, wins["paper"], NoiseModel.paper_baseline(), seed)
        est = paper_pso(win, gm=GM, bounds=box, gen=np.random.default_rng(seed), seed=seed,
                        max_iter=max_iter)
        rho, _ = paper_objective_lsq(win, gm=GM, bounds=box)
        rows.append({"seed": seed, "pso": est.x.tolist(), "ls": rho.tolist(),
                     "truth": np.asarray(sim.body.com_offset).tolist(), "nit": est.nit})
    return rows


def figure(summary, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = list(summary)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    ests = ["paper_pso", "linear", "integral", "batch"]
    width = 0.8 / len(keys)
    for i, key in enumerate(keys):
        g = summary[key]
        vals = [g[e]["rms_rel"][0] if e in g else np.nan for e in ests]
        axes[0].bar(np.arange(len(ests)) + i * width, vals, width, label=key)
    axes[0].set_xticks(np.arange(len(ests)) + 0.4 - width / 2)
    axes[0].set_xticklabels(ests)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("RMS relative error of Iyy/Ixx")
    axes[0].axhline(1e-7, color="k", ls=":", lw=1)
    axes[0].legend(fontsize=7)
    com = ["paper_com_ls", "joint", "paper_com_ls_600s", "joint_600s"]
    for i, key in enumerate(keys):
        g = summary[key]
        vals = [np.sqrt(np.mean(np.square(g[e]["rms"]))) for e in com]
        axes[1].bar(np.arange(len(com)) + i * width, vals, width, label=key)
    axes[1].set_xticks(np.arange(len(com)) + 0.4 - width / 2)
    axes[1].set_xticklabels(com, fontsize=8)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("centre-of-mass RMS per axis (m)")
    axes[1].axhline(0.3, color="k", ls=":", lw=1)
    axes[1].axhline(3.0, color="k", ls="--", lw=1)
    fig.tight_layout()
    fig.savefig(out_dir / "study.png", dpi=130)
    fig.savefig(out_dir / "study.pdf")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, type=Path)
    ap.add_argument("--draws", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--bodies", nargs="+", default=list(BODIES))
    ap.add_argument("--windows", nargs="+", default=["perigee", "paper"])
    ap.add_argument("--pso-com-draws", type=int, default=2)
    ap.add_argument("--pso-com-iter", type=int, default=2000)
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    tasks = [(b, w, 0, True) for b in args.bodies for w in args.windows]
    tasks += [(b, w, s, False) for b in args.bodies for w in args.windows
              for s in range(args.draws)]
    partial = args.out / "draws.jsonl"
    done = {}
    if partial.exists():
        for line in partial.read_text().splitlines():
            r = json.loads(line)
            done[(r["body"], r["window"], r["seed"], r["noise_free"])] = r
    todo = [t for t in tasks if t not in done]
    print(f"{len(tasks)} runs ({len(done)} already done), {args.workers} workers", flush=True)
    with open(partial, "a") as fh:
        if args.workers > 1:
            with ProcessPoolExecutor(args.workers, initializer=_single_thread) as ex:
                for r in ex.map(run_one, todo):
                    done[(r["body"], r["window"], r["seed"], r["noise_free"])] = r
                    fh.write(json.dumps(r) + "\n")
                    fh.flush()
        else:
            for t in todo:
                r = run_one(t)
                done[t] = r
                fh.write(json.dumps(r) + "\n")
                fh.flush()
    rows = [done[t] for t in tasks]
    crb = crb_all(args.bodies)
    summary = summarise(rows, crb)
    nf = noise_free_table(rows)
    timing_res = timing(args.bodies[0])
    pso_com = (paper_com_pso_check(args.bodies[0], args.pso_com_draws, args.pso_com_iter)
               if args.pso_com_draws else [])
    results = {"summary": summary, "noise_free": nf, "crb": crb, "timing": timing_res,
               "paper_com_pso_vs_ls": pso_com, "draws": args.draws,
               "wall_time_s": time.perf_counter() - t0,
               "settings": {"noise": "paper baseline", "cadence_s": 5.0,
                            "sparse_cadence_s": CADENCE_SPARSE,
                            "moments3": {f"{b}|{w}": moments3_for(b, w) for b in args.bodies
                                         for w in args.windows}}}
    (args.out / "results.json").write_text(json.dumps(results, indent=1, default=float))
    print_table(summary, nf, timing_res)
    if pso_com:
        print("\n=== paper PSO vs bounded least squares on Eq. 16 (paper window) ===")
        for r in pso_com:
            print(f"  seed {r['seed']}: PSO {np.round(r['pso'], 3)}  LS {np.round(r['ls'], 3)}"
                  f"  truth {np.round(r['truth'], 3)}")
    figure(summary, args.out)
    print(f"\nwrote {args.out / 'results.json'} and study.png/pdf in "
          f"{time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    sys.exit(main())
