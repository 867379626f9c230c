"""``lirl demo``: the main job on a built-in default — the shipped learned agent beside the
best classical planner on the office, with both paths, their coverage over time and a table.

``--scenario room`` draws a furnished room from ``--seed`` (as the curriculum does) for
the room agent. On a map file or room, a learned agent drives with the robot and sensor
it was trained with, so its observations mean what they meant in training. On a
scenario, the shipped agents (the rooms agent, or it fine-tuned there) see the world
through the ``rl-cpp-large`` sensor, and both contenders run with the scenario's robot
and that sensor. Where no
learned agent ships for the world yet, the planner runs alone and the demo says so;
everything it needs is in the package, so it works offline.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from lirl.commands.agent_options import LEARNED_AGENT_HELP
from lirl.world.overrides import PRESETS

_T = TypeVar("_T")

ROOMS_AGENTS = ("sac-rooms-2272k", "sac-rooms")
DEMO_MODELS: dict[str, tuple[str, ...]] = {
    "office": ("lirl-office", "sac-office", *ROOMS_AGENTS),
    "warehouse": ("lirl-warehouse", "sac-warehouse", *ROOMS_AGENTS),
    "outdoor": ("lirl-outdoor", "sac-outdoor"),
    "mapfile": ("lirl-rooms", "sac-rooms"),
    "room": ("lirl-rooms", "sac-rooms"),
}
"""The shipped models the demo tries for each world, best first: the scenario agents are
the rooms agent fine-tuned there, then the rooms agents themselves, the one that drives
the office robot best first (sac-rooms-2272k: 81.5 % of the office against sac-rooms'
65.9 %; outdoor is left out of their reach: they explored 7 % there, docs/training.md).
The sensor preset each drives a scenario with is on its model card (``presets``), the
one place that says so; on a map file or room it drives with its own robot and sensor."""
SCENARIOS = ("office", "warehouse", "outdoor")

TABLE = (
    ("coverage", "coverage %"),  # the harness reports coverage in per cent
    ("t95_min", "t95 (min)"),
    ("path_efficiency", "path efficiency"),
    ("collisions_per_min", "collisions/min"),
)


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="the shipped learned agent beside the best planner on the office: paths, "
        "coverage over time, a table",
    )
    parser.add_argument(
        "--scenario",
        default="office",
        choices=["office", "warehouse", "outdoor", "room"],
        help="a built-in world; room: a furnished room drawn from --seed",
    )
    parser.add_argument("--map", type=Path, help="a map file instead of the scenario")
    parser.add_argument("--meters-per-pixel", type=float, help="scale of --map")
    parser.add_argument(
        "--agent", help=f"learned agent: {LEARNED_AGENT_HELP} (default: the shipped one)"
    )
    parser.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help="sensor preset of a --scenario world, e.g. rl-cpp-large for a rooms agent "
        "(default: the one the shipped agent needs)",
    )
    parser.add_argument("--planner", help="classical planner (default: the best for the world)")
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="the learned agent samples its actions as in training (seeded) instead of "
        "taking its policy's mean, which can settle into a cycle on one spot",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--gif", action="store_true", help="also write each episode as a GIF")
    parser.add_argument("--quiet", action="store_true", help="no progress while the episodes run")
    parser.set_defaults(func=run)


def _world(args: argparse.Namespace, learned: str | None, preset: str | None) -> Any:
    """The demo's world: a scenario (with ``preset``), or a map file / drawn room driven
    with the learned agent's robot and sensor (the small indoor robot where it trained on
    no map file)."""
    from lirl.world.config import EnvConfig
    from lirl.world.curriculum import RL_CPP_METERS_PER_PIXEL
    from lirl.world.overrides import build_env_config

    if args.map is None and args.scenario != "room":
        return build_env_config(scenario=args.scenario, preset=preset)
    _check_map_flags(args)
    trained = _trained_map_world(learned)
    if args.map is not None:
        assert args.meters_per_pixel is not None
        path = args.map.resolve()
        base = trained or EnvConfig.from_map_file(path, args.meters_per_pixel)
        return _on_map(base, path, args.meters_per_pixel)
    base = trained or EnvConfig.from_map_file(Path("room.png"), RL_CPP_METERS_PER_PIXEL)
    return _on_map(base, _draw_room(base, args.seed, args.out), base.cell_size)


def _check_map_flags(args: argparse.Namespace) -> None:
    """The flags of a map or room demo: a scale for --map, and no --preset."""
    if args.map is None and args.scenario != "room":
        return
    if args.preset is not None:
        raise ValueError(
            "--preset sets the sensor of a --scenario world; on a map or room the learned "
            "agent drives with the robot and sensor it was trained with"
        )
    if args.map is not None and args.meters_per_pixel is None:
        raise ValueError("--map needs --meters-per-pixel (the map's scale)")


def _trained_map_world(learned: str | None) -> Any:
    """The map-file world a learned agent was trained with, or None (none, or a scenario)."""
    from lirl.runs.agent_lookup import learned_run_config
    from lirl.world.config import EnvConfig

    if learned is None:
        return None
    config = learned_run_config(learned)
    world = config.env_kwargs.get("config")
    if not isinstance(world, dict) or world.get("scenario") != "mapfile":
        return None
    return EnvConfig.from_dict(world)


def _on_map(base: Any, path: Path, meters_per_pixel: float) -> Any:
    """``base``'s robot, sensor and episode on the map file at ``path``, random start."""
    return dataclasses.replace(
        base,
        map_seed=None,
        map_path=str(path),
        meters_per_pixel=meters_per_pixel,
        start_pose=None,
        changes=(),
    )


