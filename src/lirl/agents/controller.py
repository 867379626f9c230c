"""A trained policy as a controller the evaluation harness can drive.

:func:`load_policy_controller` rebuilds the encoder and actor of a checkpoint
(from its saved config and the env's spaces) and acts deterministically: the
mean action of SAC and PPO, μ(s) of DDPG, no exploration noise.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from lirl.agents.checkpoint import load_checkpoint, resolve_checkpoint
from lirl.agents.config import RunConfig, config_from_dict
from lirl.agents.factory import Agent, make_agent, make_env


def scale_action(action: np.ndarray, space: gym.spaces.Box) -> np.ndarray:
    """[−1, 1]^d → the env's box (identity for the coverage world)."""
    low, high = space.low, space.high
    return (low + (np.clip(action, -1.0, 1.0) + 1.0) * 0.5 * (high - low)).astype(space.dtype)


class PolicyController:
    """``reset(env)`` / ``act(observation, info)``: the evaluation harness's Controller.

    Given the ``observation_space`` the policy was trained on, ``reset`` refuses
    an env whose observations differ (another robot's lidar, another map size
    of the egocentric maps) instead of failing inside the network.
    """

    def __init__(
        self,
        agent: Agent,
        action_space: gym.spaces.Box,
        deterministic: bool = True,
        observation_space: gym.Space[Any] | None = None,
    ):
        self.agent = agent
        self.action_space = action_space
        self.deterministic = deterministic
        self.observation_space = observation_space

    def reset(self, env: Any) -> None:
        """A memoryless policy has nothing to reset; only the env's spaces are checked."""
        theirs = getattr(env, "observation_space", None)
        if self.observation_space is not None and theirs != self.observation_space:
            raise ValueError(
                f"the policy was trained on observations {self.observation_space}, "
                f"but this env gives {theirs}"
            )

    def act(self, observation: Any, info: dict[str, Any] | None = None) -> np.ndarray:
        del info
        batched = batch_of_one(observation)
        action = self.agent.act(batched, deterministic=self.deterministic)[0]
        return scale_action(action, self.action_space)


def batch_of_one(observation: Any) -> Any:
    """One observation as a batch of one, the shape agents act on."""
    if isinstance(observation, dict):
        return {k: np.asarray(v)[None] for k, v in observation.items()}
    return np.asarray(observation)[None]


def load_agent(path: str | Path) -> tuple[Agent, RunConfig]:
    """The agent of a checkpoint (or of a run directory's latest good checkpoint)."""
    state, _ = load_checkpoint(resolve_checkpoint(Path(path)), with_buffer=False)
    config = config_from_dict(state["config"])
    env = make_env(config)
    try:
        agent = make_agent(config, env.observation_space, env.action_space)
    finally:
        env.close()
    agent.load_state_dict(state["agent"])
    return agent, config


def load_policy_controller(path: str | Path) -> PolicyController:
    """A deterministic controller for the checkpoint at ``path``."""
    torch.set_num_threads(1)
    agent, config = load_agent(path)
    env = make_env(config)
    space = env.action_space
    env.close()
    assert isinstance(space, gym.spaces.Box)
    return PolicyController(agent, space)
