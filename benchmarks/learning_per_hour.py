"""Coverage learned in the same wall time by two loop settings, on a 4.8 m room (issue 10 §1).

Trains SAC for ``--seconds`` of wall time (``RunConfig.max_seconds``) with the given
loop settings, then scores the final policy on the room over 5 episodes, deterministic
and sampled. Run the settings side by side (same machine load), one torch thread each:

    python benchmarks/learning_per_hour.py A 300 &
    python benchmarks/learning_per_hour.py B 300 --envs 32 --update-every 16 --compile &
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

from lirl.learners.config import SACConfig
from lirl.runs.config import RunConfig
from lirl.runs.mean_return import run_episodes
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.training_loop import train


def room(directory: Path) -> dict[str, object]:
    """The walled 4.8 m room of tests/learners/test_learning.py (rl-cpp's first map)."""
    grid = np.zeros((64, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(directory / "room.npy", grid)
    return {"map_path": str(directory / "room.npy"), "meters_per_pixel": 0.075,
            "max_episode_steps": 300}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("name")
    parser.add_argument("seconds", type=float)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--update-every", type=int, default=2)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--mirror", action="store_true")
    parser.add_argument("--compile", action="store_true")
    parser.add_argument("--root", type=Path, default=Path("runs/learning_per_hour"))
    args = parser.parse_args()
    root = args.root / args.name
    root.mkdir(parents=True, exist_ok=True)
    env_kwargs = room(root)
    config = RunConfig(
        agent="sac", env_id="lirl/MapFile-v0", env_kwargs=env_kwargs, total_steps=10**9,
        max_seconds=args.seconds, n_envs=args.envs, update_every=args.update_every,
        learning_starts=1000, eval_episodes=0, checkpoint_every=10**9, log_every=10**9,
        progress=False, mirror=args.mirror, compile=args.compile, torch_threads=1,
        sac=SACConfig(batch_size=args.batch),
    )  # fmt: skip
    start = time.perf_counter()
    run = train(config, root / "run")
    wall = time.perf_counter() - start
    env = gym.make("lirl/MapFile-v0", **env_kwargs)
    controller = load_policy_controller(root / "run")
    deterministic = run_episodes(controller, env, episodes=5, seed=123)
    controller.deterministic = False
    sampled = run_episodes(controller, env, episodes=5, seed=123)
    print(json.dumps({
        "name": args.name, "envs": args.envs, "update_every": args.update_every,
        "batch": args.batch, "mirror": args.mirror, "compile": args.compile, "wall_s": wall,
        "env_steps": run.state.step, "updates": run.agent.updates,
        "episodes": run.state.episodes, "coverage_deterministic": deterministic["coverage"],
        "coverage_stochastic": sampled["coverage"],
    }))  # fmt: skip


if __name__ == "__main__":
    main()
