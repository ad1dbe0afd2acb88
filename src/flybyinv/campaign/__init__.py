"""How sure we are: studies that run the pipeline many times (reproduction, Monte Carlo)."""

from .reproduce import (PAPER_CASES, CaseResult, ReproduceSettings, reproduce,  # noqa: F401
                        run_case)