def _draw_room(world: Any, seed: int, out: Path) -> Path:
    """A furnished room for ``world``'s robot, drawn from ``seed``, saved as a PNG map."""
    import numpy as np
    from PIL import Image

    from lirl.world.rooms import FURNISHED_ROOMS, generate_room

    rng = np.random.default_rng(seed)  # drawn like the default curriculum's furnished rooms
    room = generate_room(rng, world.cell_size, world.robot.radius, FURNISHED_ROOMS)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "room.png"
    Image.fromarray(np.where(room.obstacles, 0, 255).astype(np.uint8)).save(path)
    return path


def shipped_agent(world: str) -> tuple[str | None, str | None]:
    """``pretrained:NAME`` of the best shipped model for ``world`` (a DEMO_MODELS key) and
    the sensor preset its card names for a scenario (None on a map file or room, where it
    drives with its own); ``(None, None)`` where none ships."""
    from lirl.runs.pretrained import available_models

    shipped = available_models()
    name = next((n for n in DEMO_MODELS.get(world, ()) if n in shipped), None)
    if name is None:
        return None, None
    presets = shipped[name].get("presets", {})
    preset = presets.get(world) if world in SCENARIOS and isinstance(presets, dict) else None
    return f"pretrained:{name}", preset


def _checked_flags(args: argparse.Namespace) -> None:
    """Refuse a bad --seed, --planner or --agent by its flag, before anything runs."""
    from lirl.planners.registry import PLANNERS

    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    if args.planner is not None and args.planner not in PLANNERS:
        raise ValueError(
            f"--planner {args.planner!r} is not a classical planner: choose one of "
            f"{sorted(PLANNERS)} (a learned agent goes in --agent)"
        )
    if args.agent is not None and args.agent in PLANNERS:
        raise ValueError(
            f"--agent {args.agent!r} is a planner: --agent takes a learned agent "
            "(pretrained:NAME, a checkpoint or a run directory); a planner goes in --planner"
        )
    _check_map_flags(args)


def _named(flag: str | None, agent: str, build: Callable[[], _T]) -> _T:
    """``build()``, its error prefixed with the flag the user typed the agent in."""
    try:
        return build()
    except ValueError as error:
        if flag is None:
            raise
        raise ValueError(f"{flag} {agent}: {error}") from error


