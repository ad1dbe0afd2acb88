"""Issue 24 study: does the interior test accept the truth of a simulated non-uniform body?

For each case (a denser lobe at the neck of a contact-binary-like mesh, a dense core in a lumpy
mesh, a void in the contact binary, the paper's bilobed and rubble-pile Apophis-like bodies) and
each seed: ``flybyinv simulate`` (baseline noise, perigee +-20,000 s as in the issue, 5 s
cadence) -> ``flybyinv invert --method batch --com-method joint --moments3 on --json`` ->
``flybyinv interior`` with homogeneous and the true hypothesis. Records p, chi^2, the true
parameters' z = (fit - truth) / sigma, and the homogeneous significance.

    python -m flybyinv.studies.interior_truth [--seeds 10] [--cases all] [--workers 1]

Writes ``docs/studies/interior/interior_truth.json`` and prints a table. One run is ~90 s on one
core (simulate 33 s, invert 41 s, interior 15 s); the full 5 x 10 takes ~75 core-minutes.
Each command runs in a child process (``python -m flybyinv.cli``, as a user runs it), so a
run's wall time includes three interpreter starts.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from ..body.example_meshes import peanut_mesh, potato_mesh

ORBIT = (1.4e8, 5440.0)            # perigee at 24,187 s: perigee +-20,000 s fits in 45,000 s
DURATION = 45_000.0


def scenario_toml(name: str, body: str, *, distance: float = ORBIT[0],
                  speed: float = ORBIT[1], duration: float = DURATION,
                  window=("perigee-20000", "perigee+20000")) -> str:
    """A scenario in the layout of the built-in paper scenarios: ``body`` (TOML text of the
    [body] table), a hyperbolic flyby from ``distance`` (m) at ``speed`` (m/s) to the 3.8e7 m
    perigee, propagated ``duration`` (s) and observed at baseline noise over ``window`` (the
    issue's perigee +-20,000 s by default; the end-to-end test uses a shorter arc)."""
    return f"""[scenario]
name = "{name}"
[body]
total_mass = 4.6e10
n_points = 4000
{body}
[orbit]
distance = {distance}
speed = {speed}
perigee = 3.8e7
[attitude]
q0 = [1.0, 0.0, 0.0, 0.0]
spin_rate = 5.82e-5
spin_axis = [0.25, 0.15, 1.0]
[propagation]
duration = {duration}
integrator = "rk4"
dt = 5.0
output_step = 5.0
gravity = "mass-moments"
degree = 4
translation = "coupled"
[observation]
cadence = 5.0
window = ["{window[0]}", "{window[1]}"]
noise = "paper-baseline"
seed = 0
"""


def _case(name, folder):
    """(toml, interior arguments, true hypothesis, its true parameters)."""
    from ..scenarios import build_scenario_body, load_scenario

    if name in ("peanut-bilobed", "peanut-void"):
        obj = peanut_mesh(folder / "peanut.obj")
        shape = ["--shape", obj, "--units", "m"]
    elif name == "potato-core":
        obj = potato_mesh(folder / "potato.obj")
        shape = ["--shape", obj, "--units", "m"]
    else:
        obj, shape = None, ["--shape", "apophis-like"]
    if name == "peanut-bilobed":
        body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "bilobed"\n'
                '[body.density_params]\ncontrast = 0.3\naxis = "x"\nsplit = 0.0')
        return scenario_toml(name, body), shape + ["--hypotheses", "homogeneous,bilobed"], \
            "bilobed", \
            {"lobe.split": 0.0, "lobe.contrast": 0.3}
    if name == "paper-bilobed":
        return (scenario_toml(name, 'shape = "apophis-like"\ndensity = "bilobed"'),
                shape + ["--hypotheses", "homogeneous,bilobed"], "bilobed",
                {"lobe.split": 0.0, "lobe.contrast": 0.3})
    if name == "potato-core":
        body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "rubble-pile"\n'
                '[body.density_params]\ncore_fraction = 0.5\ncore_contrast = 0.5\nn_voids = 0')
    elif name == "peanut-void":
        body = (f'shape = "file"\nfile = "{obj}"\nunits = "m"\ndensity = "rubble-pile"\n'
                '[body.density_params]\ncore_fraction = 0.6\ncore_contrast = 0.0\nn_voids = 1\n'
                'void_fraction = 0.12\nrng = 3')
    else:
        body = 'shape = "apophis-like"\ndensity = "rubble-pile"'
    toml = scenario_toml(name, body)
    (folder / "probe.toml").write_text(toml)
    params = build_scenario_body(load_scenario(str(folder / "probe.toml"))).meta[
        "density_params"]
    if name == "potato-core":
        r = params["core_fraction"] * max(params["axes_m"])
        return toml, shape + ["--hypotheses", "homogeneous,core-mantle"], "core-mantle", \
            {"core.radius": r, "core.contrast": 0.5}
    if name == "peanut-void":
        x, y, z, r = params["voids_m"][0]
        return toml, shape + ["--hypotheses", "homogeneous,lump", "--lump-radius", repr(r)], \
            "lump", {"lump1.x": x, "lump1.y": y, "lump1.z": z, "lump1.contrast": -0.95}
    voids = [f"--void={','.join(repr(v) for v in row)}" for row in params["voids_m"]]
    r = params["core_fraction"] * max(params["axes_m"])
    return toml, shape + ["--hypotheses", "homogeneous,rubble-pile", *voids], "rubble-pile", \
        {"core.radius": r, "core.contrast": 0.3}


