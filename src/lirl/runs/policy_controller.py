"""A trained policy as a controller the evaluation harness can drive.

:func:`load_policy_controller` rebuilds the encoder and actor of a checkpoint
(from its saved config and the env's spaces) and acts deterministically: the
mean action of SAC and PPO, μ(s) of DDPG, no exploration noise. A stochastic
controller samples as in training instead (SB3's ``deterministic=False``), seeded
per episode so an evaluation repeats exactly.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from lirl.learners.vector_env import scale_action
from lirl.runs.checkpoint import load_checkpoint, refused_unless_it_fits, restore_from
from lirl.runs.config import RunConfig, config_from_dict
from lirl.runs.device import resolve_device
from lirl.runs.factory import Agent, make_agent, make_env
from lirl.world.config import EnvConfig
from lirl.world.overrides import matching_preset


class PolicyController:
    """``reset(env)`` / ``act(observation, info)``: the evaluation harness's Controller.

    Given the ``observation_space`` the policy was trained on, ``reset`` refuses
    an env that observes something else (a Pendulum policy on the office)
    instead of failing deep inside the encoder.
    """

    def __init__(
        self,
        agent: Agent,
        action_space: gym.spaces.Box,
        deterministic: bool = True,
        observation_space: gym.Space[Any] | None = None,
        trained_on: str = "its training env",
        seed: int | None = None,
    ):
        self.agent = agent
        self.action_space = action_space
        self.deterministic = deterministic
        self.observation_space = observation_space
        self.trained_on = trained_on
        self.seed = seed

    def reset(self, env: Any) -> None:
        # A memoryless policy: nothing to reset but the sampling seed, only the env to check.
        if not self.deterministic and self.seed is not None:
            torch.manual_seed(self.seed)
        if self.observation_space is not None and env.observation_space != self.observation_space:
            raise ValueError(
                f"the checkpoint's observation space {self.observation_space} does not match "
                f"this env's {env.observation_space}; it was trained on {self.trained_on}"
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


def load_agent(path: str | Path, device: str = "cpu") -> tuple[Agent, RunConfig]:
    """The agent of a checkpoint (or of a run directory's newest good checkpoint) on
    ``device``, whichever device it was trained on; one observation at a time acts
    fastest on the CPU, hence the default."""
    return restore_from(Path(path), lambda checkpoint: restore_agent(checkpoint, device))[1]


def restore_agent(path: Path, device: str = "cpu") -> tuple[Agent, RunConfig]:
    """Rebuild the agent saved in checkpoint ``path``; a state that does not fit is refused."""
    state, _ = load_checkpoint(path, with_buffer=False)
    config = _config_of(path, state)
    env = make_env(config)
    try:
        agent = make_agent(config, env.observation_space, env.action_space, resolve_device(device))
    finally:
        env.close()
    with refused_unless_it_fits(path, f"the saved {config.agent} state"):
        agent.load_state_dict(state["agent"])
    return agent, config


def _config_of(path: Path, state: dict[str, Any]) -> RunConfig:
    with refused_unless_it_fits(path, "the saved config"):
        return config_from_dict(state["config"])


def saved_run_config(path: str | Path) -> RunConfig:
    """The run config of a checkpoint (or of a run directory's newest good one), without
    building its agent: what a caller needs to rebuild the world it was trained in."""

    def read(checkpoint: Path) -> RunConfig:
        return _config_of(checkpoint, load_checkpoint(checkpoint, with_buffer=False)[0])

    return restore_from(Path(path), read)[1]


def training_world(config: RunConfig) -> str:
    """Where ``config`` trained, with the sensor its observations depend on and the preset
    that gives it, so a refused env says what to run the policy with."""
    saved = config.env_kwargs.get("config")
    if not isinstance(saved, dict) or "lidar" not in saved:
        return config.env_id
    world = EnvConfig.from_dict(saved)
    text = (
        f"{config.env_id} with cells of {world.cell_size:g} m and a "
        f"{world.lidar.observed_beams}-ray lidar to {world.lidar.max_range:g} m"
    )
    preset = matching_preset(world)
    return text if preset is None else f"{text}; run it with --preset {preset}"


def load_policy_controller(
    path: str | Path, deterministic: bool = True, seed: int | None = None
) -> PolicyController:
    """A controller for the checkpoint at ``path`` (sampling from ``seed`` if stochastic)."""
    torch.set_num_threads(1)
    agent, config = load_agent(path)
    env = make_env(config)
    env.close()
    assert isinstance(env.action_space, gym.spaces.Box)
    return PolicyController(
        agent,
        env.action_space,
        deterministic=deterministic,
        observation_space=env.observation_space,
        trained_on=training_world(config),
        seed=seed,
    )
