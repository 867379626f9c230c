"""Proximal policy optimisation on the shared encoder (Schulman et al. 2017; §4.2.2).

A Gaussian policy N(μ(s), diag σ²) with a state-independent log σ, a value
head, both on the encoder; rollouts from the vector envs; advantages by GAE
(:func:`gae`); then ``n_epochs`` passes of minibatches over

    L = −E[min(ρ Â, clip(ρ, 1 ± ε) Â)] + c_v E[(V(s) − R̂)²] − c_H E[H(π)],

ρ = π(a|s) / π_old(a|s). Actions are sampled unbounded and clipped to [−1, 1]
only when sent to the env, so log-probabilities stay exact (as SB3 does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lirl.learners.config import EncoderConfig, PPOConfig
from lirl.learners.divergence import raise_if_diverged
from lirl.learners.networks import ValueHead, mlp
from lirl.learners.observation_encoder import Observation, make_encoder, to_tensor


def gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    done: np.ndarray,
    gamma: float,
    lam: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Generalised advantage estimation (Schulman et al. 2016), arrays (T, n_envs).

    δ_t = r_t + γ (1 − term_t) V(s_{t+1}) − V(s_t);  Â_t = δ_t + γλ (1 − done_t) Â_{t+1}.
    ``next_values[t]`` is V of the true o_{t+1} (the final observation where an
    episode ended), so truncated episodes still bootstrap. Returns (Â, Â + V).
    """
    steps = rewards.shape[0]
    advantages = np.zeros_like(rewards, dtype=np.float32)
    last = np.zeros(rewards.shape[1:], dtype=np.float32)
    for t in reversed(range(steps)):
        delta = rewards[t] + gamma * (1.0 - terminated[t]) * next_values[t] - values[t]
        last = delta + gamma * lam * (1.0 - done[t]) * last
        advantages[t] = last
    return advantages, advantages + values


@dataclass
class RolloutBatch:
    obs: Observation
    action: torch.Tensor
    log_prob: torch.Tensor
    advantage: torch.Tensor
    returns: torch.Tensor


class PPO:
    name = "ppo"

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        config: PPOConfig | None = None,
        encoder_config: EncoderConfig | None = None,
        device: str | torch.device = "cpu",
    ) -> None:
        self.config = cfg = config or PPOConfig()
        self.device = torch.device(device)
        self.encoder = make_encoder(observation_space, encoder_config or EncoderConfig())
        feat = int(self.encoder.feature_dim)
        self.policy = mlp([feat, *cfg.hidden, action_dim])
        self.value = ValueHead(feat, cfg.hidden)
        self.log_std = nn.Parameter(torch.full((action_dim,), cfg.initial_log_std))
        self.modules = nn.ModuleDict(
            {"encoder": self.encoder, "policy": self.policy, "value": self.value}
        ).to(self.device)
        self.log_std.data = self.log_std.data.to(self.device)
        params = [*self.modules.parameters(), self.log_std]
        self.optimizer = torch.optim.Adam(params, lr=cfg.learning_rate, eps=1e-5)
        self.updates = 0

    def distribution(
        self, features: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:  # mean, log_std broadcast
        mean = self.policy(features)
        return mean, self.log_std.expand_as(mean)

    @staticmethod
    def log_prob(action: torch.Tensor, mean: torch.Tensor, log_std: torch.Tensor) -> torch.Tensor:
        z = (action - mean) * torch.exp(-log_std)
        return (-0.5 * z.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)

    @torch.no_grad()
    def step(self, obs: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sampled (unclipped) actions, their log-probabilities and V(s) for a rollout."""
        features = self.encoder(to_tensor(obs, self.device))
        mean, log_std = self.distribution(features)
        action = mean + torch.randn_like(mean) * log_std.exp()
        return (
            action.cpu().numpy(),
            self.log_prob(action, mean, log_std).cpu().numpy(),
            self.value(features).cpu().numpy(),
        )

    @torch.no_grad()
    def predict_value(self, obs: Any) -> np.ndarray:
        return self.value(self.encoder(to_tensor(obs, self.device))).cpu().numpy()

    @torch.no_grad()
    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray:
        if deterministic:
            features = self.encoder(to_tensor(obs, self.device))
            return np.clip(self.policy(features).cpu().numpy(), -1.0, 1.0)
        return np.clip(self.step(obs)[0], -1.0, 1.0)

    def losses(self, batch: RolloutBatch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        cfg = self.config
        features = self.encoder(batch.obs)
        mean, log_std = self.distribution(features)
        log_prob = self.log_prob(batch.action, mean, log_std)
        ratio = torch.exp(log_prob - batch.log_prob)
        adv = batch.advantage
        if cfg.normalize_advantage and len(adv) > 1:
            adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        policy_loss = -torch.min(
            ratio * adv, ratio.clamp(1 - cfg.clip_range, 1 + cfg.clip_range) * adv
        ).mean()
        value_loss = (self.value(features) - batch.returns).pow(2).mean()
        entropy = (log_std + 0.5 * math.log(2 * math.pi * math.e)).sum(-1).mean()
        total = policy_loss + cfg.value_coef * value_loss - cfg.entropy_coef * entropy
        parts = {
            "loss/policy": policy_loss.detach(),
            "loss/value": value_loss.detach(),
            "entropy": entropy.detach(),
            "clip_fraction": ((ratio - 1).abs() > cfg.clip_range).float().mean().detach(),
            "approx_kl": ((ratio - 1) - torch.log(ratio)).mean().detach(),
        }
        return total, parts

    def update(self, rollout: dict[str, Any], rng: np.random.Generator) -> dict[str, float]:
        """``n_epochs`` passes of shuffled minibatches over one rollout (flattened)."""
        cfg = self.config
        n = len(rollout["action"])
        sums: dict[str, float] = {}
        count = 0
        for _ in range(cfg.n_epochs):
            order = rng.permutation(n)
            for start in range(0, n, cfg.minibatch_size):
                idx = order[start : start + cfg.minibatch_size]
                batch = _minibatch(rollout, idx, self.device)
                total, parts = self.losses(batch)
                raise_if_diverged(total, "PPO", self.updates)
                self.optimizer.zero_grad(set_to_none=True)
                total.backward()
                nn.utils.clip_grad_norm_(
                    [*self.modules.parameters(), self.log_std], cfg.max_grad_norm
                )
                self.optimizer.step()
                self.updates += 1
                for k, v in parts.items():
                    sums[k] = sums.get(k, 0.0) + float(v)
                count += 1
        return {k: v / max(count, 1) for k, v in sums.items()}

    def state_dict(self) -> dict[str, Any]:
        return {
            "modules": self.modules.state_dict(),
            "log_std": self.log_std.detach().clone(),
            "optimizer": self.optimizer.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.modules.load_state_dict(state["modules"])
        with torch.no_grad():
            self.log_std.copy_(state["log_std"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])


def _minibatch(rollout: dict[str, Any], idx: np.ndarray, device: torch.device) -> RolloutBatch:
    obs = rollout["obs"]
    picked = {k: v[idx] for k, v in obs.items()} if isinstance(obs, dict) else obs[idx]
    t = {
        k: torch.from_numpy(rollout[k][idx]).to(device)
        for k in ("action", "log_prob", "advantage", "returns")
    }
    return RolloutBatch(
        obs=to_tensor(picked, device),
        action=t["action"],
        log_prob=t["log_prob"],
        advantage=t["advantage"],
        returns=t["returns"],
    )
