"""``lirl train``: train SAC, DDPG or PPO on a scenario, or resume a killed run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

SCENARIO_IDS = {
    "office": "lirl/Office-v0",
    "warehouse": "lirl/Warehouse-v0",
    "outdoor": "lirl/Outdoor-v0",
}


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train", help="train an RL agent (sac, ddpg, ppo); checkpoints and TensorBoard in --out"
    )
    add_run_arguments(parser)
    parser.add_argument("--steps", type=int, default=100_000, help="total env steps")
    parser.add_argument("--out", type=Path, help="run directory (default runs/<agent>-<scenario>)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last good checkpoint",
    )
    parser.add_argument("--checkpoint-every", type=int, default=5_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=1)
    parser.add_argument("--no-progress", action="store_true")
    parser.set_defaults(func=run)


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The settings of a run that ``lirl train`` and ``lirl bench train`` share."""
    from lirl.agents.config import AGENT_NAMES

    parser.add_argument("--agent", choices=AGENT_NAMES, default="sac")
    parser.add_argument(
        "--scenario",
        default="office",
        help="office, warehouse, outdoor, or any Gymnasium id (e.g. Pendulum-v1)",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=2, help="lock-stepped environments")
    parser.add_argument("--async-envs", action="store_true", help="one process per env")
    parser.add_argument("--batch-size", type=int, help="SAC/DDPG batch size")
    parser.add_argument("--update-every", type=int, help="env steps between update rounds")
    parser.add_argument("--gradient-steps", type=int, help="updates per round")
    parser.add_argument("--learning-starts", type=int, help="random-action steps before learning")
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        default="auto",
        help="where networks and updates run (auto: CUDA when present)",
    )
    parser.add_argument(
        "--mirror", action="store_true", help="mirror half of each batch left–right (symmetry)"
    )
    parser.add_argument(
        "--compile", action="store_true", help="torch.compile the update (slow first update)"
    )
    parser.add_argument("--conv-channels", type=int, help="encoder channels (default 24)")
    parser.add_argument("--feature-dim", type=int, help="encoder features (default 256)")
    parser.add_argument("--map", type=Path, help="map PNG (uses lirl/MapFile-v0)")
    parser.add_argument("--meters-per-pixel", type=float, default=0.1)


def build_config(args: argparse.Namespace, **settings: Any) -> Any:
    """The :class:`RunConfig` of the shared run arguments, with ``settings`` on top."""
    from dataclasses import replace

    from lirl.agents.config import RunConfig

    env_id = SCENARIO_IDS.get(args.scenario, args.scenario)
    env_kwargs: dict[str, Any] = {}
    if args.map is not None:
        env_id = "lirl/MapFile-v0"
        env_kwargs = {"map_path": str(args.map), "meters_per_pixel": args.meters_per_pixel}
    optional = {
        "learning_starts": args.learning_starts,
        "update_every": args.update_every,
        "gradient_steps": args.gradient_steps,
    }
    config = RunConfig(
        agent=args.agent,
        env_id=env_id,
        env_kwargs=env_kwargs,
        n_envs=args.envs,
        vectorization="async" if args.async_envs else "sync",
        seed=args.seed,
        torch_threads=args.threads,
        device=args.device,
        mirror=args.mirror,
        compile=args.compile,
        **{k: v for k, v in optional.items() if v is not None},
        **settings,
    )
    if args.batch_size is not None:
        config = replace(
            config,
            sac=replace(config.sac, batch_size=args.batch_size),
            ddpg=replace(config.ddpg, batch_size=args.batch_size),
        )
    encoder = {"conv_channels": args.conv_channels, "feature_dim": args.feature_dim}
    encoder = {k: v for k, v in encoder.items() if v is not None}
    if encoder:
        config = replace(config, encoder=replace(config.encoder, **encoder))
    return config


def run(args: argparse.Namespace) -> int:
    from lirl.agents.errors import CheckpointError, DivergenceError
    from lirl.agents.training import train

    config = build_config(
        args,
        total_steps=args.steps,
        checkpoint_every=args.checkpoint_every,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        progress=not args.no_progress,
    )
    out = args.resume or args.out or Path("runs") / f"{args.agent}-{args.scenario}"
    try:
        result = train(config, out, resume=args.resume is not None)
    except (DivergenceError, CheckpointError) as error:
        print(f"lirl train: {error}", file=sys.stderr)
        return 1
    print(
        f"trained {result.config.agent} to step {result.state.step} on {result.device}; "
        f"checkpoint {result.last_checkpoint}"
    )
    return 0