def _main_quiet(argv):
    """``flybyinv <argv>`` as a user runs it (a child process: studies/ do not import cli/)."""
    r = subprocess.run([sys.executable, "-m", "flybyinv.cli", *argv], capture_output=True,
                       text=True, check=False)
    return r.returncode, r.stdout, r.stderr


def run_one(name: str, seed: int) -> dict:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        toml, interior_args, true_name, true_x = _case(name, folder)
        (folder / "s.toml").write_text(toml)
        rc, _, err = _main_quiet(["simulate", str(folder / "s.toml"), "--out",
                                  str(folder / "sim"), "--seed", str(seed), "--quiet"])
        if rc:
            return {"case": name, "seed": seed, "error": f"simulate: {err.strip()}"}
        rc, out, err = _main_quiet(["invert", str(folder / "sim" / "observations.ecsv"),
                                    "--body", str(folder / "sim" / "truth.json"), "--method",
                                    "batch", "--com-method", "joint", "--moments3", "on",
                                    "--json"])
        (folder / "est.json").write_text(out)
        if rc:
            return {"case": name, "seed": seed, "error": f"invert exit {rc}: {err.strip()}"}
        rc, out, err = _main_quiet(["interior", str(folder / "est.json"), *interior_args,
                                    "--json"])
        if rc:
            return {"case": name, "seed": seed, "error": f"interior: {err.strip()}"}
        res = json.loads(out)
    fits = {f["name"]: f for f in res["fits"]}
    f = fits[true_name]
    z = {n: (f["x"][f["names"].index(n)] - v) / f["sigma"][f["names"].index(n)]
         for n, v in true_x.items()}
    hom = fits["homogeneous"]
    return {"case": name, "seed": seed, "true_hypothesis": true_name, "p_value": f["p_value"],
            "chi2": f["chi2"], "dof": f["dof"], "status": f["status"], "z": z,
            "homogeneous_sigma": hom["significance_sigma"], "homogeneous_chi2": hom["chi2"],
            "preferred": res["preferred"], "wall_s": time.perf_counter() - t0}


CASES = ["peanut-bilobed", "potato-core", "peanut-void", "paper-bilobed", "paper-rubble-pile"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--cases", default="all")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="docs/studies/interior/interior_truth.json")
    args = ap.parse_args()
    cases = CASES if args.cases == "all" else args.cases.split(",")
    jobs = [(c, s) for c in cases for s in range(1, args.seeds + 1)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(run_one, *zip(*jobs, strict=True)))
    Path(args.out).write_text(json.dumps({"settings": {"window": "perigee +-20000 s",
                                                       "cadence_s": 5.0,
                                                       "noise": "paper-baseline",
                                                       "seeds": args.seeds}, "runs": rows},
                                         indent=1))
    print(f"{'case':18s} {'seed':>4s} {'p':>9s} {'max|z|':>7s} {'hom sigma':>10s} preferred")
    for r in rows:
        if "error" in r:
            print(f"{r['case']:18s} {r['seed']:4d} ERROR {r['error'][:60]}")
            continue
        hs = r["homogeneous_sigma"]
        print(f"{r['case']:18s} {r['seed']:4d} {r['p_value']:9.3g} "
              f"{max(abs(v) for v in r['z'].values()):7.2f} "
              f"{'inf' if hs is None else f'{hs:.3g}':>10s} {r['preferred']}")
    ok = [r for r in rows if "error" not in r]
    for c in cases:
        rc = [r for r in ok if r["case"] == c]
        if rc:
            acc = sum(r["p_value"] > 1e-3 and max(abs(v) for v in r["z"].values()) < 3
                      for r in rc)
            print(f"{c}: true hypothesis accepted with parameters within 3 sigma in {acc}/"
                  f"{len(rc)}; homogeneous excluded in "
                  f"{sum(r['homogeneous_sigma'] is None or r['homogeneous_sigma'] >= 5 for r in rc)}"
                  f"/{len(rc)}; median wall {np.median([r['wall_s'] for r in rc]):.0f} s")


if __name__ == "__main__":
    main()
