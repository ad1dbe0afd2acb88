"""Command-line interface: a thin layer over the public API (no science here).

    flybyinv reproduce [--out DIR] [--full] [--shape FILE]
    flybyinv scenarios
    flybyinv simulate SCENARIO --out DIR [--shape FILE] [--noise SPEC] [--window T0 T1]
    flybyinv invert OBSERVATIONS --body BODY [--method paper-pso] [--window T0 T1]
                    [--moments3 on|off|auto] [--option K=V ...] [--com-option K=V ...]
                    [--allow-bound] [--json]
    flybyinv body SHAPE [--density MODEL] [--scale-to METRES] [--json]

Exit codes: 0 success; 1 an estimate the estimator does not stand behind (status <= 0);
2 bad input (message on stderr); 3 an estimate at a bound of its search box (``invert``
without ``--allow-bound``); 130 interrupted. Warnings of flybyinv (PlausibilityWarning,
ObservabilityWarning, ...) are printed to stderr as ``flybyinv CMD: warning: Class: text``.

One module per subcommand (``cli/<command>.py``), each with ``configure(subparsers)`` that adds
its parser and sets ``func`` to the function that runs it. A new subcommand is a new module named
in :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from ..errors import FlybyinvError

COMMANDS = ["reproduce", "invert", "scenarios", "simulate", "body", "validate", "interior", "aime",
            "study"]
"""Subcommand modules of this package, in the order ``--help`` lists them."""
COMMANDS += ["campaign", "report", "campaigns"]  # issue 9: noise campaigns
COMMANDS += ["plan"]  # issue 17: the 2029 observing plan in instrument units


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    p = argparse.ArgumentParser(prog="flybyinv", description="Asteroid mass distribution from a "
                                "close planetary flyby (forward model and inversion).")
    p.add_argument("--version", action="version", version=f"flybyinv {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").configure(sub)
    return p


def _flybyinv_warning_classes() -> list[type]:
    from .. import errors

    return [c for c in vars(errors).values()
            if isinstance(c, type) and issubclass(c, Warning)]


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.warnings = []  # (class name, text) of every warning shown, for --json output

    def show(message, category, filename, lineno, file=None, line=None):
        args.warnings.append((category.__name__, str(message)))
        print(f"flybyinv {args.command}: warning: {category.__name__}: {message}",
              file=sys.stderr)

    try:
        with warnings.catch_warnings():
            for cls in _flybyinv_warning_classes():
                warnings.filterwarnings("always", category=cls)
            warnings.showwarning = show
            return args.func(args)
    except (FlybyinvError, ValueError, FileNotFoundError, OSError) as exc:
        print(f"flybyinv {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"flybyinv {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
