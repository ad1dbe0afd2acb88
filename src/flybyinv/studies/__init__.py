"""One-off studies built on the campaign machinery's public functions (issue 19 item 3): the
paper's Section 3 reproduction, its Section 3.3 and Fig. 10 readings, the validation checks, the
2029 study and observing plan, AIME's reference case. ``flybyinv.campaign`` holds the machinery
(spec, grid, run, executors, draw, truth, store, analysis, Cramér–Rao scans); no study reaches
into ``flybyinv.core``."""

from .reproduce import PAPER_CASES, CaseResult, ReproduceSettings, reproduce, run_case  # noqa: F401
