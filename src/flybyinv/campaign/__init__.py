"""Campaign machinery: a noise campaign's spec and grid, its run on executors, one draw, the
truth, the SQLite store, its analysis and Cramér–Rao scans. The one-off studies built on it live
in :mod:`flybyinv.studies`."""

from .run import CampaignRun, run_campaign  # noqa: F401  (issue 9: noise campaigns)
from .spec import Campaign, list_campaigns, load_campaign, parse_campaign  # noqa: F401
from .store import CampaignStore, open_store  # noqa: F401
