"""``lirl render``: one episode of a learned agent as a path picture (.png) or a video
(.gif, or .mp4 through imageio-ffmpeg), in the world the agent was trained in."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from lirl.commands.agent_options import LEARNED_AGENT_HELP

PICTURE = ".png"
VIDEOS = (".gif", ".mp4")


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "render",
        help="draw an episode of a learned agent: path picture (.png) or video (.gif, .mp4)",
    )
    parser.add_argument("--agent", required=True, help=LEARNED_AGENT_HELP)
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("runs/render/episode.png"),
        help=".png: the path picture; .gif or .mp4: the episode",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=None, help="stop the episode early")
    parser.add_argument("--every", type=int, default=10, help="video: keep one frame in N")
    parser.add_argument("--quiet", action="store_true", help="no progress while it runs")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """One deterministic episode through the evaluation harness, drawn as PNG, GIF or MP4."""
    import torch

    from lirl.evaluation.harness import run_episode
    from lirl.runs.agent_lookup import learned_run_config, make_controller
    from lirl.runs.factory import make_env
    from lirl.world.env import CoverageEnv

    if args.every < 1:
        raise ValueError(f"--every must be positive, got {args.every}")
    if args.seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {args.seed}")
    suffix = args.out.suffix.lower()
    if suffix not in (PICTURE, *VIDEOS):
        raise ValueError(f"--out must end in {', '.join((PICTURE, *VIDEOS))}, got {args.out}")
    torch.set_num_threads(1)  # batch-1 inference: more threads only fight the env for cores
    config = learned_run_config(args.agent)
    env = make_env(config)
    world = env.unwrapped
    env.close()
    if not isinstance(world, CoverageEnv):
        raise ValueError(f"{args.agent}: lirl render draws coverage worlds, not {world}")
    controller = make_controller(args.agent, args.seed)
    video = suffix in VIDEOS
    result = run_episode(
        controller,
        world.config,
        args.seed,
        max_steps=args.max_steps,
        path_png=None if video else args.out,
        video=args.out if video else None,
        frame_every=args.every,
        label=args.agent,
        progress=not args.quiet,
    )
    print(f"{args.out}: {result['steps']} steps, coverage {result['coverage']:.1f}%")
    return 0
