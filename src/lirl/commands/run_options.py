"""The run options ``lirl train``, ``lirl config show`` and ``lirl bench train`` share.

A run is a :class:`~lirl.runs.config.RunConfig`: a ``--config`` file (or a shipped
recipe) on top of the defaults, then the few flags nearly every run sets, then each
``--set PATH=VALUE`` in order. Everything else is a config key (``lirl config show``
prints them all). The parsing lives in :mod:`lirl.runs.config_file`.

Imports of lirl sit inside the functions so that ``lirl --help`` does not load torch.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

# Flag → the config path it sets.
FLAG_PATHS: dict[str, str] = {
    "--agent": "agent",
    "--seed": "seed",
    "--envs": "n_envs",
    "--threads": "torch_threads",
    "--device": "device",
    "--steps": "total_steps",
    "--max-seconds": "max_seconds",
}
WORLD_FLAGS = "--scenario/--map/--meters-per-pixel/--preset"


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The options that say which run: its file, its world, its agent and its settings.

    Every one defaults to None (or empty), so the command knows what was typed."""
    from lirl.runs.config import AGENT_NAMES

    parser.add_argument(
        "--config",
        metavar="FILE|NAME",
        help="a run-config TOML file (what `lirl config show` prints) or a shipped recipe "
        "(`lirl config list`)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        dest="settings",
        metavar="PATH=VALUE",
        help="set any config key, repeatable, applied last: sac.gamma=0.98, lirl.maer=false, "
        "world.robot.radius=0.15, curriculum=default ('none' unsets an optional value)",
    )
    parser.add_argument("--agent", choices=AGENT_NAMES, help="default sac")
    parser.add_argument(
        "--scenario",
        help="office (default), warehouse, outdoor, or any Gymnasium id (e.g. Pendulum-v1)",
    )
    parser.add_argument("--map", type=Path, help="PNG or .npy map file (instead of --scenario)")
    parser.add_argument("--meters-per-pixel", type=float, help="resolution of the --map file")
    parser.add_argument("--preset", help="a named robot or sensor (`lirl config list` names them)")
    parser.add_argument("--seed", type=int, help="default 0")
    parser.add_argument("--envs", type=int, help="lock-stepped environments (default 2)")
    parser.add_argument("--threads", type=int, help="torch threads (default 1)")
    parser.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        help="where networks and updates run (default auto: CUDA when present)",
    )


def new_config(args: argparse.Namespace) -> Any:
    """The config of a new run: defaults, the --config file, the flags, then --set."""
    from lirl.runs.config_file import new_run_config, read_run_config

    config = new_run_config()
    if args.config is not None:
        config = read_run_config(args.config, config)
    return typed_settings(args, config, new_run=True)


def typed_settings(args: argparse.Namespace, config: Any, new_run: bool) -> Any:
    """``config`` with every typed flag and ``--set`` applied (in that order)."""
    from lirl.runs.config import with_changes
    from lirl.runs.config_file import agent_settings, apply_settings

    if getattr(args, "agent", None) is not None:
        config = with_changes(config, agent_settings(args.agent))
    config = _world(args, config)
    changes = {
        path: getattr(args, flag.removeprefix("--").replace("-", "_"), None)
        for flag, path in FLAG_PATHS.items()
        if flag != "--agent"
    }
    changes = {path: value for path, value in changes.items() if value is not None}
    if getattr(args, "no_progress", False):
        changes["progress"] = False
    config = with_changes(config, changes)
    config = apply_settings(config, args.settings)
    if new_run and config.init_from is not None:
        from lirl.runs.initial_weights import with_source_settings  # loads torch

        config = with_source_settings(config)
    return config


def _world(args: argparse.Namespace, config: Any) -> Any:
    """The world of --scenario / --map (replacing the file's) and --preset (on top of it)."""
    from lirl.runs.config import COVERAGE_ENV, with_changes
    from lirl.runs.config_file import run_world_config
    from lirl.world.config import SCENARIO_NAMES
    from lirl.world.env import effective_config
    from lirl.world.overrides import apply_preset, build_env_config

    if args.map is not None or args.scenario in SCENARIO_NAMES:
        world = build_env_config(
            scenario=args.scenario, map_path=args.map, meters_per_pixel=args.meters_per_pixel
        )
        config = with_changes(
            config,
            {"env_id": COVERAGE_ENV, "env_kwargs": {"config": effective_config(world).to_dict()}},
        )
    elif args.scenario is not None:
        if args.meters_per_pixel is not None or args.preset is not None:
            raise ValueError(
                f"--meters-per-pixel and --preset set lirl's coverage worlds, not {args.scenario!r}"
            )
        config = with_changes(config, {"env_id": args.scenario, "env_kwargs": {}})
    elif args.meters_per_pixel is not None:
        raise ValueError("--meters-per-pixel is the resolution of a --map file")
    if args.preset is not None:
        world = effective_config(apply_preset(run_world_config(config), args.preset))
        config = with_changes(config, {"env_kwargs": {"config": world.to_dict()}})
    return config


def flag_of(path: str) -> str:
    """How a user sets a config path on the command line, for messages."""
    for flag, known in FLAG_PATHS.items():
        if path == known:
            return flag
    if path in ("env_id", "env_kwargs"):
        return WORLD_FLAGS
    if path == "progress":
        return "--no-progress"
    return f"--set {path}"
