"""PPO's rollout: ``n_steps`` of every env with the current policy, then GAE (§4.2.2).

The training loop owns the envs and counts the steps; this collects one rollout,
bootstraps each truncated episode from V(o_final), and flattens it into the batch
:meth:`lirl.learners.ppo.PPO.update` trains its ``n_epochs`` on.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from lirl.learners.ppo import PPO, gae
from lirl.learners.vector_env import scale_action, select_rows, stack_rows, true_next_obs

# Called after every env step with (reward, done, infos).
StepHook = Callable[[np.ndarray, np.ndarray, dict[str, Any]], None]


def collect_rollout(
    agent: PPO, envs: gym.vector.VectorEnv[Any, Any, Any], obs: Any, on_step: StepHook
) -> tuple[dict[str, Any], Any]:
    """One rollout from ``obs``: the flat batch for ``agent.update`` and the next obs."""
    space = envs.single_action_space
    assert isinstance(space, gym.spaces.Box)
    T, n = agent.config.n_steps, envs.num_envs
    rollout_obs: list[Any] = []
    keys = ["action", "log_prob", "value", "reward", "terminated", "done", "next_value"]
    cols: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    for _ in range(T):
        action, log_prob, value = agent.step(obs)
        next_obs, reward, terminated, truncated, infos = envs.step(scale_action(action, space))
        done = np.logical_or(terminated, truncated)
        rollout_obs.append(obs)
        cols["action"].append(action)
        cols["log_prob"].append(log_prob)
        cols["value"].append(value)
        cols["reward"].append(np.asarray(reward, dtype=np.float32))
        cols["terminated"].append(terminated.astype(np.float32))
        cols["done"].append(done.astype(np.float32))
        next_value = np.zeros(n, dtype=np.float32)
        if done.any():
            final = true_next_obs(next_obs, infos, done)
            next_value[done] = agent.predict_value(select_rows(final, done))
        cols["next_value"].append(next_value)
        obs = next_obs
        on_step(reward, done, infos)
    arr = {k: np.stack(v) for k, v in cols.items()}
    bootstrap = np.concatenate([arr["value"][1:], agent.predict_value(obs)[None]])
    next_values = bootstrap * (1.0 - arr["done"]) + arr["next_value"]
    pcfg = agent.config
    advantage, returns = gae(
        arr["reward"],
        arr["value"],
        next_values,
        arr["terminated"],
        arr["done"],
        pcfg.gamma,
        pcfg.gae_lambda,
    )
    flat = {
        "obs": stack_rows(rollout_obs),
        "action": arr["action"].reshape(T * n, -1).astype(np.float32),
        "log_prob": arr["log_prob"].reshape(-1).astype(np.float32),
        "value": arr["value"].reshape(-1).astype(np.float32),
        "advantage": advantage.reshape(-1).astype(np.float32),
        "returns": returns.reshape(-1).astype(np.float32),
    }
    return flat, obs
