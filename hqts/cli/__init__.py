"""The ``hqts`` command line.

Each sub-command lives in its own module with a ``register(subparsers)`` function that adds
its parser and sets ``func`` (a callable ``args -> int`` exit code).
"""

from __future__ import annotations

import time

#: When the command started: ``hqts/__init__.py`` loads nothing eagerly, so this module is
#: among the first imported, and a time limit covers the imports, reading and all after.
STARTED_AT = time.perf_counter()

import argparse  # noqa: E402
import importlib  # noqa: E402
import logging  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402

from hqts.base.errors import HQTSError, Terminated  # noqa: E402

#: Modules under ``hqts.cli`` that provide sub-commands, in help order.
COMMANDS = ("solve", "check", "generate", "tsptw", "cqm", "bench", "experiment", "report")


def build_parser() -> argparse.ArgumentParser:
    from hqts import __version__

    parser = argparse.ArgumentParser(
        prog="hqts",
        description="Hybrid Quantum Tabu Search for CVRPTW and TSPTW.",
    )
    parser.add_argument("--version", action="version", version=f"hqts {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more logging")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"hqts.cli.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hqts`` console script; returns the exit code."""
    # A time limit covers the whole command: run as the console script (no argv given),
    # that starts with this module's import; called from Python (tests) it starts now.
    started_at = STARTED_AT if argv is None else time.perf_counter()
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
    )
    # The README promises that the Leap token is never logged, by any library (-vv shows
    # dwave-cloud-client's DEBUG records, which hold its whole configuration).
    from hqts.base.redact import install as redact_logs

    redact_logs()
    if args.command is None:
        # Plain `hqts` behaves like `hqts solve` on the bundled demo instance.
        args = parser.parse_args(["solve", *(argv or sys.argv[1:])])
    args.started_at = started_at
    try:
        return int(args.func(args))
    except HQTSError as exc:
        print(f"hqts: {exc}", file=sys.stderr)
        return 2
    except Terminated:
        print("hqts: terminated", file=sys.stderr)
        return 143  # 128 + SIGTERM, as a shell reports it
    except KeyboardInterrupt:
        print("hqts: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
