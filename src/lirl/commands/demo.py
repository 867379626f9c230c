"""``lirl demo``: the main job on a built-in default — the shipped learned agent beside the
best classical planner on the office, with both paths, their coverage over time and a table.

Where no learned agent ships for the world yet, the planner runs alone and the demo
says so; everything it needs is in the package, so it works offline.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

DEMO_MODELS = {
    "office": ("lirl-office", "sac-office"),
    "warehouse": ("lirl-warehouse", "sac-warehouse"),
    "outdoor": ("lirl-outdoor", "sac-outdoor"),
    "mapfile": ("lirl-rooms", "sac-rooms"),
}
"""The shipped models the demo tries for each world, best first."""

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
    parser.add_argument("--scenario", default="office", choices=["office", "warehouse", "outdoor"])
    parser.add_argument("--map", type=Path, help="a map file instead of the scenario")
    parser.add_argument("--meters-per-pixel", type=float, help="scale of --map")
    parser.add_argument(
        "--agent", help="learned agent: pretrained:NAME or a checkpoint (default: the shipped one)"
    )
    parser.add_argument("--planner", help="classical planner (default: the best for the world)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/demo"))
    parser.add_argument("--gif", action="store_true", help="also write each episode as a GIF")
    parser.set_defaults(func=run)


def _world(args: argparse.Namespace) -> Any:
    from lirl.world.config import EnvConfig

    if args.map is None:
        return EnvConfig.for_scenario(args.scenario)
    if args.meters_per_pixel is None:
        raise ValueError("--map needs --meters-per-pixel (the map's scale)")
    return EnvConfig.from_map_file(args.map.resolve(), args.meters_per_pixel)


def shipped_agent(world: Any) -> str | None:
    """``pretrained:NAME`` of the best shipped model for this world, if one ships."""
    from lirl.agents.pretrained import available_models

    shipped = available_models()
    names = DEMO_MODELS.get(world.scenario, ())
    return next((f"pretrained:{n}" for n in names if n in shipped), None)


def run(args: argparse.Namespace) -> int:
    from lirl.evaluation.controllers import best_controller_name
    from lirl.evaluation.harness import run_episode
    from lirl.evaluation.report import plot_episode_curves, write_json

    world = _world(args)
    contenders = {"planner": args.planner or best_controller_name(world)}
    learned = args.agent or shipped_agent(world)
    if learned is not None:
        contenders["learned"] = learned
    args.out.mkdir(parents=True, exist_ok=True)
    episodes = {}
    for role, agent in contenders.items():
        episodes[agent] = run_episode(
            agent,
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
        print(
            f"no learned agent ships for {world.scenario} yet (see `lirl models`): "
            "the planner ran alone"
        )
    else:
        print(_verdict(episodes))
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
