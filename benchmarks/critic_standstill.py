"""What a SAC agent's critic thinks of standing still (issue 20 §3).

An office fine-tune that learns to stop does so because its critic values a standstill
above moving. This drives an agent's policy (the mean action, or sampled with
``--stochastic``) and, every ``--every`` steps, reads its critic (the minimum over the
ensemble, as the actor's loss reads it) at three actions of the state reached:

* standing still, v = ω = 0;
* the policy's mean action μ(s);
* full speed straight ahead, v = 1, ω = 0.

It prints each one's mean over the visited states, the share of states where standing still
is worth at least μ(s), the drive's coverage and its collisions per minute; ``--json`` writes
the same as one object.

    python benchmarks/critic_standstill.py --agent runs/office-collision/penalty-s0/run \\
        --scenario office --preset rl-cpp-large --episodes 2 --max-steps 2000
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lirl.commands.world_options import add_world_options, world_from_flags
from lirl.learners.observation_encoder import to_tensor
from lirl.learners.sac import SAC
from lirl.learners.vector_env import scale_action
from lirl.runs.agent_lookup import checkpoint_path
from lirl.runs.policy_controller import (
    as_observed_by,
    batch_of_one,
    load_agent_checkpoint,
    observed_stall_clock,
)
from lirl.runs.pretrained import PREFIX
from lirl.world.env import CoverageEnv

PROBES = {"standstill": (0.0, 0.0), "ahead": (1.0, 0.0)}  # besides μ(s)


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--agent", required=True, help="a run, checkpoint or pretrained:NAME")
    parser.add_argument("--scenario", default="office")
    parser.add_argument("--map", type=Path)
    parser.add_argument("--meters-per-pixel", type=float)
    add_world_options(parser)
    parser.add_argument("--episodes", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, help="cap each episode at this many steps")
    parser.add_argument("--every", type=int, default=10, help="probe every N-th step")
    parser.add_argument("--stochastic", action="store_true", help="drive with sampled actions")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    return parser.parse_args(argv)


@torch.no_grad()
def act(
    agent: SAC, observation: Any, stochastic: bool, probed: bool
) -> tuple[np.ndarray, dict[str, float] | None]:
    """The action the policy takes at one observation (μ(s), or a sample), and, if
    ``probed``, the critic's Q of each probe action and of μ(s): one encoder pass for both."""
    features = agent.encoder(to_tensor(batch_of_one(observation), agent.device))
    mean = agent.actor.deterministic(features)
    action = agent.actor(features)[0] if stochastic else mean
    if not probed:
        return action[0].cpu().numpy(), None
    actions = {"mean": mean}
    for name, probe in PROBES.items():
        actions[name] = torch.tensor([probe], dtype=mean.dtype, device=mean.device)
    values = {k: float(agent.critic(features, a).min(dim=0).values) for k, a in actions.items()}
    return action[0].cpu().numpy(), values


def drive(args: argparse.Namespace) -> dict[str, Any]:
    if args.agent.startswith(PREFIX):
        raise SystemExit(f"{args.agent}: a shipped model keeps its policy only; pass a run")
    loaded = load_agent_checkpoint(checkpoint_path(args.agent))
    agent = loaded.agent
    if not isinstance(agent, SAC):
        raise SystemExit(f"{args.agent}: a {type(agent).__name__} agent; this probe reads SAC's")
    torch.manual_seed(args.seed)
    world = world_from_flags(args, None if args.map else args.scenario)
    env = CoverageEnv(as_observed_by(world, observed_stall_clock(loaded.config)))
    space = env.action_space
    rows: list[dict[str, float]] = []
    coverage, collisions, minutes = [], 0, 0.0
    for episode in range(args.episodes):
        observation, info = env.reset(seed=args.seed + episode)
        step, done = 0, False
        while not done and (args.max_steps is None or step < args.max_steps):
            action, values = act(agent, observation, args.stochastic, step % args.every == 0)
            if values is not None:
                rows.append(values)
            observation, _, terminated, truncated, info = env.step(scale_action(action, space))
            collisions += int(info["collided"])
            step += 1
            done = terminated or truncated
        coverage.append(100.0 * info["coverage"])
        minutes += step * env.config.episode.dt / 60.0
    q = {k: float(np.mean([r[k] for r in rows])) for k in ("standstill", "mean", "ahead")}
    return {
        "agent": args.agent,
        "checkpoint": str(loaded.checkpoint),
        "actions": "sampled" if args.stochastic else "mean",
        "states": len(rows),
        "q_standstill": q["standstill"],
        "q_mean_action": q["mean"],
        "q_ahead": q["ahead"],
        "standstill_at_least_mean": float(np.mean([r["standstill"] >= r["mean"] for r in rows])),
        "coverage_pct": float(np.mean(coverage)),
        "collisions_per_min": collisions / minutes if minutes else 0.0,
    }


def main(argv: list[str]) -> None:
    args = parse(argv)
    figures = drive(args)
    for key, value in figures.items():
        print(f"{key:26s} {value:.3f}" if isinstance(value, float) else f"{key:26s} {value}")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:])
