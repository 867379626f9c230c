"""Build environments and agents from a :class:`~lirl.agents.config.RunConfig`."""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np

import lirl  # noqa: F401  (registers the lirl/* ids)
from lirl.agents.config import LIRL_AGENTS, RunConfig


class Agent(Protocol):
    """What the loop, checkpoints and controllers need from any learner."""

    name: str

    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray: ...

    def state_dict(self) -> dict[str, Any]: ...

    def load_state_dict(self, state: dict[str, Any]) -> None: ...


def make_env(config: RunConfig, render_mode: str | None = None) -> gym.Env[Any, Any]:
    kwargs = dict(config.env_kwargs)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    return gym.make(config.env_id, **kwargs)


def make_vector_env(config: RunConfig) -> gym.vector.VectorEnv[Any, Any, Any]:
    """``n_envs`` copies; a finished episode resets in the same step and hands its
    final observation over in ``info["final_obs"]`` (replay needs the true o_{t+1})."""
    fns = [lambda: make_env(config) for _ in range(config.n_envs)]
    mode = gym.vector.AutoresetMode.SAME_STEP
    if config.vectorization == "async":
        return gym.vector.AsyncVectorEnv(fns, autoreset_mode=mode)
    return gym.vector.SyncVectorEnv(fns, autoreset_mode=mode)


def action_dim(space: gym.Space[Any]) -> int:
    if not isinstance(space, gym.spaces.Box) or space.shape is None or len(space.shape) != 1:
        raise ValueError(f"agents need a flat Box action space, got {space}")
    return int(space.shape[0])


def make_agent(
    config: RunConfig, observation_space: gym.Space[Any], action_space: gym.Space[Any]
) -> Any:
    """A fresh SAC, DDPG, PPO, LIRL or MB-I for these spaces."""
    dim = action_dim(action_space)
    if config.agent in LIRL_AGENTS:
        from lirl.agents.lirl import make_lirl

        return make_lirl(config, observation_space, dim)
    if config.agent == "sac":
        from lirl.agents.sac import SAC

        return SAC(observation_space, dim, config.sac, config.encoder)
    if config.agent == "ddpg":
        from lirl.agents.ddpg import DDPG

        return DDPG(observation_space, dim, config.ddpg, config.encoder, n_envs=config.n_envs)
    from lirl.agents.ppo import PPO

    return PPO(observation_space, dim, config.ppo, config.encoder)
