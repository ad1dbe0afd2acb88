"""The paper's Section 3.3 as part of ``flybyinv reproduce``: a small run or the full campaign.

``run_section33(out)`` runs the built-in ``paper-section-3.3`` campaign into a store in ``out``
(resumable like any campaign); ``flybyinv.report.campaign_report.section33_markdown(out)``
writes its report there and returns the lines for the reproduction report.

* small (default, ``reproduce``): 10 draws per configuration, the Figs. 10–12 grid without the
  required-accuracy Monte Carlo points; the closed-form ``linear`` estimator only at baseline and
  the paper's PSO offset fit (200 iterations, 20 particles) only at baseline and the reduced
  levels (Fig. 12b): the paper's
  own estimators carry Figs. 11–12, ours the comparison. A couple of minutes on two cores.
* full (``reproduce --full``): the built-in campaign as written, 100 draws.

Beside it, in ``out/fig10-readings``, the Fig. 10 readings study (issue 21,
:mod:`flybyinv.studies.fig10`): small (10 draws; the swarm for the literal and the matching
reading, the closed-form minimiser of the same fitness for the others) or full (50 draws).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from ..campaign.spec import Campaign, load_campaign

SMALL_DRAWS = 10


def section33_campaign(full: bool = False, draws: int | None = None) -> Campaign:
    """The campaign :func:`run_section33` runs (see the module docstring)."""
    c = load_campaign("paper-section-3.3")
    if not full:
        confs = tuple(x for x in c.configurations if x.sweep != "accuracy")
        only = {"linear": ("baseline",), "paper-pso-offset": ("baseline", "fig12b*")}
        small_pso = {"max_iter": 200, "n_particles": 20}  # the paper's offset PSO: ~10x cheaper
        ests = tuple(replace(e, configurations=only.get(e.name, e.configurations),
                             options={**e.options, **small_pso}
                             if e.name == "paper-pso-offset" else e.options)
                     for e in c.estimators)
        c = c.replace(configurations=confs, estimators=ests, draws=SMALL_DRAWS,
                      name="paper-section-3.3-small")
    if draws is not None:
        c = c.replace(draws=draws)
    return c


def section33_store(out, full: bool = False) -> Path:
    """Store of the small or the full Section 3.3 run inside ``out``."""
    return Path(out) / ("store-full.sqlite" if full else "store-small.sqlite")


def run_section33(out, *, full: bool = False, draws: int | None = None, workers=None,
                  progress=True):
    """Run (or resume) Section 3.3 into ``out`` and the Fig. 10 readings into
    ``out/fig10-readings``; return the Section 3.3
    :class:`~flybyinv.campaign.run.CampaignRun`. Draw its report with
    :func:`flybyinv.report.campaign_report.section33_markdown` (or ``flybyinv report``).

    The small and the full run keep separate stores; a store written by another code version
    is started afresh (``force``)."""
    from ..campaign.run import run_campaign
    from ..studies.fig10 import run_fig10

    done = run_campaign(section33_campaign(full, draws), section33_store(out, full),
                        workers=workers, force=True,
                        progress="Section 3.3 draws" if progress else False)
    run_fig10(Path(out) / "fig10-readings", full=full, workers=workers, progress=progress)
    return done
