"""``lirl render``: one episode of a trained checkpoint as a path picture (.png) or a GIF."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "render", help="draw an episode of a checkpoint: path picture (.png) or animation (.gif)"
    )
    parser.add_argument("--agent", type=Path, required=True, help="checkpoint or run directory")
    parser.add_argument("--out", type=Path, default=Path("runs/render/episode.png"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=None, help="stop the episode early")
    parser.add_argument("--every", type=int, default=10, help="GIF: keep one frame in N")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """One deterministic episode through the evaluation harness, drawn as PNG or GIF."""
    import gymnasium as gym
    import torch

    from lirl.evaluation.harness import run_episode
    from lirl.runs.factory import make_env
    from lirl.runs.policy_controller import PolicyController, load_agent
    from lirl.world.env import CoverageEnv

    if args.every < 1:
        raise ValueError(f"--every must be positive, got {args.every}")
    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    torch.set_num_threads(1)  # batch-1 inference: more threads only fight the env for cores
    agent, config = load_agent(args.agent)
    env = make_env(config)
    world = env.unwrapped
    env.close()
    assert isinstance(env.action_space, gym.spaces.Box)
    controller = PolicyController(agent, env.action_space)
    if not isinstance(world, CoverageEnv):
        raise ValueError(f"{args.agent}: lirl render draws coverage worlds, not {world}")
    gif = args.out.suffix.lower() == ".gif"
    result = run_episode(
        controller,
        world.config,
        args.seed,
        max_steps=args.max_steps,
        path_png=None if gif else args.out,
        video=args.out if gif else None,
        frame_every=args.every,
    )
    print(f"{args.out}: {result['steps']} steps, coverage {result['coverage']:.1f}%")
    return 0
