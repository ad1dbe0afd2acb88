"""The list of slow tests, ``tests/slow.txt`` (read by ``tests/conftest.py``, issue 19 item 5)."""

from __future__ import annotations

from pathlib import Path

SLOW_LIST = Path(__file__).with_name("slow.txt")


def slow_prefixes(path: Path = SLOW_LIST) -> tuple[str, ...]:
    """Node-id prefixes of the tests marked ``slow`` (``tests/slow.txt``; ``#`` comments)."""
    lines = (ln.split("#", 1)[0].strip() for ln in path.read_text().splitlines())
    return tuple(ln for ln in lines if ln)
