"""The ``rangetrack`` command: a thin layer over the library.

Each subcommand lives in a module ``cmd_<name>.py`` of this package that defines
``register(subparsers)``; it adds its parser and sets ``func`` to a callable taking the parsed
arguments and returning an exit status. Modules are discovered, so adding a command touches no
shared file.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from ..errors import InputError

EXIT_USAGE = 2


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every discovered subcommand."""
    parser = argparse.ArgumentParser(
        prog="rangetrack",
        description="Real-time human pose tracking from depth images (ray-constrained articulated ICP).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("cmd_"):
            importlib.import_module(f"{__name__}.{info.name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (2 for bad input, one line on stderr)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        status = args.func(args)
    except InputError as exc:
        print(f"rangetrack: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("rangetrack: interrupted", file=sys.stderr)
        return 130
    return int(status or 0)


def run() -> None:  # pragma: no cover - console entry
    sys.exit(main())
