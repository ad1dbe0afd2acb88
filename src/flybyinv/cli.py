"""Command-line interface: a thin layer over the public API (no science here).

    flybyinv scenarios
    flybyinv simulate SCENARIO --out DIR [--shape FILE] [--noise paper-baseline] [--seed N]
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


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = argparse.ArgumentParser(prog="flybyinv", description="Asteroid mass distribution from a "
                                "close planetary flyby (forward model and inversion).")
    p.add_argument("--version", action="version", version=f"flybyinv {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=_cmd_scenarios)

    s = sub.add_parser("simulate", help="propagate a scenario and write trajectory, "
                       "observations and truth.json")
    s.add_argument("scenario", help="built-in scenario name or a TOML file")
    s.add_argument("--out", required=True, help="output folder")
    s.add_argument("--shape", help="use this shape-model file instead of the scenario's shape")
    s.add_argument("--units", default="km", help="length unit of --shape (default km)")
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