def run(args: argparse.Namespace) -> int:
    from lirl.evaluation.harness import run_episode
    from lirl.evaluation.report import plot_episode_curves, write_json
    from lirl.planners.registry import best_planner_name
    from lirl.runs.agent_lookup import make_controller
    from lirl.runs.policy_controller import as_observed_by
    from lirl.world.env import CoverageEnv

    # Every check before any work: no episode runs and no file is written until the
    # flags, the agent and the world they name are known to fit together.
    _checked_flags(args)
    where = "mapfile" if args.map is not None else args.scenario
    learned, shipped_preset = (args.agent, None) if args.agent else shipped_agent(where)
    flag = "--agent" if args.agent else None
    preset = args.preset or shipped_preset
    controllers = {}
    if learned is not None:
        controllers["learned"] = _named(
            flag, learned, lambda: make_controller(learned, args.seed, args.stochastic)
        )
    world = _named(flag, str(learned), lambda: _world(args, learned, preset))
    world = as_observed_by(world, getattr(controllers.get("learned"), "stall_clock", None))
    probe = CoverageEnv(world)  # a map that does not load, or an agent that cannot see it
    try:
        probe.reset(seed=args.seed)
        if "learned" in controllers:
            controllers["learned"].reset(probe)
    finally:
        probe.close()
    contenders = {"planner": args.planner or best_planner_name(world)}
    if learned is not None:
        contenders["learned"] = learned
    controllers["planner"] = make_controller(contenders["planner"], args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    episodes = {}
    for role, agent in contenders.items():
        episodes[agent] = run_episode(
            controllers[role],
            world,
            seed=args.seed,
            path_png=args.out / f"{role}_path.png",
            video=args.out / f"{role}_episode.gif" if args.gif else None,
            label=agent,
            progress=not args.quiet,
        )
    plot_episode_curves(episodes, f"seed {args.seed}", args.out / "coverage.png")
    write_json(
        {"world": world.to_dict(), "seed": args.seed, "episodes": episodes},
        args.out / "metrics.json",
    )
    print(_table(episodes))
    if learned is None:
        print(f"no learned agent ships for {where} yet (see `lirl models`): the planner ran alone")
    else:
        print(_verdict(episodes))
    if args.map is None and args.scenario != "room" and preset:
        print(f"both ran with the {preset} sensor preset (lirl eval --preset)")
    print(f"paths, coverage.png and metrics.json in {args.out}")
    return 0


def _table(episodes: dict[str, dict[str, Any]]) -> str:
    width = max(len(a) for a in episodes) + 2
    lines = [f"{'agent':<{width}}" + "".join(f"{label:>18}" for _, label in TABLE)]
    for agent, e in episodes.items():
        cells = "".join(f"{_cell(e[key]):>18}" for key, _ in TABLE)
        lines.append(f"{agent:<{width}}{cells}")
    return "\n".join(lines)


def _cell(value: float | None) -> str:
    """A table value; a time never reached (NaN) reads as such, not as ``nan``."""
    if value is None or not math.isfinite(value):
        return "not reached"
    return f"{value:.2f}"


def _verdict(episodes: dict[str, dict[str, Any]]) -> str:
    """Which agent reached 95 % first (or covered more, where neither did)."""
    reached = {a: e["t95_min"] for a, e in episodes.items() if math.isfinite(e["t95_min"])}
    if reached:
        fastest = min(reached, key=reached.__getitem__)
        others = ", ".join(
            f"{a} {'did not reach 95 %' if a not in reached else f'{reached[a]:.1f} min'}"
            for a in episodes
            if a != fastest
        )
        return f"faster to 95 %: {fastest} ({reached[fastest]:.1f} min; {others})"
    best = max(episodes, key=lambda a: episodes[a]["coverage"])
    return f"neither reached 95 %; {best} covered most ({episodes[best]['coverage']:.1f} %)"
