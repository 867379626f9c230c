"""Prior data from the classical planners (issue 10 §4; RLPD, Ball et al. 2023).

The planners already cover 99 % of a map, so their episodes are
transitions a learner can use from the first update. :func:`record_planner`
drives a planner through the run's own training env and stores what it did
exactly as the learner would: the normalized (v/v_max, ω/ω_max) the driver
commanded, the env's reward and observations. :class:`PriorMixSampler` then
builds each batch symmetrically, ``share`` from the prior buffer and the rest
from online replay (RLPD's 50/50), so the reward and the critic decide what
of the planner's behaviour is worth keeping — behaviour cloning alone left
the planner's state distribution at once (1.4–1.6 % office coverage, issue 10).
RLPD pairs this with LayerNorm in the critics (``SACConfig.critic_layer_norm``),
which bounds Q on actions the prior data never took.

The recording is a pure function of the config and seed, so a resumed run
records it again instead of storing it in every checkpoint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from lirl.learners.replay import Batch, ReplayBuffer, Sampler, UniformSampler, concat_batches
from lirl.planners.registry import make_planner
from lirl.runs.config import PriorDataConfig
from lirl.runs.policy_controller import batch_of_one


def record_planner(
    env: Any, config: PriorDataConfig, action_dim: int, max_steps_per_episode: int | None = None
) -> ReplayBuffer:
    """Drive ``config.planner`` through ``config.episodes`` episodes of ``env`` into a buffer."""
    buffer = ReplayBuffer(env.observation_space, action_dim, config.capacity, n_envs=1)
    for episode in range(config.episodes):
        seed = config.seed + episode
        expert = make_planner(config.planner, seed=seed)
        label_episode(env, expert, buffer, seed, lambda obs, label: label, max_steps_per_episode)
    return buffer


Executor = Callable[[Any, np.ndarray], np.ndarray]


def label_episode(
    env: Any,
    expert: Any,
    buffer: ReplayBuffer,
    seed: int,
    execute: Executor,
    max_steps: int | None = None,
) -> tuple[float, int]:
    """One episode in which ``execute(obs, label)`` picks the action and the expert labels it.

    Every step is stored with the *expert's* action (for prior data the two
    are the same; DAgger executes the learner's). The planner keeps driving
    its own plan from the robot's pose and knowledge, so its label is what it
    would do in the state actually reached. The episode ends as the env says,
    or when the planner has nothing left to do (a truncation: not terminal).
    Returns the final coverage and the steps taken.
    """
    obs, info = env.reset(seed=seed)
    expert.reset(env.unwrapped)  # planners read the robot's knowledge on .world
    steps = 0
    while True:
        label = np.clip(np.asarray(expert.act(obs, info), dtype=np.float32), -1.0, 1.0)
        next_obs, reward, terminated, truncated, info = env.step(execute(obs, label))
        steps += 1
        done = bool(
            terminated
            or truncated
            or getattr(expert, "done", False)
            or (max_steps is not None and steps >= max_steps)
        )
        buffer.add(
            batch_of_one(obs),
            label[None],
            np.asarray([reward], dtype=np.float32),
            batch_of_one(next_obs),
            np.asarray([terminated]),
            np.asarray([done]),
        )
        obs = next_obs
        if done:
            return float(info["coverage"]), steps


class PriorMixSampler:
    """RLPD's symmetric sampling: ``share`` of each batch from the prior buffer, the rest online."""

    def __init__(
        self, online: Sampler, prior: ReplayBuffer, share: float, rng: np.random.Generator
    ) -> None:
        self.online, self.prior, self.share = online, prior, share
        self.uniform = UniformSampler(rng)

    def prior_count(self, batch_size: int) -> int:
        return min(max(round(self.share * batch_size), 1), batch_size - 1)

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch:
        k = self.prior_count(batch_size)
        online = self.online.sample(buffer, batch_size - k, device)
        return concat_batches(online, self.uniform.sample(self.prior, k, device))
