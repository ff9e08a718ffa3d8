"""The command line: ``pncag COMMAND ...``, one module per command.

Each command module holds ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args)``. Bad input (values,
files, fields: every :class:`~pncag.core.errors.InputError`) is reported on standard error as
``pncag: error: ...`` with exit code 2 and no traceback; so is a missing or unreadable file and an
interrupted run. Any other exception is a bug and keeps its traceback (exit code 1). Output files are
written atomically, so files from earlier runs are never left half-written.
"""

from __future__ import annotations

import argparse
import os
import re
import sys

from .. import __version__
from ..core.errors import InputError
from . import (batch, bench, bluesky, bluesky_bench, campaign, common, compare, encounters, methods, optimal_n,
               options, reproduce, simulate, traffic, traffic_bench)

__all__ = ["COMMANDS", "build_parser", "console", "main", "reference_markdown"]

_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan)$", re.IGNORECASE)

#: The commands, in the order of ``pncag --help``.
COMMANDS = (reproduce, simulate, optimal_n, methods, batch, bench, compare, encounters, campaign, traffic, traffic_bench,
            bluesky, bluesky_bench)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser, one sub-parser per command module."""
    parser = argparse.ArgumentParser(
        prog="pncag", description="Proportional-navigation collision avoidance guidance (Han & Bang, 2004)."
    )
    parser.add_argument("--version", action="version", version=f"pncag {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS:
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        # argparse takes "-1e-9" for an option (it knows "-1" and "-.5" only), so "--safety-radius -1e-9"
        # would fail with "expected one argument" instead of the option's own message
        if hasattr(p, "_negative_number_matcher"):
            p._negative_number_matcher = _NEGATIVE_NUMBER
        module.add_arguments(p)
    return parser


def main(argv: list[str]) -> int:
    """Run ``pncag`` with the arguments ``argv`` (without the program name); returns the exit code."""
    try:
        return _main(list(argv))
    except KeyboardInterrupt:
        print("pncag: error: interrupted; files written before the interruption are complete and intact", file=sys.stderr)
        return 2


def _main(argv: list[str]) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse has printed the usage and the error (code 2), or the help (code 0)
        return int(exc.code or 0)
    args.argv = argv
    # the command line writes figures to files: a non-interactive backend, chosen without importing
    # matplotlib for commands that draw nothing (a library user keeps their own backend)
    if "matplotlib" in sys.modules:
        sys.modules["matplotlib"].use("Agg")
    else:
        os.environ["MPLBACKEND"] = "Agg"
    run = {m.NAME: m.run for m in COMMANDS}[args.command]
    try:
        common.check_common(args)
        options.check_guidance_options(args)
        run(args)
    except InputError as exc:
        print(f"pncag: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        print(f"pncag: error:{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:  # the methods a --method-file added belong to this run only
        registry = sys.modules.get("pncag.policies.registry")
        if registry is not None:
            registry.forget_added()
    return 0


def console() -> None:
    """The ``pncag`` console script (also :func:`pncag.__main__.console`)."""
    sys.exit(main(sys.argv[1:]))


def reference_markdown() -> str:
    """The CLI reference (``docs/cli-reference.md``), generated from the parsers at a fixed width of 100."""
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "100"
    try:
        parser = build_parser()
        subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        parts = ["# Command-line reference", "",
                 "Generated from the parsers (`pncag.cli.reference_markdown`); the test suite checks that this page",
                 "is up to date. `make cli-reference` writes it again.", "",
                 "```text", parser.format_help().rstrip(), "```", ""]
        for module in COMMANDS:
            parts += [f"## pncag {module.NAME}", "", "```text", subs.choices[module.NAME].format_help().rstrip(), "```", ""]
        return "\n".join(parts)
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
