"""The ``lirl`` command line: one sub-command per module in :mod:`lirl.commands`.

Each command module exposes ``add_parser(subparsers)`` which registers its
arguments and sets ``func`` on the parser; adding a command is one line in
``COMMAND_MODULES``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = (
    "lirl.commands.demo",
    "lirl.commands.bench",
    "lirl.commands.train",
    "lirl.commands.eval",
    "lirl.commands.render",
    "lirl.commands.plot",
    "lirl.commands.models",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="lirl", description="Coverage path planning in unknown environments."
    )
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as error:
        print(f"lirl {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
