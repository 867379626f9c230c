"""A replay filled by uniform random actions: the recorded sequences the world model is
checked and benchmarked on (tests/learners/test_world_model.py, benchmarks/world_model_figures.py).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from lirl.learners.replay import ReplayBuffer


def record_random_steps(
    env: gym.Env[Any, Any], steps: int, seed: int, capacity: int | None = None
) -> ReplayBuffer:
    """``steps`` transitions of one env under a ~ U[−1, 1]^d, episodes reset as they end.

    Each episode end costs one slot (replay.py), so the default capacity leaves room for
    one end per 50 steps; beyond that the oldest steps are overwritten.
    """
    space = env.action_space
    assert isinstance(space, gym.spaces.Box) and space.shape is not None
    size = capacity or steps + steps // 50 + 2
    buffer = ReplayBuffer(env.observation_space, space.shape[0], size, n_envs=1)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    for _ in range(steps):
        action = rng.uniform(-1, 1, space.shape).astype(np.float32)
        nxt, reward, terminated, truncated, _ = env.step(action)
        done = bool(terminated or truncated)
        buffer.add(
            _batched(obs), action[None], np.array([reward], np.float32), _batched(nxt),
            np.array([terminated]), np.array([done]),
        )  # fmt: skip
        obs = env.reset()[0] if done else nxt
    return buffer


def _batched(obs: Any) -> Any:
    if isinstance(obs, dict):
        return {k: np.asarray(v)[None] for k, v in obs.items()}
    return np.asarray(obs)[None]
