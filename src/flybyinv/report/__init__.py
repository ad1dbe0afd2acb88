"""What we show: tables in the paper's layout and figures (PNG + PDF). Drawing only."""

from .figures import convergence_figure, mass_distribution_figure, save_figure, shape_figure  # noqa: F401
from .reproduction import write_reproduction_report  # noqa: F401
from .tables import parse_table3_markdown, table3_markdown, table3_rows  # noqa: F401
