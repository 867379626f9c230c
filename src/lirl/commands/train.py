"""``lirl train``: train SAC, DDPG or PPO on a scenario, or resume a killed run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from lirl.commands.world_options import add_world_options, uses_world_options, world_config
from lirl.world.config import SCENARIO_NAMES


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train", help="train an RL agent (sac, ddpg, ppo); checkpoints and TensorBoard in --out"
    )
    parser.add_argument("--agent", choices=("sac", "ddpg", "ppo"), default="sac")
    parser.add_argument(
        "--scenario",
        default="office",
        help="office, warehouse, outdoor, or any Gymnasium id (e.g. Pendulum-v1)",
    )
    parser.add_argument("--steps", type=int, default=100_000, help="total env steps")
    parser.add_argument("--out", type=Path, help="run directory (default runs/<agent>-<scenario>)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last good checkpoint",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=2, help="parallel environments")
    parser.add_argument("--async-envs", action="store_true", help="one process per env")
    parser.add_argument("--batch-size", type=int, help="SAC/DDPG batch size")
    parser.add_argument("--update-every", type=int, help="env steps between update rounds")
    parser.add_argument("--learning-starts", type=int, help="random-action steps before learning")
    parser.add_argument("--checkpoint-every", type=int, default=5_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--map", type=Path, help="PNG or .npy map file (instead of --scenario)")
    parser.add_argument(
        "--meters-per-pixel", type=float, default=None, help="resolution of the --map file"
    )
    add_world_options(parser)
    parser.add_argument("--no-progress", action="store_true")
    parser.set_defaults(func=run)


def build_config(args: argparse.Namespace) -> Any:
    from dataclasses import replace

    from lirl.agents.config import RunConfig

    env_id = args.scenario
    env_kwargs: dict[str, Any] = {}
    if args.map is not None or args.scenario in SCENARIO_NAMES:
        # The whole effective world goes into the run's config.json and checkpoints.
        env_id = "lirl/Coverage-v0"
        env_kwargs = {"config": world_config(args, args.scenario).to_dict()}
    elif uses_world_options(args) or args.meters_per_pixel is not None:
        raise ValueError(
            f"--preset, --config, --coverage, --set and --meters-per-pixel set lirl's coverage "
            f"worlds, not {args.scenario!r}"
        )
    config = RunConfig(
        agent=args.agent,
        env_id=env_id,
        env_kwargs=env_kwargs,
        total_steps=args.steps,
        n_envs=args.envs,
        vectorization="async" if args.async_envs else "sync",
        seed=args.seed,
        checkpoint_every=args.checkpoint_every,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        torch_threads=args.threads,
        progress=not args.no_progress,
    )
    if args.learning_starts is not None:
        config = replace(config, learning_starts=args.learning_starts)
    if args.update_every is not None:
        config = replace(config, update_every=args.update_every)
    if args.batch_size is not None:
        config = replace(
            config,
            sac=replace(config.sac, batch_size=args.batch_size),
            ddpg=replace(config.ddpg, batch_size=args.batch_size),
        )
    return config


def run(args: argparse.Namespace) -> int:
    from lirl.agents.errors import CheckpointError, DivergenceError
    from lirl.agents.training import train

    config = build_config(args)
    out = args.resume or args.out or Path("runs") / f"{args.agent}-{args.scenario}"
    try:
        result = train(config, out, resume=args.resume is not None)
    except (DivergenceError, CheckpointError) as error:
        print(f"lirl train: {error}", file=sys.stderr)
        return 1
    print(
        f"trained {result.config.agent} to step {result.state.step}; "
        f"checkpoint {result.last_checkpoint}"
    )
    return 0
