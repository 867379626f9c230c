"""The ``lirl`` command line: one sub-command per module in :mod:`lirl.commands`.

Each command module exposes ``add_parser(subparsers)`` which registers its
arguments and sets ``func`` on the parser; adding a command is one line in
``COMMAND_MODULES``.

A user error (a bad flag, file, checkpoint or setting) ends with exit code 2
and one line on stderr, never a traceback; warnings are one line too.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from typing import Any, NoReturn

COMMAND_MODULES = (
    "lirl.commands.demo",
    "lirl.commands.bench",
    "lirl.commands.train",
    "lirl.commands.config",
    "lirl.commands.experiment",
    "lirl.commands.eval",
    "lirl.commands.render",
    "lirl.commands.plot",
    "lirl.commands.models",
)


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on one line (no usage block): ``lirl train: error: ...``."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _show_warning(message: Any, *args: Any, **kwargs: Any) -> None:
    print(f"lirl: warning: {_one_line(str(message))}", file=sys.stderr)


def _one_line(text: str) -> str:
    return " ".join(line.strip() for line in text.strip().splitlines())


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="lirl", description="Coverage path planning in unknown environments.")
    subparsers = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).add_parser(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    with warnings.catch_warnings():  # restores the caller's warning display afterwards
        warnings.showwarning = _show_warning
        try:
            code = int(args.func(args) or 0)
            sys.stdout.flush()  # a pipe closed by its reader shows here, not at exit
            return code
        except (ValueError, FileNotFoundError) as error:
            print(f"lirl {args.command}: error: {_one_line(str(error))}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # `lirl … | head` closed the pipe: stop quietly, as cat does
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error
            return 141


if __name__ == "__main__":
    sys.exit(main())
