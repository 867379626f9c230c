"""What the learners need of a vector env's step: actions in its box, the true o_{t+1}.

Gymnasium's vector envs reset a finished env at once and hand its last observation in
``infos["final_obs"]``; replay and PPO's bootstrap need that one, not the reset's.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


def scale_action(action: np.ndarray, space: gym.spaces.Box) -> np.ndarray:
    """[−1, 1]^d → the env's box (identity for the coverage world)."""
    low, high = space.low, space.high
    return (low + (np.clip(action, -1.0, 1.0) + 1.0) * 0.5 * (high - low)).astype(space.dtype)


def true_next_obs(next_obs: Any, infos: dict[str, Any], done: np.ndarray) -> Any:
    """o_{t+1} per env: the final observation where an episode just ended."""
    if not done.any():
        return next_obs
    final = infos["final_obs"]
    if isinstance(next_obs, dict):
        out = {k: v.copy() for k, v in next_obs.items()}
        for e in np.flatnonzero(done):
            item = final[e] if not isinstance(final, dict) else {k: final[k][e] for k in out}
            for k in out:
                out[k][e] = item[k]
        return out
    out_arr = np.array(next_obs, copy=True)
    for e in np.flatnonzero(done):
        out_arr[e] = final[e]
    return out_arr


def select_rows(obs: Any, mask: np.ndarray) -> Any:
    if isinstance(obs, dict):
        return {k: v[mask] for k, v in obs.items()}
    return obs[mask]


def stack_rows(steps: list[Any]) -> Any:
    """(T, n_envs, ...) per key, flattened to (T·n_envs, ...)."""
    if isinstance(steps[0], dict):
        return {k: np.concatenate([s[k] for s in steps]) for k in steps[0]}
    return np.concatenate(steps).astype(np.float32)
