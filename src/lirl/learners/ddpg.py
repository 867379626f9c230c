"""Deep deterministic policy gradient on the shared encoder (Lillicrap et al. 2016; §4.2.2).

Same stack as :mod:`lirl.learners.sac` — encoder, replay batch, one backward
pass, Polyak targets — differing only where the algorithms differ:

* a deterministic actor μ(s) ∈ (−1, 1)^d, explored by Gaussian or
  Ornstein–Uhlenbeck noise (:mod:`lirl.learners.ddpg_noise`);
* one critic, target y = r + γ Q̄(s′, μ̄(s′));
* L_Q = E[(Q(f, a) − y)²], L_μ = −E[Q(sg(f), μ(sg(f)))] with the critic frozen.
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lirl.learners.config import DDPGConfig, EncoderConfig
from lirl.learners.ddpg_noise import GaussianNoise, OrnsteinUhlenbeckNoise
from lirl.learners.divergence import raise_if_diverged
from lirl.learners.networks import DeterministicActor, EnsembleQ, polyak_update
from lirl.learners.observation_encoder import make_encoder, to_tensor
from lirl.learners.replay import Batch


class DDPG:
    name = "ddpg"

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        config: DDPGConfig | None = None,
        encoder_config: EncoderConfig | None = None,
        n_envs: int = 1,
        seed: int = 0,
        device: str | torch.device = "cpu",
    ) -> None:
        self.config = cfg = config or DDPGConfig()
        self.device = torch.device(device)
        self.encoder = make_encoder(observation_space, encoder_config or EncoderConfig())
        feat = int(self.encoder.feature_dim)
        self.critic = EnsembleQ(feat, action_dim, cfg.hidden, members=1)
        self.actor = DeterministicActor(feat, action_dim, cfg.hidden)
        self.online = nn.ModuleDict(
            {"encoder": self.encoder, "critic": self.critic, "actor": self.actor}
        )
        self.online.to(self.device)
        self.target = copy.deepcopy(self.online).requires_grad_(False)
        self.optimizer = torch.optim.Adam(
            [
                {
                    "params": [*self.encoder.parameters(), *self.critic.parameters()],
                    "lr": cfg.critic_learning_rate,
                },
                {"params": list(self.actor.parameters()), "lr": cfg.actor_learning_rate},
            ],
            fused=True,
        )
        rng = np.random.default_rng(seed)
        shape = (n_envs, action_dim)
        self.noise: GaussianNoise | OrnsteinUhlenbeckNoise = (
            GaussianNoise(shape, cfg.noise_std, rng)
            if cfg.noise == "gaussian"
            else OrnsteinUhlenbeckNoise(shape, cfg.noise_std, cfg.ou_theta, rng)
        )
        self.updates = 0

    @property
    def batch_size(self) -> int:
        return self.config.batch_size

    @torch.no_grad()
    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray:
        action = self.actor(self.encoder(to_tensor(obs, self.device))).cpu().numpy()
        if deterministic:
            return action
        noise = self.noise.sample()[: len(action)]
        return np.clip(action + noise, -1.0, 1.0).astype(np.float32)

    def reset_noise(self, env_mask: np.ndarray) -> None:
        self.noise.reset(env_mask)

    def losses(self, batch: Batch) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        features = self.encoder(batch.obs)
        with torch.no_grad():
            nf = self.target["encoder"](batch.next_obs)
            next_q = self.target["critic"](nf, self.target["actor"](nf))[0]
            discount = (
                torch.full_like(batch.reward, self.config.gamma)
                if batch.discount is None
                else batch.discount
            )
            y = batch.reward + discount * (1.0 - batch.terminated) * next_q
        q = self.critic(features, batch.action)[0]
        sq = (q - y).pow(2)
        critic_loss = (sq if batch.weight is None else sq * batch.weight).mean()
        detached = features.detach()
        actor_loss = -self.critic(detached, self.actor(detached), frozen=True)[0].mean()
        parts = {
            "loss/critic": critic_loss.detach(),
            "loss/actor": actor_loss.detach(),
            "q_mean": q.detach().mean(),
        }
        return critic_loss + actor_loss, parts

    def update(self, batch: Batch) -> dict[str, float]:
        total, parts = self.losses(batch)
        raise_if_diverged(total, "DDPG", self.updates)
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        self.optimizer.step()
        polyak_update(self.target, self.online, self.config.tau)
        self.updates += 1
        keys = list(parts)
        return dict(zip(keys, torch.stack([parts[k] for k in keys]).tolist(), strict=True))

    def state_dict(self) -> dict[str, Any]:
        return {
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "noise": self.noise.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.noise.load_state_dict(state["noise"])
        self.updates = int(state["updates"])
