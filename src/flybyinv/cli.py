"""Command-line interface: a thin layer over the public API (no science here).

    flybyinv reproduce [--out DIR] [--full] [--shape FILE]
    flybyinv scenarios
    flybyinv simulate SCENARIO --out DIR [--shape FILE] [--noise paper-baseline] [--seed N]
    flybyinv invert OBSERVATIONS --body BODY [--method paper-pso] [--window T0 T1] [--json]
    flybyinv body SHAPE [--density MODEL] [--scale-to METRES] [--json]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import FlybyinvError


def _cmd_scenarios(args) -> int:
    from .scenarios import list_scenarios, load_scenario

    for name in list_scenarios():
        print(f"{name:30s} {load_scenario(name).description}")
    return 0


def _scenario_from_args(args):
    from .scenarios import load_scenario

    scenario = load_scenario(args.scenario)
    body, obs = {}, {}
    if getattr(args, "shape", None):
        body.update(shape="file", file=str(Path(args.shape).resolve()), units=args.units)
        if args.scale_to is not None:
            body.update(scale_to=args.scale_to)
    if getattr(args, "n_points", None):
        body.update(n_points=args.n_points)
    if getattr(args, "noise", None):
        obs["noise"] = args.noise
    if getattr(args, "seed", None) is not None:
        obs["seed"] = args.seed
    return scenario.replace(body=body, observation=obs) if (body or obs) else scenario


def _cmd_simulate(args) -> int:
    from .scenarios import simulate

    scenario = _scenario_from_args(args)
    sim = simulate(scenario, args.out, progress=not args.quiet)
    b = sim.body
    print(f"{scenario.name}: {b.n_points} mass points, M = {b.total_mass:.4g} kg, "
          f"perigee {sim.trajectory.distance.min():.6g} m")
    print(f"wrote {args.out}/trajectory.ecsv, observations.ecsv ({len(sim.observations)} samples),"
          " truth.json")
    return 0


def _shape_from_arg(spec: str, units: str):
    from .body import Ellipsoid, apophis_like, load_shape

    if spec == "apophis-like":
        return apophis_like()
    if spec.startswith("ellipsoid:"):
        try:
            a, b, c = (float(x) for x in spec.split(":", 1)[1].split(","))
        except ValueError:
            raise FlybyinvError(f"SHAPE {spec!r}: write an ellipsoid as ellipsoid:A,B,C "
                                "(semi-axes in m)") from None
        return Ellipsoid(a, b, c)
    return load_shape(spec, units=units)


def _cmd_body(args) -> int:
    from .body import build_body, density_from_name, scale_to_extent

    shape = _shape_from_arg(args.shape, args.units)
    if args.scale_to is not None:
        shape = scale_to_extent(shape, args.scale_to)
    body = build_body(shape, density_from_name(args.density), n_points=args.n_points,
                      total_mass=args.mass)
    props = body.to_dict()
    if args.json:
        print(json.dumps(props, indent=2, default=str))
        return 0
    print(f"body       {props['name']}  ({props['n_points']} mass points)")
    print(f"mass       {props['total_mass_kg']:.6g} kg")
    c = props["com_offset_m"]
    print(f"COM offset [{c[0]:+.6f}, {c[1]:+.6f}, {c[2]:+.6f}] m (from the reference point, B)")
    print("inertia tensor about the COM (kg m^2):")
    for row in props["inertia_tensor_kg_m2"]:
        print("   " + "  ".join(f"{x:+.6e}" for x in row))
    print("principal moments  " + "  ".join(f"{x:.6e}" for x in props["principal_moments_kg_m2"]))
    for k, v in props["normalised_ratios"].items():
        print(f"{k:8s} {v:+.9f}")
    return 0


def _cmd_reproduce(args) -> int:
    from .campaign import ReproduceSettings, reproduce
    from .report import write_reproduction_report

    extra = {"seed": args.seed}
    if args.shape:
        extra.update(shape_file=str(Path(args.shape).resolve()), shape_units=args.units,
                     shape_scale_to=args.scale_to)
    settings = (ReproduceSettings.full if args.full else ReproduceSettings.quick)(**extra)
    results = reproduce(args.out, settings, progress=True)
    paths = write_reproduction_report(results, settings, args.out)
    print(f"wrote {paths['report']}, {paths['results']} and {len(paths['figures'])} figures "
          f"(PNG + PDF) in {Path(args.out) / 'figures'}")
    return 0


def _body_for_inversion(spec: str, units: str, obs):
    """``--body``: a ``truth.json`` from ``flybyinv simulate`` (bounds and truth) or a shape."""
    from .body import build_body

    if spec.endswith(".json"):
        from .scenarios import build_scenario_body, parse_scenario

        try:
            truth = json.loads(Path(spec).read_text())
            scen = parse_scenario(truth["scenario"]["raw"], source=spec)
        except (OSError, KeyError, json.JSONDecodeError) as exc:
            raise FlybyinvError(f"--body {spec}: not a truth.json written by flybyinv simulate "
                                f"({exc})") from None
        digest = obs.meta.get("scenario_digest")
        if digest is not None and digest != truth["scenario"]["digest"]:
            raise FlybyinvError(f"--body {spec} does not match the observations: scenario digest "
                                f"{truth['scenario']['digest']} vs {digest} in the observation "
                                "file")
        body = build_scenario_body(scen)
        return body, body
    shape = _shape_from_arg(spec, units)
    return build_body(shape, n_points=5000), None


def _cmd_invert(args) -> int:
    import numpy as np

    from .invert import invert
    from .observe import read_observations

    obs = read_observations(args.observations)
    bounds, truth = _body_for_inversion(args.body, args.units, obs)
    window = tuple(args.window) if args.window else None
    result = invert(obs, bounds, inertia_method=args.method, com_method=args.com_method,
                    window=window, truth=truth, rng=args.seed,
                    inertia_options=_pso_options(args, args.method),
                    com_options=_pso_options(args, args.com_method))
    out = result.to_dict()
    if args.json:
        for fam in ("inertia", "com_offset"):
            out[fam].pop("history_x", None)
            out[fam].pop("history_f", None)
        print(json.dumps(out, indent=2))
        return 0
    for fam, est in (("inertia ratios", result.inertia), ("COM offset (m)", result.com_offset)):
        print(f"{fam}  [{est.method}, {est.nit} iterations, {est.wall_time:.2f} s: {est.message}]")
        sigma = None if est.covariance is None else np.sqrt(np.diag(est.covariance))
        for k, name in enumerate(est.names):
            sig = "" if sigma is None else f" ± {sigma[k]:.2e} (1σ)"
            err = "" if est.errors is None else f"   error {est.errors[k]:+.3e}"
            print(f"  {name:8s} {est.x[k]:+.10g}{sig}{err}")
    return 0 if result.success else 1


def _pso_options(args, method: str) -> dict:
    if args.max_iter and method != "paper-pso":
        raise FlybyinvError(f"--max-iter applies to the paper-pso method only, not {method!r}")
    return {"max_iter": args.max_iter} if args.max_iter else {}


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="flybyinv", description="Asteroid mass distribution from a "
                                "close planetary flyby (forward model and inversion).")
    p.add_argument("--version", action="version", version=f"flybyinv {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("reproduce", help="the paper's Section 3: five cases simulated, "
                       "inverted and reported (Table 3, Figs. 2-9)")
    s.add_argument("--out", default="reproduce-report", help="report folder "
                   "(default reproduce-report); finished cases there are reused")
    s.add_argument("--full", action="store_true",
                   help="the paper's sizes (2000 PSO iterations, 20,000 points) instead of the "
                   "quick default")
    s.add_argument("--shape", help="shape-model file for the Apophis cases (default: built-in)")
    s.add_argument("--units", default="km", help="length unit of --shape (default km)")
    s.add_argument("--scale-to", type=float, metavar="METRES",
                   help="scale --shape to this longest extent (for normalised models)")
    s.add_argument("--seed", type=int, default=2029, help="PSO seed (default 2029)")
    s.set_defaults(func=_cmd_reproduce)

    s = sub.add_parser("invert", help="invert an observation file for the inertia ratios and "
                       "the centre-of-mass offset")
    s.add_argument("observations", help="observation file (.ecsv or .csv)")
    s.add_argument("--body", required=True, help="truth.json from `flybyinv simulate` (bounds "
                   "and true values), or a shape (file, apophis-like, ellipsoid:A,B,C) whose "
                   "bounding box bounds the offset search")
    s.add_argument("--units", default="km", help="length unit of a shape file (default km)")
    s.add_argument("--method", default="paper-pso",
                   help="inertia estimator: paper-pso (default; the paper's Euler residual + "
                   "PSO), linear (closed form), integral, batch (attitude-arc least squares)")
    s.add_argument("--com-method", default="paper-pso",
                   help="centre-of-mass estimator: paper-pso (default; the paper's Kepler fit), "
                   "joint (initial state and offset together), batch")
    s.add_argument("--window", type=float, nargs=2, metavar=("T0", "T1"),
                   help="time window (s) of the data to use")
    s.add_argument("--max-iter", type=int, help="PSO iterations (default 2000)")
    s.add_argument("--seed", type=int, default=0, help="PSO seed (default 0)")
    s.add_argument("--json", action="store_true", help="print the estimates as JSON")
    s.set_defaults(func=_cmd_invert)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=_cmd_scenarios)

    s = sub.add_parser("simulate", help="propagate a scenario and write trajectory, "
                       "observations and truth.json")
    s.add_argument("scenario", help="built-in scenario name or a TOML file")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--shape", help="use this shape-model file instead of the scenario's shape")
    s.add_argument("--units", default="km", help="length unit of --shape (default km)")
    s.add_argument("--scale-to", type=float, metavar="METRES",
                   help="scale --shape to this longest extent (for normalised models)")
    s.add_argument("--n-points", type=int, help="number of mass points")
    s.add_argument("--noise", choices=["none", "paper-baseline"], help="observation noise")
    s.add_argument("--seed", type=int, help="noise seed")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=_cmd_simulate)

    s = sub.add_parser("body", help="mass properties of a shape and density model")
    s.add_argument("shape", help="shape file (OBJ/PLY/STL/vertex-facet text), 'apophis-like', "
                   "or ellipsoid:A,B,C (semi-axes, m)")
    s.add_argument("--density", default="uniform",
                   help="uniform | radial | bilobed | rubble-pile (default uniform)")
    s.add_argument("--scale-to", type=float, metavar="METRES",
                   help="scale the shape to this longest extent (m)")
    s.add_argument("--units", default="km", help="length unit of a shape file (default km)")
    s.add_argument("--n-points", type=int, default=20_000, help="mass points (default 20000)")
    s.add_argument("--mass", type=float, default=4.6e10, help="total mass, kg (default 4.6e10)")
    s.add_argument("--json", action="store_true", help="print JSON (for scripts)")
    s.set_defaults(func=_cmd_body)
    return p


def register(name: str, configure) -> None:
    """Hook for later stages to add subcommands (``configure(subparsers)``)."""
    _EXTRA.append((name, configure))


_EXTRA: list = []


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (FlybyinvError, ValueError, FileNotFoundError, OSError) as exc:
        print(f"flybyinv {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"flybyinv {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
