"""Durations record of the test suite (issue 19 item 5): docs/test-durations.md and tests/slow.txt.

    python tools/test_durations.py                 # runs the full suite with --durations=0
    python tools/test_durations.py --from-log LOG  # reads the output of such a run
    ... --update-slow                              # also rewrites the measured part of slow.txt

Each test's time is its setup + call + teardown (a session fixture's setup is counted on the
first test that asks for it). ``--update-slow`` lists every test over ``--threshold`` seconds
(default 5) below the ``# measured`` line of ``tests/slow.txt``; the entries above it stay."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import defaultdict
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINE = re.compile(r"^\s*(\d+(?:\.\d+)?)s\s+(setup|call|teardown)\s+(\S.*?)\s*$")
MEASURED = "# measured (tools/test_durations.py --update-slow)"


def parse_durations(text: str) -> dict[str, float]:
    """``{node id: setup + call + teardown seconds}`` from pytest's ``--durations`` lines."""
    out: dict[str, float] = defaultdict(float)
    for line in text.splitlines():
        m = LINE.match(line)
        if m:
            out[m.group(3)] += float(m.group(1))
    return dict(out)


def markdown(durations: dict[str, float], source: str, threshold: float) -> str:
    total = sum(durations.values())
    slow = {k: v for k, v in durations.items() if v >= threshold}
    rows = sorted(durations.items(), key=lambda kv: -kv[1])
    lines = [
        "# Test durations", "",
        f"Written by `tools/test_durations.py` on {date.today().isoformat()} from {source}.",
        (f"{len(durations)} tests timed, {total:.0f} s in all; {len(slow)} over {threshold:g} s "
         f"({sum(slow.values()):.0f} s) — those are the `slow` ones (`tests/slow.txt`), which "
         "the default `pytest` deselects and the README's command (`-m \"slow or not slow\"`) "
         "runs."),
        "", "| seconds | test |", "|---:|---|"]
    lines += [f"| {v:.1f} | `{k}` |" for k, v in rows if v >= 0.5]
    return "\n".join(lines) + "\n"


def update_slow(path: Path, durations: dict[str, float], threshold: float) -> None:
    text = path.read_text()
    head = text.split(MEASURED)[0].rstrip("\n")
    ids = sorted(k for k, v in durations.items() if v >= threshold)
    path.write_text(head + "\n\n" + MEASURED + "\n" + "\n".join(ids) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from-log", type=Path, help="output of a pytest --durations=0 run")
    ap.add_argument("--source", help="what the log is (written into the record)")
    ap.add_argument("--threshold", type=float, default=5.0, help="slow above (s; default 5)")
    ap.add_argument("--update-slow", action="store_true", help="rewrite tests/slow.txt too")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "test-durations.md")
    a = ap.parse_args(argv)
    if a.from_log:
        text, source = a.from_log.read_text(), a.source or f"the log {a.from_log.name}"
    else:
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m",
               "slow or not slow", "--durations=0", "--durations-min=0"]
        text = subprocess.run(cmd, check=False, cwd=ROOT, capture_output=True, text=True).stdout
        source = a.source or "a full run (`pytest -m \"slow or not slow\" --durations=0`)"
    durations = parse_durations(text)
    if not durations:
        print("no --durations lines found", file=sys.stderr)
        return 1
    a.out.write_text(markdown(durations, source, a.threshold))
    if a.update_slow:
        update_slow(ROOT / "tests" / "slow.txt", durations, a.threshold)
    print(f"wrote {a.out} ({len(durations)} tests)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
