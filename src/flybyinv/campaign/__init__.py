"""How sure we are: studies that run the pipeline many times (reproduction, Monte Carlo)."""

from .reproduce import PAPER_CASES, CaseResult, ReproduceSettings, reproduce, run_case  # noqa: F401
