"""Soft actor–critic on a shared encoder (paper §3.5; Haarnoja et al. 2018).

One update, on any :class:`~lirl.learners.replay.Batch` (from any sampler):

1. features f = E(o_t) — **one** encoder pass, trained by the critic and V losses;
   f̄′ = Ē(o_{t+1}) by the target encoder, no grad.
2. y = ``target_fn`` (default :func:`~lirl.learners.sac_targets.twin_q_target`).
3. L_Q = Σ_i E[(Q_θi(f, a_t) − y)²] (§3.5).
4. a ~ π_φ(·|sg(f)):  L_π = E[α log π(a) − min_i Q_θi(sg(f), a)] with the critics'
   weights frozen, so this loss moves the actor only (the ∇_φ J(π) of §3.5).
5. L_V = E[(V_ψ(f) − sg(min_i Q_θi − α log π))²] (§3.5).
6. L(α) = E[−α (log π + H_target)] (§3.5), α = exp(log α).
7. One backward pass of the sum, one optimiser step, Polyak targets.

The four losses touch disjoint parameters except the encoder (L_Q and L_V),
so summing them and taking one backward pass gives each network exactly its
own loss's gradient, at the cost of one autograd traversal instead of four.
"""

from __future__ import annotations

import copy
import math
from typing import Any, cast

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.divergence import raise_if_diverged
from lirl.learners.networks import EnsembleQ, TanhGaussianActor, ValueHead, polyak_update
from lirl.learners.observation_encoder import make_encoder, to_tensor
from lirl.learners.replay import Batch
from lirl.learners.sac_targets import TARGETS, TargetFn, TargetInputs


