"""``flybyinv aime``: AIME's reference case as AIME defines it (issue 18).

Formal sigma of the chosen parameter set, the Monte Carlo scatter with ``--draws N > 0``, and the
forward run's spin change; Markdown by default, JSON with ``--json`` (keys ``formal_sigma.<name>``,
``mc_scatter.<name>``, ``forward.{period_start_h, period_end_h, period_min_h, period_max_h,
pole_change_deg}``), and the sigma of K22, K20, K3m from spin-only data vs with the attitude and
orbit data flybyinv fits, on the same flight (``information``; :mod:`flybyinv.studies.
aime_information`); with ``--sample`` the sampled posterior against the Gaussian and its corner
plot (``posterior``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path


def run(args) -> int:
    from ..report.corner import corner_figure, gaussian_statement
    from ..studies.aime import aime_case, aime_reference, format_report
    from ..studies.aime_information import format_information, information_table

    pole = None if args.pole_prior_deg is None else math.radians(args.pole_prior_deg)
    case_run = aime_case(args.case)
    rep = aime_reference(args.case, parameters=args.parameters, n_draws=args.draws,
                         seed=args.seed, convention=args.convention,
                         pole_likelihood=args.pole_likelihood, pole_prior=pole,
                         rate_prior=args.rate_prior, progress=not args.json, case_run=case_run)
    parts = [format_report(rep)]
    if args.sample:
        from ..studies.aime_posterior import aime_posterior, format_posterior

        opts = {} if args.sample_steps is None else (
            {"max_steps": args.sample_steps, "block": min(200, args.sample_steps)}
            if args.sample == "mcmc" else {"max_calls": args.sample_steps})
        post, fit = aime_posterior(case_run, parameters=args.parameters, method=args.sample,
                                   seed=args.seed, convention=args.convention,
                                   pole_likelihood=args.pole_likelihood, stride=args.stride,
                                   sampler_options=opts)
        p = fit.posterior
        cmp = p.compare_gaussian(fit.x, fit.covariance, n_sigma=post["n_sigma"])
        post["statement"] = gaussian_statement(cmp, converged=fit.status > 0)
        if args.figures:
            stem = Path(args.figures) / f"aime-{args.case}-{args.parameters}-{args.sample}-corner"
            stem.parent.mkdir(parents=True, exist_ok=True)
            conv = "" if fit.status > 0 else " (NOT converged)"
            post["figures"] = [str(x) for x in corner_figure(
                p.samples, list(fit.names), fit.x, fit.covariance, stem, seed=args.seed,
                title=f"{rep['scenario']}, '{args.parameters}', {args.sample}{conv}: samples "
                      f"(grey) vs Gaussian (red, 1 and 2 sigma)")]
        rep["posterior"] = post
        parts.append(format_posterior(post))
    if not args.no_information:
        rep["information"] = information_table(args.case, case_run=case_run)
        parts.append(format_information(rep["information"]))
    text = json.dumps(rep, indent=1) if args.json else "\n\n".join(parts)
    print(text)
    if args.out:
        Path(args.out).write_text(json.dumps(rep, indent=1))
        if not args.json:
            print(f"wrote {args.out}")
    return 0


def configure(sub) -> None:
    from ..invert.inertia.spin_sets import CONVENTIONS, PARAMETER_SETS, POLE_LIKELIHOODS

    s = sub.add_parser("aime", help="AIME's reference case (Dinsmore & de Wit 2022) as AIME "
                       "defines it: formal sigma of gamma0, K22, K20, K3m (and the initial spin "
                       "with --parameters full), Monte Carlo scatter, forward run")
    s.add_argument("--case", choices=("asymmetric", "symmetric"), default="asymmetric",
                   help="reference body (default asymmetric: K22 0.052, K20 -0.202)")
    s.add_argument("--parameters", choices=tuple(PARAMETER_SETS), default="aime",
                   help="aime: AIME's ten, spin known (default); full: + pole and rate; "
                        "aime-k2: gamma0, K22, K20")
    s.add_argument("--draws", type=int, default=0, help="Monte Carlo draws (default 0)")
    s.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    s.add_argument("--convention", choices=CONVENTIONS, default="aime",
                   help="gamma0: AIME's z-y-z roll (default) or from the perigee direction")
    s.add_argument("--pole-likelihood", choices=POLE_LIKELIHOODS, default="aime",
                   help="pole term: AIME's theta^2/sigma^2 (default) or the noise's variance")
    s.add_argument("--pole-prior-deg", type=float, default=None,
                   help="Gaussian prior on the initial pole, 1-sigma (deg; --parameters full)")
    s.add_argument("--rate-prior", type=float, default=None,
                   help="Gaussian prior on the initial spin rate, relative 1-sigma (with "
                        "--pole-prior-deg)")
    s.add_argument("--sample", choices=("mcmc", "nested"), default=None,
                   help="also sample the posterior of one noisy data set (seed --seed) from its "
                        "least-squares solution: emcee (converged at >= 50 tau) or dynesty; "
                        "compared with the Gaussian (JSON key 'posterior')")
    s.add_argument("--sample-steps", type=int, default=None,
                   help="most emcee steps (or dynesty likelihood calls) of --sample")
    s.add_argument("--stride", type=int, default=1,
                   help="--sample: keep every k-th 2-minute sample (default 1: AIME's data)")
    s.add_argument("--figures", default=None,
                   help="--sample: write the corner plot (PNG + PDF) into this directory")
    s.add_argument("--no-information", action="store_true",
                   help="leave out the table of sigma from spin-only data vs with flybyinv's "
                        "attitude and orbit data (JSON key 'information')")
    s.add_argument("--json", action="store_true", help="print the report as JSON")
    s.add_argument("--out", help="also write the report as JSON here")
    s.set_defaults(func=run)
