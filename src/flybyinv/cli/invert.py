"""``flybyinv invert``: inertia ratios and centre-of-mass offset from an observation file."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import FlybyinvError
from ._estimates import (
    EXIT_AT_BOUND,
    EXIT_UNTRUSTED,
    _at_bound,
    _body_record,
    _labels,
    _print_table,
    _trust,
    _untrusted_beyond_bound,
)
from ._shared import add_units_argument, parse_options, resolve_window, shape_from_arg


def _body_for_inversion(spec: str, units: str, obs):
    """``--body``: a ``truth.json`` from ``flybyinv simulate`` (bounds and truth) or a shape."""
    from ..body import build_body

    if spec.endswith(".json"):
        from ..scenarios import build_scenario_body, parse_scenario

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
    from ..body.summary import summarise, warn_if_implausible

    shape = shape_from_arg(spec, units)
    warn_if_implausible(summarise(shape, None))  # size only: the mass is not known here
    return build_body(shape, n_points=5000), None


def _options(args):
    """Inertia and offset estimator options (their options objects, :mod:`flybyinv.invert.
    common.options`) from --max-iter, --moments3, --option, --com-option.

    ``--moments3 on|off|auto`` goes (as True, False, "auto") to each estimator that has the
    option (an explicit ``--option``/``--com-option moments3=...`` wins); not given, each
    estimator keeps its own default.
    """
    from ..invert import COM_METHODS, INERTIA_METHODS

    inertia = parse_options(args.option, "--option")
    com = parse_options(args.com_option, "--com-option")
    out = []
    for flag, method, registry, opts in (("--option", args.method, INERTIA_METHODS, inertia),
                                         ("--com-option", args.com_method, COM_METHODS, com)):
        cls = registry[method].options
        if args.max_iter and method == "paper-pso":
            opts.setdefault("max_iter", args.max_iter)
        if args.moments3 is not None and "moments3" in cls.names():
            opts.setdefault("moments3", {"on": True, "off": False, "auto": "auto"}[args.moments3])
        out.append(cls.from_mapping(opts, source=flag))
    if args.max_iter and "paper-pso" not in (args.method, args.com_method):
        raise FlybyinvError(f"--max-iter applies to the paper-pso method only, not --method "
                            f"{args.method!r} / --com-method {args.com_method!r} (use --option / "
                            "--com-option)")
    if args.moments3 == "on" and not ("moments3" in inertia or "moments3" in com):
        raise FlybyinvError(f"--moments3 on: neither --method {args.method!r} nor --com-method "
                            f"{args.com_method!r} has degree-3 moments; use --method batch "
                            "(or linear / integral where they take `moments3`)")
    return tuple(out)


def default_com_method(method: str) -> str:
    """The offset estimator that goes with ``--method``: the paper's with the paper's, else the
    joint fit of the initial orbit state and the offset."""
    return "paper-pso" if method == "paper-pso" else "joint"


def run(args) -> int:
    from ..invert import invert
    from ..observe import read_observations
    from ..observe.merge import merge_tracks
    from .invert_measured import is_measured_input
    if is_measured_input(args.observations, args.apriori_orbit):  # instrument files (issue 17)
        from .invert_measured import run as run_measured
        return run_measured(args)
    if args.spin_start:
        raise FlybyinvError("--spin-start applies to photometry/imaging files only")
    if args.com_method is None:
        args.com_method = default_com_method(args.method)
    inertia_options, com_options = _options(args)  # option errors before reading any data
    tracks = [read_observations(path) for path in args.observations]
    obs = merge_tracks(tracks, labels=[Path(p).name for p in args.observations])
    window, tp = resolve_window(args.window, obs)
    com_window, tp_c = resolve_window(args.com_window, obs, "--com-window")
    tp = tp if tp is not None else tp_c
    bounds, truth = _body_for_inversion(args.body, args.units, obs)
    if hasattr(inertia_options, "for_body"):   # "linear": the body is known (issue 7)
        bounded = inertia_options.for_body(bounds, digits=3)
        if bounded is not inertia_options and not args.json:
            from ..invert.inertia.linear_errors import DENSITY_CONTRAST_MARGIN
            print(f"linear: octupole bound {bounded.octupole_bound:g} m (the --body's own "
                  f"degree-3 moments plus a {DENSITY_CONTRAST_MARGIN:.0%} density contrast; "
                  "--option octupole_bound=M to change it)")
        inertia_options = bounded
    result = invert(obs, bounds, inertia_method=args.method, com_method=args.com_method,
                    window=window, com_window=com_window, truth=truth, rng=args.seed,
                    inertia_options=inertia_options, com_options=com_options,
                    com_first=args.com_first)
    estimates = (("inertia ratios", result.inertia), ("COM offset (m)", result.com_offset))
    bound = [_at_bound(est) for _, est in estimates]
    at_bound = [est for (_, est), b in zip(estimates, bound, strict=True) if b]
    if any(_untrusted_beyond_bound(est) for _, est in estimates):
        rc = EXIT_UNTRUSTED  # --allow-bound forgives a bound, never a failed observability check
    elif at_bound and not args.allow_bound:
        rc = EXIT_AT_BOUND
    else:
        rc = 0
    if args.json:
        out = result.to_dict()
        for fam, (_, est), b in zip(("inertia", "com_offset"), estimates, bound, strict=True):
            out[fam].pop("history_x", None)
            out[fam].pop("history_f", None)
            out[fam]["labels"] = _labels(est)
            out[fam]["at_bound"] = b
            out[fam].update(_trust(est))
            if (est.meta or {}).get("noise_free_data"):
                out[fam]["sigma_note"] = "noise-free data: the covariance is not a sigma"
        out["body"] = _body_record(args.body, args.units)
        out["run"] = {
            "window_s": None if window is None else list(window),
            "com_window_s": None if com_window is None else list(com_window),
            "perigee_time_s": tp, "com_first": args.com_first,
            "observations": list(args.observations),
            "observation_model": obs.model.to_meta(),
            "options": {"inertia": inertia_options.changed(),   # all: each estimate's
                        "com_offset": com_options.changed()},  # "options"
            "warnings": [{"class": c, "message": m} for c, m in getattr(args, "warnings", [])],
            "exit_code": rc}
        print(json.dumps(out, indent=2, default=str))
    else:
        where = ""
        if tp is not None:
            inside = "inside" if obs.t[0] <= tp <= obs.t[-1] else "outside"
            where = (f" (Kepler perigee of the observed orbit at {tp:.6g} s, {inside} the data "
                     f"[{obs.t[0]:.6g}, {obs.t[-1]:.6g}] s)")
        for label, w in (("window", window), ("offset window", com_window)):
            if w is not None:
                print(f"{label} [{w[0]:.6g}, {w[1]:.6g}] s{where}")
        for title, est in estimates:
            _print_table(title, est)
    if at_bound and rc != 0:
        names = ", ".join(est.method for est in at_bound)
        print(f"flybyinv invert: {names}: estimate at a bound of the search box; widen the box "
              "with --option/--com-option, or pass --allow-bound to accept it", file=sys.stderr)
    if rc == EXIT_UNTRUSTED:
        why = "; ".join(f"{t}: {_trust(e)['reason']}" for t, e in estimates
                        if not _trust(e)["trusted"])
        print(f"flybyinv invert: not trusted ({why}); exit {EXIT_UNTRUSTED}, not forgiven by "
              "--allow-bound", file=sys.stderr)
    elif rc == EXIT_AT_BOUND:
        print(f"flybyinv invert: exit {EXIT_AT_BOUND} (estimate at a bound)", file=sys.stderr)
    return rc


def configure(sub) -> None:
    s = sub.add_parser(
        "invert", help="invert an observation file for the inertia ratios and the "
        "centre-of-mass offset",
        epilog=f"Exit codes: 0 all estimates trusted; {EXIT_UNTRUSTED} an estimate failed a "
        "trust check other than the bound (not observable, model rejected, biased, force-model "
        "mismatch: status <= 0) or has no formal covariance (the paper's PSO estimators);"
        f" {EXIT_AT_BOUND} an estimate otherwise trusted is at a bound of its search box (unless "
        "--allow-bound);"
        " 2 bad input. Error columns: inertia ratios relative (x - truth)/|truth| ('rel'), or "
        "absolute where the true ratio is ~0 ('abs'); COM offset absolute in m. σ is the "
        "absolute formal 1σ of the value, in the value's unit.")
    s.add_argument("observations", nargs="+", help="observation file(s) (.ecsv or .csv): the "
                   "track files of one run (observations_<track>.ecsv) are merged, each "
                   "observable used where it is recorded; and instrument files: ADES PSV "
                   "(measurements.psv: radar delay/Doppler, optical astrometry), "
                   "lightcurves.ecsv, images.ecsv (the offset then from the joint fit on "
                   "radar/astrometry, the inertia from the batch fit on photometry/imaging)")
    s.add_argument("--apriori-orbit", metavar="SPK",
                   help="a-priori orbit of instrument files: an SPK kernel (e.g. "
                   "trajectory.bsp of flybyinv simulate); default the state files' positions")
    s.add_argument("--spin-start", metavar="JSON",
                   help="start of the attitude fit on photometry/imaging: q0, omega0 at the "
                   "first sample and ratios (default: the attitude samples and the --body's "
                   "ratios)")
    s.add_argument("--body", required=True, help="truth.json from `flybyinv simulate` (bounds "
                   "and true values), or a shape (file, apophis-like, ellipsoid:A,B,C) whose "
                   "bounding box bounds the offset search")
    add_units_argument(s, "a --body shape file")
    s.add_argument("--method", default="batch",
                   help="inertia estimator: batch (default: attitude-arc least squares with "
                   "covariance, the data's force model), linear (closed form), integral, "
                   "paper-pso (the paper's Euler residual + PSO; no formal σ, so not trusted)")
    s.add_argument("--com-method", default=None,
                   help="centre-of-mass estimator: joint (default: initial orbit state and offset "
                   "together, the data's force model), batch, paper-pso (the paper's Kepler fit; "
                   "the default when --method paper-pso)")
    s.add_argument("--window", nargs=2, metavar=("T0", "T1"),
                   help="time window of the data to use: each edge seconds (time base of the "
                   "file) or perigee-SECONDS / perigee+SECONDS, perigee from the Kepler orbit "
                   "of the first observed state (e.g. --window perigee-20000 perigee+20000)")
    s.add_argument("--com-window", nargs=2, metavar=("T0", "T1"),
                   help="a different window for the centre-of-mass fit (same syntax as "
                   "--window; default --window)")
    s.add_argument("--com-first", action="store_true",
                   help="fit the offset first and use it as the torque arm of the inertia fit "
                   "(removes the ~1e-5 r_o-for-r_c model error of the paper's order)")
    s.add_argument("--moments3", choices=["on", "off", "auto"],
                   help="degree-3 mass moments in the torque model of the estimators that "
                   "have them (linear, integral, batch): on, off, or auto (fit them and keep "
                   "them when the data see them). Not given: each estimator's default (batch: "
                   "auto)")
    s.add_argument("--option", action="append", metavar="KEY=VALUE",
                   help="inertia-estimator option (repeatable), VALUE as a JSON literal where "
                   "it parses: --option max_iter=500 --option diag_bounds=[0.2,5] --option "
                   "moments3=true; the options are those of flybyinv.invert.invert_inertia")
    s.add_argument("--com-option", action="append", metavar="KEY=VALUE",
                   help="centre-of-mass-estimator option (repeatable), as --option")
    s.add_argument("--max-iter", type=int, help="PSO iterations of whichever of --method / "
                   "--com-method is paper-pso (default 2000)")
    s.add_argument("--allow-bound", action="store_true",
                   help=f"exit 0 (not {EXIT_AT_BOUND}) when an estimate is at a bound of its "
                   "search box")
    s.add_argument("--seed", type=int, default=0, help="PSO seed (default 0)")
    s.add_argument("--json", action="store_true", help="print the estimates as JSON, with "
                   "units and relative/absolute labels, warnings and the exit code")
    s.set_defaults(func=run)
