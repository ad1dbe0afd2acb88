"""``flybyinv reproduce``: the paper's Section 3 as one command."""

from __future__ import annotations

from pathlib import Path

from ..errors import FlybyinvError
from ._shared import add_units_argument, print_summary


def _check_shape(args):
    """Read --shape (units, scale) and show its size and density before any case runs."""
    from ..body import load_shape, scale_to_extent
    from ..body.summary import summarise, warn_if_implausible
    from ._shared import units_value

    shape = load_shape(args.shape, units=units_value(args.units))
    if args.scale_to is not None:
        shape = scale_to_extent(shape, args.scale_to)
    from ..scenarios import load_scenario

    mass = load_scenario("paper-apophis-homogeneous").body["total_mass"]  # the Apophis cases'
    summary = summarise(shape, mass)
    print(f"shape      {args.shape} (units {args.units}"
          + ("" if args.scale_to is None else f", scaled to {args.scale_to:g} m") + ")")
    print_summary(summary)
    warn_if_implausible(summary)


def run(args) -> int:
    from ..report import write_reproduction_report
    from ..studies import ReproduceSettings, reproduce

    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise FlybyinvError(f"--out {out}: exists and is not a folder")
    extra = {"seed": args.seed}
    if args.shape:
        _check_shape(args)  # seconds, not after the other cases' minutes
        extra.update(shape_file=str(Path(args.shape).resolve()), shape_units=args.units,
                     shape_scale_to=args.scale_to)
    elif args.scale_to is not None:
        raise FlybyinvError("--scale-to applies to --shape; give the shape file too")
    settings = (ReproduceSettings.full if args.full else ReproduceSettings.quick)(**extra)
    results = reproduce(args.out, settings, progress=True)
    paths = write_reproduction_report(results, settings, args.out)
    print(f"wrote {paths['report']}, {paths['results']} and {len(paths['figures'])} figures "
          f"(PNG + PDF) in {Path(args.out) / 'figures'}")
    return 0


def configure(sub) -> None:
    s = sub.add_parser("reproduce", help="the paper's Section 3: five cases simulated, "
                       "inverted and reported (Table 3, Figs. 2-9)")
    s.add_argument("--out", default="reproduce-report", help="report folder "
                   "(default reproduce-report); finished cases there are reused")
    s.add_argument("--full", action="store_true",
                   help="the paper's sizes (2000 PSO iterations, 20,000 points) instead of the "
                   "quick default")
    s.add_argument("--shape", help="shape-model file for the Apophis cases (default: built-in); "
                   "read, and its size and density shown, before any case runs")
    add_units_argument(s, "--shape")
    s.add_argument("--scale-to", type=float, metavar="METRES",
                   help="scale --shape to this longest extent (for normalised models)")
    s.add_argument("--seed", type=int, default=2029, help="PSO seed (default 2029)")
    s.set_defaults(func=run)