class SAC:
    """The networks, optimiser and update of SAC; no environment, no buffer."""

    name = "sac"

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        config: SACConfig | None = None,
        encoder_config: EncoderConfig | None = None,
        device: str | torch.device = "cpu",
        encoder: nn.Module | None = None,
    ) -> None:
        """``encoder`` replaces the default one (LIRL's augmented state s_t = [o; m; z]);
        it must expose ``feature_dim``."""
        self.config = config or SACConfig()
        self.device = torch.device(device)
        self.action_dim = action_dim
        cfg = self.config
        if encoder is None:
            encoder = make_encoder(observation_space, encoder_config or EncoderConfig())
        self.encoder: nn.Module = encoder
        feat = int(cast(int, self.encoder.feature_dim))
        self.actor = TanhGaussianActor(feat, action_dim, cfg.hidden, cfg.log_std_bounds)
        self.critic = EnsembleQ(
            feat, action_dim, cfg.hidden, members=2, layer_norm=cfg.critic_layer_norm
        )
        self.value = ValueHead(feat, cfg.hidden)
        self.online = nn.ModuleDict({"encoder": self.encoder, "critic": self.critic})
        self.online.add_module("value", self.value)
        self.target = copy.deepcopy(self.online).requires_grad_(False)
        self.target_encoder = cast(nn.Module, self.target["encoder"])
        self.target_critic = cast(EnsembleQ, self.target["critic"])
        self.target_value = cast(ValueHead, self.target["value"])
        self.log_alpha = nn.Parameter(torch.tensor(math.log(cfg.initial_alpha)))
        self.target_entropy = (
            float(-action_dim) if cfg.target_entropy is None else cfg.target_entropy
        )
        groups: list[dict[str, Any]] = [
            {"params": list(self.online.parameters()), "name": "critic"},
            {"params": list(self.actor.parameters()), "name": "actor"},
        ]
        if cfg.learn_alpha:
            groups.append({"params": [self.log_alpha], "name": "alpha"})
        # fused: one kernel per step for all parameters (CPU-supported since torch 2.4).
        self.optimizer = torch.optim.Adam(groups, lr=cfg.learning_rate, fused=True)
        self.target_fn: TargetFn = TARGETS[cfg.q_target]
        self.to(self.device)
        self.updates = 0
        # False: updates train the critic and V heads only; the encoder, the actor and α
        # stay, so the policy does not move (a critic warm-up, RunConfig.critic_warmup).
        # Their gradients stay None, so Adam skips them.
        self.learn_policy = True

    def to(self, device: torch.device) -> None:
        for m in (self.online, self.target, self.actor):
            m.to(device)

    @property
    def alpha(self) -> torch.Tensor:
        return self.log_alpha.detach().exp()

    @property
    def batch_size(self) -> int:
        return self.config.batch_size

    # -- acting ----------------------------------------------------------------------------
    @torch.no_grad()
    def act(self, obs: Any, deterministic: bool = False) -> np.ndarray:
        """Actions in [−1, 1]^d for a batch of numpy observations."""
        features = self.encoder(to_tensor(obs, self.device))
        if deterministic:
            action = self.actor.deterministic(features)
        else:
            action, _ = self.actor(features)
        return action.cpu().numpy()

    # -- learning --------------------------------------------------------------------------
    def losses(
        self, batch: Batch, target_fn: TargetFn | None = None
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The summed loss of one update and its parts (steps 1–6 of the module doc)."""
        alpha = self.alpha
        features = self.encoder(batch.obs)
        if not self.learn_policy:
            features = features.detach()  # the encoder is the policy's too: it stays
        with torch.no_grad():
            inputs = TargetInputs(
                batch=batch,
                next_features=self.target_encoder(batch.next_obs),
                actor=self.actor,
                target_critic=self.target_critic,
                value=self.value,
                target_value=self.target_value,
                alpha=alpha,
                gamma=self.config.gamma,
                target_encoder=self.target_encoder,
                features=features.detach(),
                critic=self.critic,
            )
            y = (target_fn or self.target_fn)(inputs)
        q = self.critic(features, batch.action)
        td = q - y
        weight = batch.weight
        sq = td.pow(2) if weight is None else td.pow(2) * weight
        critic_loss = sq.mean(dim=1).sum()

        detached = features.detach()
        action, log_prob = self.actor(detached)
        q_pi = self.critic(detached, action, frozen=True).min(dim=0).values
        actor_loss = (alpha * log_prob - q_pi).mean()
        v_target = (q_pi - alpha * log_prob).detach()
        value_loss = (self.value(features) - v_target).pow(2).mean()
        alpha_loss = -(self.log_alpha.exp() * (log_prob.detach() + self.target_entropy)).mean()
        total = critic_loss + value_loss
        if self.learn_policy:
            total = total + actor_loss
            if self.config.learn_alpha:
                total = total + alpha_loss
        parts = {
            "loss/critic": critic_loss.detach(),
            "loss/actor": actor_loss.detach(),
            "loss/value": value_loss.detach(),
            "loss/alpha": alpha_loss.detach(),
            "alpha": alpha,
            "entropy": -log_prob.detach().mean(),
            "q_mean": q.detach().mean(),
            "td_abs": td.detach().abs().mean(),
        }
        return total, parts

    def update(self, batch: Batch, target_fn: TargetFn | None = None) -> dict[str, float]:
        """One gradient step on ``batch``; raises :class:`DivergenceError` before a NaN step."""
        total, parts = self.losses(batch, target_fn)
        raise_if_diverged(
            total,
            "SAC",
            self.updates,
            lambda: (
                f"critic {parts['loss/critic'].item():.4g}, actor {parts['loss/actor'].item():.4g}"
            ),
        )
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        if self.config.grad_clip is not None:
            for group in self.optimizer.param_groups:
                nn.utils.clip_grad_norm_(group["params"], self.config.grad_clip)
        self.optimizer.step()
        polyak_update(self.target, self.online, self.config.tau)
        self.updates += 1
        keys = list(parts)
        values = torch.stack([parts[k].float() for k in keys]).tolist()
        return dict(zip(keys, values, strict=True))

    # -- state -----------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        return {
            "online": self.online.state_dict(),
            "target": self.target.state_dict(),
            "actor": self.actor.state_dict(),
            "log_alpha": self.log_alpha.detach().clone(),
            "optimizer": self.optimizer.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.online.load_state_dict(state["online"])
        self.target.load_state_dict(state["target"])
        self.actor.load_state_dict(state["actor"])
        with torch.no_grad():
            self.log_alpha.copy_(state["log_alpha"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.updates = int(state["updates"])

    def policy_modules(self) -> nn.ModuleDict:
        """What acting needs: the encoder and the actor."""
        return nn.ModuleDict({"encoder": self.encoder, "actor": self.actor})
