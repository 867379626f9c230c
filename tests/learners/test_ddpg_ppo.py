"""DDPG's and PPO's losses equal their formulas; GAE matches a hand computation."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.learners.config import DDPGConfig, PPOConfig
from lirl.learners.ddpg import DDPG
from lirl.learners.ppo import PPO, RolloutBatch, gae
from tests.learning_fixtures import flat_batch

BOX = gym.spaces.Box(-1, 1, (3,), np.float32)


def test_ddpg_losses_equal_their_formulas() -> None:
    agent = DDPG(BOX, 2, DDPGConfig(hidden=(8,), gamma=0.9))
    batch = flat_batch()
    total, parts = agent.losses(batch)
    with torch.no_grad():
        nxt = agent.target["critic"](batch.next_obs, agent.target["actor"](batch.next_obs))[0]
        y = batch.reward + 0.9 * (1 - batch.terminated) * nxt
        q = agent.critic(batch.obs, batch.action)[0]
        actor = -agent.critic(batch.obs, agent.actor(batch.obs))[0].mean()
    assert parts["loss/critic"].item() == pytest.approx(((q - y) ** 2).mean().item(), rel=1e-5)
    assert parts["loss/actor"].item() == pytest.approx(actor.item(), rel=1e-5)
    assert total.item() == pytest.approx(parts["loss/critic"].item() + actor.item(), rel=1e-5)


def test_ddpg_exploration_noise_is_bounded_and_seeded() -> None:
    a = DDPG(BOX, 2, DDPGConfig(hidden=(8,), noise="ou"), n_envs=2, seed=3)
    b = DDPG(BOX, 2, DDPGConfig(hidden=(8,), noise="ou"), n_envs=2, seed=3)
    obs = np.zeros((2, 3), np.float32)
    b.load_state_dict(a.state_dict())
    x, y = a.act(obs), b.act(obs)
    assert np.array_equal(x, y) and np.all(np.abs(x) <= 1)


def test_gae_matches_a_hand_computation() -> None:
    r = np.array([[1.0], [2.0], [3.0]], np.float32)
    v = np.array([[0.5], [1.0], [1.5]], np.float32)
    nv = np.array([[1.0], [1.5], [9.0]], np.float32)  # V(o_{t+1}); the last one truncated
    term = np.zeros((3, 1), np.float32)
    done = np.array([[0.0], [0.0], [1.0]], np.float32)
    g, lam = 0.9, 0.5
    d = [r[t, 0] + g * nv[t, 0] - v[t, 0] for t in range(3)]
    a2 = d[2]
    a1 = d[1] + g * lam * a2
    a0 = d[0] + g * lam * a1
    adv, ret = gae(r, v, nv, term, done, g, lam)
    assert np.allclose(adv[:, 0], [a0, a1, a2])
    assert np.allclose(ret, adv + v)
    # A terminal step does not bootstrap.
    adv_t, _ = gae(r, v, nv, done, done, g, lam)
    assert adv_t[2, 0] == pytest.approx(r[2, 0] - v[2, 0])


def test_ppo_loss_is_the_clipped_objective() -> None:
    agent = PPO(BOX, 2, PPOConfig(hidden=(8,), entropy_coef=0.01, normalize_advantage=False))
    torch.manual_seed(4)
    obs = torch.randn(6, 3)
    action = torch.randn(6, 2)
    old_log_prob = torch.randn(6) - 2.0
    adv = torch.randn(6)
    returns = torch.randn(6)
    batch = RolloutBatch(obs, action, old_log_prob, adv, returns)
    total, parts = agent.losses(batch)
    with torch.no_grad():
        mean = agent.policy(obs)
        std = agent.log_std.exp()
        logp = torch.distributions.Normal(mean, std).log_prob(action).sum(-1)
        ratio = torch.exp(logp - old_log_prob)
        policy = -torch.min(ratio * adv, ratio.clamp(0.8, 1.2) * adv).mean()
        value = ((agent.value(obs) - returns) ** 2).mean()
        entropy = (agent.log_std + 0.5 * math.log(2 * math.pi * math.e)).sum()
    assert parts["loss/policy"].item() == pytest.approx(policy.item(), rel=1e-5)
    assert parts["loss/value"].item() == pytest.approx(value.item(), rel=1e-5)
    assert total.item() == pytest.approx((policy + 0.5 * value - 0.01 * entropy).item(), rel=1e-5)
