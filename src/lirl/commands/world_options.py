"""The world options of ``lirl eval``: preset, world file, coverage, --set.

The parsing and validation live in :mod:`lirl.world.overrides`; this module only
declares the arguments and hands them over.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from lirl.world.overrides import PRESETS, settable_keys


def add_world_options(parser: argparse.ArgumentParser) -> None:
    presets = "; ".join(f"{name}: {preset.source}" for name, preset in PRESETS.items())
    parser.add_argument(
        "--preset", choices=sorted(PRESETS), help=f"a named robot or sensor ({presets})"
    )
    parser.add_argument(
        "--world-file",
        type=Path,
        metavar="FILE",
        help="TOML file of world overrides, e.g. [robot] radius = 0.2 (TOML only: PyYAML is "
        "not installed, so YAML is not read)",
    )
    parser.add_argument(
        "--coverage",
        choices=("mowing", "exploration"),
        help="what counts as covered: the tool's footprint or what the sensor sees",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        dest="settings",
        metavar="KEY=VALUE",
        help="override one world field, repeatable (applied last); 'none' for an optional "
        "value (episode.max_time=none scales the cap with the map). Keys: "
        + ", ".join(settable_keys()),
    )


def world_from_flags(args: argparse.Namespace, scenario: str | None) -> Any:
    """The effective :class:`~lirl.world.config.EnvConfig` of the parsed options."""
    from lirl.world.env import effective_config
    from lirl.world.overrides import build_env_config

    config = build_env_config(
        scenario=scenario,
        map_path=args.map,
        meters_per_pixel=args.meters_per_pixel,
        preset=args.preset,
        config_file=args.world_file,
        coverage=args.coverage,
        settings=args.settings,
    )
    return effective_config(config)
