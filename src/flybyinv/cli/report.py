"""``flybyinv report STORE --out DIR``: figures and tables of a campaign store."""

from __future__ import annotations


def run(args) -> int:
    from ..campaign.analysis import summarise
    from ..report.campaign_report import write_campaign_report
    from ..studies.fig10 import fig10_results, is_readings_campaign

    summary = summarise(args.store)
    if is_readings_campaign(summary.campaign):  # the Fig. 10 readings study (issue 21)
        from ..report.fig10_readings import write_fig10_report

        paths = write_fig10_report(fig10_results(args.store), args.out)
        print(f"wrote {paths['report']}, {paths['csv']}, {paths['json']} and the Fig. 10 "
              f"figure (PNG + PDF) in {args.out} (a readings campaign: its own report)")
        return 0
    paths = write_campaign_report(summary, args.out)
    print(f"wrote {paths['report']}, {len(paths['figures'])} figure files (PNG + PDF) and the "
          f"CSV tables in {args.out}")
    return 0


def configure(sub) -> None:
    s = sub.add_parser("report", help="report of a campaign store: Figs. 10-12, estimator "
                       "comparison, calibration, required-accuracy map")
    s.add_argument("store", help="campaign store written by `flybyinv campaign`")
    s.add_argument("--out", default="campaign-report", help="report folder (default "
                   "campaign-report)")
    s.set_defaults(func=run)
