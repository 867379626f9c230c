"""``lirl config``: a run's whole configuration as TOML, and the named recipes and presets.

``lirl config show`` prints the config ``lirl train`` would run with the same options,
as TOML that ``lirl train --config`` reads back unchanged; ``lirl config list`` names
the shipped recipes (``--config NAME``) and the world presets (``--preset NAME``).
"""

from __future__ import annotations

import argparse
from typing import Any

from lirl.commands.run_options import add_run_arguments, new_config


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser("config", help="show a run's whole config as TOML; recipes")
    actions = parser.add_subparsers(dest="action", required=True)
    show = actions.add_parser(
        "show", help="print the resolved run config (what `lirl train --config` reads)"
    )
    add_run_arguments(show)
    show.add_argument("--steps", type=int, help="total env steps (default 100000)")
    show.add_argument("--max-seconds", type=float, help="wall-clock limit of a train call")
    show.set_defaults(func=run_show)
    listing = actions.add_parser("list", help="the shipped recipes and world presets")
    listing.set_defaults(func=run_list)


def run_show(args: argparse.Namespace) -> int:
    from lirl.runs.config_file import write_run_config

    print(write_run_config(new_config(args)), end="")
    return 0


def run_list(args: argparse.Namespace) -> int:
    from lirl.runs.config_file import recipe_names, recipe_path
    from lirl.world.overrides import PRESETS

    print("recipes (lirl train --config NAME):")
    for name in recipe_names():
        first = recipe_path(name).read_text(encoding="utf-8").splitlines()[0]
        print(f"  {name:<24} {first.removeprefix('#').strip()}")
    print("presets (--preset NAME):")
    for name, preset in sorted(PRESETS.items()):
        print(f"  {name:<24} {preset.source}")
    return 0
