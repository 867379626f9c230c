"""DAgger with a classical planner as the oracle: a warm start for the actor (issue 10 §4).

Behaviour cloning of recorded planner episodes fails in closed loop: the
policy leaves the planner's state distribution at once and has never seen a
recovery (1.4–1.6 % office coverage, issue 10). DAgger (Ross et al. 2011)
fixes exactly that: the planner *labels the learner's own states*. Each
iteration i

1. rolls out episodes executing the planner's action with probability
   β_i = ``expert_decay``^i and the learner's deterministic action otherwise,
   while the planner keeps driving its own plan from the current pose and the
   robot's current knowledge (so its label is what it would do *here*);
2. adds every visited (o_t, a*_t) to one aggregate dataset;
3. fits the SAC encoder and actor mean tanh(μ(E(o))) to a* by mean squared
   error for ``updates_per_iteration`` minibatches.

The result is an ordinary SAC agent, so evaluation, rendering and SAC
fine-tuning take it as they take any checkpoint.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from lirl.learners.replay import ReplayBuffer, UniformSampler
from lirl.learners.sac import SAC
from lirl.planners.registry import make_planner
from lirl.runs.config import DaggerConfig, RunConfig
from lirl.runs.factory import make_training_env
from lirl.runs.policy_controller import batch_of_one
from lirl.runs.prior_data import label_episode

Report = Callable[[dict[str, float], int], None]


def run_dagger(
    agent: SAC, env: Any, config: DaggerConfig, rng: np.random.Generator, report: Report
) -> int:
    """Train ``agent``'s encoder and actor by DAgger on ``env``; returns the env steps taken.

    ``report(metrics, env_steps)`` is called after every iteration.
    """
    labels = ReplayBuffer(env.observation_space, agent.action_dim, config.capacity, n_envs=1)
    sampler = UniformSampler(rng)
    params = [*agent.encoder.parameters(), *agent.actor.parameters()]
    optimizer = torch.optim.Adam(params, lr=config.learning_rate)
    steps = 0
    for iteration in range(config.iterations):
        beta = config.expert_decay**iteration
        coverages = []
        for episode in range(config.episodes_per_iteration):
            seed = config.seed + iteration * config.episodes_per_iteration + episode
            expert = make_planner(config.expert, seed=seed)

            def execute(obs: Any, label: np.ndarray, beta: float = beta) -> np.ndarray:
                if rng.random() < beta:
                    return label
                return agent.act(batch_of_one(obs), deterministic=True)[0]

            coverage, taken = label_episode(
                env, expert, labels, seed, execute, config.max_episode_steps
            )
            coverages.append(coverage)
            steps += taken
        losses = []
        for _ in range(config.updates_per_iteration):
            batch = sampler.sample(labels, config.batch_size, agent.device)
            predicted = agent.actor.deterministic(agent.encoder(batch.obs))
            loss = F.mse_loss(predicted, batch.action)
            optimizer.zero_grad(set_to_none=True)
            loss.backward()
            optimizer.step()
            losses.append(loss.item())
        report(
            {
                "expert_share": beta,
                "coverage": float(np.mean(coverages)),
                "loss": float(np.mean(losses)),
                "labels": float(len(labels)),
            },
            steps,
        )
    return steps


def warm_start(agent: SAC, config: RunConfig, rng: np.random.Generator, report: Report) -> int:
    """DAgger on the run's training worlds (``config.warm_start``); the env steps it took."""
    assert config.warm_start is not None
    env = make_training_env(config)
    try:
        return run_dagger(agent, env, config.warm_start, rng, report)
    finally:
        env.close()
