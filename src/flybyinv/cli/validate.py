"""``flybyinv validate``: measure the README's validation table (closed forms, cross-model checks)."""

from __future__ import annotations

import json
import sys


def run(args) -> int:
    from ..studies.validate import validate, validation_markdown

    rows = validate(args.rows or None, large=args.large, progress=not args.json)
    if args.json:
        print(json.dumps([{"key": r.key, "check": r.check, "values": r.values,
                           "bounds": r.bounds, "passed": r.passed, "seconds": r.seconds}
                          for r in rows], indent=1))
    else:
        print(validation_markdown(rows), end="")
        print(f"({sum(r.seconds for r in rows):.0f} s)")
    failed = [r.key for r in rows if not r.passed]
    if failed:
        print(f"flybyinv validate: rows above their physics bound: {', '.join(failed)}",
              file=sys.stderr)
        return 1
    return 0


def configure(sub) -> None:
    from ..studies.validate import CHECKS

    s = sub.add_parser("validate", help="measure the README's validation table (about a "
                       "minute); exit 1 if a row exceeds its physics bound")
    s.add_argument("rows", nargs="*", metavar="ROW",
                   help=f"rows to measure (default all): {', '.join(CHECKS)}")
    s.add_argument("--large", action="store_true",
                   help="add the 10^6-point cloud to the cloud-inertia row")
    s.add_argument("--json", action="store_true", help="values, bounds and timings as JSON")
    s.set_defaults(func=run)
