"""apophis-2029-radar cut to 11 h at 60 s (two astrometry nights and the first Goldstone pass:
the shortest arc that still determines the offset), for the instrument-file tests."""

from __future__ import annotations

from pathlib import Path

from flybyinv.scenarios.schema import BUILTIN_DIR

END = 39600.0
"""End of the cut arc (s)."""


def short_radar_toml(tmp: Path, scenario: str = "apophis-2029-radar") -> Path:
    """The built-in ``scenario`` (apophis-2029-radar, or apophis-2029-plan: the same arc and
    sampling lines) cut as above, written to ``tmp/<scenario>-short.toml`` (1000 mass points)."""
    text = (BUILTIN_DIR / f"{scenario}.toml").read_text()
    for old, new in (("n_points = 20000", "n_points = 1000"),
                     ("duration = 122400.0", f"duration = {END}"),
                     ("output_step = 5.0", "output_step = 60.0"),
                     ("cadence = 5.0 ", "cadence = 60.0 "),
                     ("window = [0.0, 122400.0]", f"window = [0.0, {END}]")):
        assert old in text, old
        text = text.replace(old, new)
    p = Path(tmp) / f"{scenario}-short.toml"
    p.write_text(text)
    return p
