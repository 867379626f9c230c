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
from pathlib import Path
from typing import Any

from lirl.world.overrides import PRESETS

LARGE = "rl-cpp-large"
ROOMS_ON_A_SCENARIO = (("sac-rooms-2272k", LARGE), ("sac-rooms", LARGE))
DEMO_MODELS: dict[str, tuple[tuple[str, str | None], ...]] = {
    "office": (("lirl-office", None), ("sac-office", LARGE), *ROOMS_ON_A_SCENARIO),
    "warehouse": (("lirl-warehouse", None), ("sac-warehouse", LARGE), *ROOMS_ON_A_SCENARIO),
    "outdoor": (("lirl-outdoor", None), ("sac-outdoor", None)),
    "mapfile": (("lirl-rooms", None), ("sac-rooms", None)),
    "room": (("lirl-rooms", None), ("sac-rooms", None)),
}
"""The shipped models the demo tries for each world, best first, each with the sensor
preset it drives that world with: the scenario agents are the rooms agent fine-tuned
with that sensor, then the rooms agents themselves, the one that drives the office robot
best first (sac-rooms-2272k: 81.5 % of the office against sac-rooms' 65.9 %; outdoor is
left out of their reach: they explored 7 % there, docs/training.md)."""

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
        "--agent", help="learned agent: pretrained:NAME or a checkpoint (default: the shipped one)"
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
    if args.preset is not None:
        raise ValueError(
            "--preset sets the sensor of a --scenario world; on a map or room the learned "
            "agent drives with the robot and sensor it was trained with"
        )
    trained = _trained_map_world(learned)
    if args.map is not None:
        if args.meters_per_pixel is None:
            raise ValueError("--map needs --meters-per-pixel (the map's scale)")
        path = args.map.resolve()
        base = trained or EnvConfig.from_map_file(path, args.meters_per_pixel)
        return _on_map(base, path, args.meters_per_pixel)
    base = trained or EnvConfig.from_map_file(Path("room.png"), RL_CPP_METERS_PER_PIXEL)
    return _on_map(base, _draw_room(base, args.seed, args.out), base.cell_size)


def _trained_map_world(learned: str | None) -> Any:
    """The map-file world a learned agent was trained with, or None (none, or a scenario)."""
    from lirl.runs.policy_controller import saved_run_config
    from lirl.runs.pretrained import PREFIX, pretrained_run_config
    from lirl.world.config import EnvConfig

    if learned is None:
        return None
    if learned.startswith(PREFIX):
        config = pretrained_run_config(learned.removeprefix(PREFIX))
    else:
        config = saved_run_config(learned)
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
    the sensor preset it drives that world with; ``(None, None)`` where none ships."""
    from lirl.runs.pretrained import available_models

    shipped = available_models()
    candidates = DEMO_MODELS.get(world, ())
    return next(
        ((f"pretrained:{name}", preset) for name, preset in candidates if name in shipped),
        (None, None),
    )


def run(args: argparse.Namespace) -> int:
    from lirl.evaluation.harness import run_episode
    from lirl.evaluation.report import plot_episode_curves, write_json
    from lirl.planners.registry import best_planner_name
    from lirl.runs.agent_lookup import make_controller

    where = "mapfile" if args.map is not None else args.scenario
    learned, shipped_preset = (args.agent, None) if args.agent else shipped_agent(where)
    preset = args.preset or shipped_preset
    world = _world(args, learned, preset)
    contenders = {"planner": args.planner or best_planner_name(world)}
    if learned is not None:
        contenders["learned"] = learned
    args.out.mkdir(parents=True, exist_ok=True)
    episodes = {}
    for role, agent in contenders.items():
        controller = make_controller(agent, args.seed, args.stochastic and role == "learned")
        episodes[agent] = run_episode(
            controller,
            world,
            seed=args.seed,
            path_png=args.out / f"{role}_path.png",
            video=args.out / f"{role}_episode.gif" if args.gif else None,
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
        cells = "".join(f"{e[key]:>18.2f}" for key, _ in TABLE)
        lines.append(f"{agent:<{width}}{cells}")
    return "\n".join(lines)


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
