"""Build environments and agents from a :class:`~lirl.runs.config.RunConfig`."""

from __future__ import annotations

from typing import Any, Protocol

import gymnasium as gym
import numpy as np
import torch

import lirl  # noqa: F401  (registers the lirl/* ids)
from lirl.learners.ddpg import DDPG
from lirl.learners.lirl.agent import LIRL
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_world_model import WorldModel
from lirl.learners.ppo import PPO
from lirl.learners.sac import SAC
from lirl.runs.config import LIRL_AGENTS, RunConfig
from lirl.runs.device import resolve_device
from lirl.world.config import STALL_CLOCK, EnvConfig
from lirl.world.curriculum import CurriculumEnv
from lirl.world.env import CoverageEnv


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
    try:
        return gym.make(config.env_id, **kwargs)
    except gym.error.Error as error:  # NameNotFound, VersionNotFound, ...: not a ValueError
        raise ValueError(
            f"no environment {config.env_id!r} ({error}); --scenario takes office, warehouse, "
            "outdoor or a registered Gymnasium id such as Pendulum-v1"
        ) from error


def make_training_env(config: RunConfig) -> gym.Env[Any, Any]:
    """The env one training worker runs: ``env_id`` itself, or its curriculum.

    A curriculum keeps the robot, sensor, observation and reward of the
    ``env_id`` world (its base config) and draws the maps stage by stage.
    """
    if config.curriculum is None:
        return make_env(config)
    return CurriculumEnv(run_world(config), config.curriculum)


def run_world(config: RunConfig, refusal: str | None = None) -> EnvConfig:
    """The :class:`EnvConfig` of the run's ``env_id`` world (a lirl coverage env), read
    off one env of it; ``refusal`` is the error for an env that cannot be made or is not
    a coverage env (default: the curriculum's, and make_env's own)."""
    try:
        probe = make_env(config)
    except ValueError as error:
        if refusal is None:
            raise
        raise ValueError(refusal) from error
    try:
        world = probe.unwrapped
        if not isinstance(world, CoverageEnv):
            default = f"a curriculum needs a lirl coverage env, got {config.env_id!r}"
            raise ValueError(refusal or default)
        return world.config
    finally:
        probe.close()


def make_vector_env(config: RunConfig) -> gym.vector.SyncVectorEnv | gym.vector.AsyncVectorEnv:
    """``n_envs`` training envs; a finished episode resets in the same step and hands its
    final observation over in ``info["final_obs"]`` (replay needs the true o_{t+1})."""
    fns = [lambda: make_training_env(config) for _ in range(config.n_envs)]
    mode = gym.vector.AutoresetMode.SAME_STEP
    if config.vectorization == "async":
        return gym.vector.AsyncVectorEnv(fns, autoreset_mode=mode)
    return gym.vector.SyncVectorEnv(fns, autoreset_mode=mode)


def action_dim(space: gym.Space[Any]) -> int:
    if not isinstance(space, gym.spaces.Box) or space.shape is None or len(space.shape) != 1:
        raise ValueError(f"agents need a flat Box action space, got {space}")
    return int(space.shape[0])


def make_agent(
    config: RunConfig,
    observation_space: gym.Space[Any],
    action_space: gym.Space[Any],
    device: torch.device | None = None,
) -> Any:
    """A fresh SAC, DDPG, PPO, LIRL or MB-I for these spaces, on ``device`` (default:
    ``config.device``)."""
    dim = action_dim(action_space)
    where = device if device is not None else resolve_device(config.device)
    if config.agent in LIRL_AGENTS:
        return _lirl(config, observation_space, dim, where)
    if config.agent == "sac":
        return SAC(observation_space, dim, config.sac, config.encoder, device=where)
    if config.agent == "ddpg":
        return DDPG(
            observation_space, dim, config.ddpg, config.encoder, n_envs=config.n_envs, device=where
        )
    return PPO(observation_space, dim, config.ppo, config.encoder, device=where)


def _lirl(
    config: RunConfig,
    observation_space: gym.Space[Any],
    action_dim: int,
    device: str | torch.device = "cpu",
) -> LIRL:
    """The ``lirl`` or ``mb-i`` agent of a run config (mb-i: SAC + LIM only, §4.2).

    ``lim.prior = "kinematic"`` (and ``lim.gate``, whose reference is the same warp) warps
    the maps by the robot's motion in the run's coverage
    world, read off one env of ``env_id`` (as :func:`run_world`); a run without one, or
    with a curriculum whose maps would change the pixel size (unless
    ``world.observation.cells_per_pixel`` fixes it), is refused in one line.
    """
    world_model = None
    if config.lirl.lim and STALL_CLOCK in getattr(observation_space, "spaces", {}):
        raise ValueError(
            "world.observation.stall_clock: LIM's imagined observations have no stall clock; "
            "turn it off or run with lirl.lim = false"
        )
    if config.lirl.lim:
        lim = config.lim or LIMConfig()
        if lim.prior == "none" and not lim.gate:
            world_model = WorldModel(observation_space, action_dim, lim, device)
        else:
            what = "lim.prior='kinematic'" if lim.prior == "kinematic" else "lim.gate"
            world = run_world(
                config,
                refusal=f"{what} warps the maps by the robot's motion in a lirl "
                f"coverage world; {config.env_id!r} has none it can read",
            )
            if config.curriculum is not None and world.observation.cells_per_pixel is None:
                raise ValueError(
                    f"{what} with a curriculum needs "
                    "world.observation.cells_per_pixel set: its maps would change the "
                    "pixel size the warp moves by"
                )
            world_model = WorldModel(observation_space, action_dim, lim, device, world=world)
    return LIRL(
        observation_space,
        action_dim,
        config.lirl,
        config.sac,
        config.encoder,
        n_envs=config.n_envs,
        capacity=config.buffer_capacity,
        world_model=world_model,
        device=device,
        name=config.agent,
    )
