"""``flybyinv campaign FILE|NAME --store PATH``: run (or resume) a noise campaign."""

from __future__ import annotations


def run(args) -> int:
    from ..campaign.run import run_campaign
    from ..campaign.spec import load_campaign

    campaign = load_campaign(args.campaign)
    if args.draws is not None:
        if args.draws < 1:
            from ..errors import CampaignError
            raise CampaignError(f"`--draws` must be >= 1, got {args.draws}")
        campaign = campaign.replace(draws=args.draws)
    r = run_campaign(campaign, args.store, workers=args.workers, scheduler=args.scheduler,
                     force=args.force, progress=not args.quiet,
                     scheduler_timeout=args.scheduler_timeout,
                     chunk=args.chunk if args.chunk in (None, "auto") else _chunk(args.chunk))
    print(f"campaign {campaign.name!r}: {r.ran} draws run, {r.skipped} already stored, "
          f"{r.total} in all ({r.executor}, {r.workers} workers, {r.wall_s:.1f} s); store "
          f"{r.store}")
    if r.failed_fits:
        print(f"warning: {r.failed_fits} estimator fits raised an error (status -99; see the "
              "report's statuses.csv)")
    return 0


def _chunk(text: str) -> int:
    from ..errors import CampaignError
    try:
        return int(text)
    except ValueError:
        raise CampaignError(f"`--chunk` must be 'auto' or an integer >= 1, got {text!r}"
                            ) from None


def configure(sub) -> None:
    s = sub.add_parser("campaign", help="run or resume a noise campaign (Monte Carlo over "
                       "tracking configurations) into a SQLite store")
    s.add_argument("campaign", help="campaign TOML file or built-in name (flybyinv campaigns)")
    s.add_argument("--store", required=True, help="result store (SQLite); a rerun runs only "
                   "the missing draws")
    s.add_argument("--workers", type=int, help="local worker processes (default: all cores)")
    s.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run on a Dask cluster (started with `dask scheduler` / `dask worker`)")
    s.add_argument("--scheduler-timeout", type=float, default=10.0, metavar="S",
                   help="seconds to wait for the Dask scheduler (default 10)")
    s.add_argument("--chunk", metavar="N|auto", help="draws of one configuration per task "
                   "(auto: ~5 s of work per task from the measured draw time; default: 1 on the "
                   "local pool, so an interrupt loses no finished draw, auto on Dask; the store "
                   "is the same for any chunk)")
    s.add_argument("--draws", type=int, help="draws per configuration (overrides the file; a "
                   "different number makes a different campaign definition)")
    s.add_argument("--force", action="store_true", help="discard a store that holds another "
                   "campaign definition or code version")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=run)
