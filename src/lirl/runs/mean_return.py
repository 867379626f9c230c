"""Mean return of a controller on any Gymnasium env, for the training loop's periodic checks.

On a coverage world the loop uses the evaluation harness instead
(:mod:`lirl.evaluation`: time to 95 %, path efficiency, collisions/min;
§4.2.1); this covers the standard tasks (Pendulum-v1) the learners are
checked on.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def run_episodes(
    controller: Any, env: gym.Env[Any, Any], episodes: int, seed: int, max_steps: int | None = None
) -> dict[str, float]:
    """Mean return (and coverage, where the env reports it) over ``episodes`` episodes."""
    returns, coverages = [], []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        controller.reset(env)
        total, steps, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(controller.act(obs, info))
            total += float(reward)
            steps += 1
            done = terminated or truncated or (max_steps is not None and steps >= max_steps)
        returns.append(total)
        if "coverage" in info:
            coverages.append(float(info["coverage"]))
    out = {"return": float(np.mean(returns)) if returns else float("nan")}
    if coverages:
        out["coverage"] = float(np.mean(coverages))
    return out
