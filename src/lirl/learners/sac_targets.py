"""Bootstrap targets y for SAC's Q regression (paper §3.5, L_Q) — the piece MSPL replaces.

A target function gets a :class:`TargetInputs` (the batch, the target
encoder's features of o_{t+1}, the networks, α) and returns y, shape (B,).
All of them discount by ``batch.discount`` when a sampler supplies it (γ^n for
an n-step return already summed into ``batch.reward``), else by γ.

Each one-step target is r + γ·b(s′) for a *bootstrap* b, the state value its
SAC variant regresses towards (:data:`BOOTSTRAPS`). MSPL (:mod:`lirl.learners.lirl.mspl`)
uses the same b for V(s_{t+n}) and V(s_t), so its n = 1 return is exactly the
configured one-step target.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import torch
from torch import nn

from lirl.learners.networks import EnsembleQ, TanhGaussianActor, ValueHead
from lirl.learners.replay import Batch


@dataclass
class TargetInputs:
    batch: Batch
    next_features: torch.Tensor  # target encoder on o_{t+1}, no grad
    actor: TanhGaussianActor
    target_critic: EnsembleQ
    value: ValueHead
    target_value: ValueHead
    alpha: torch.Tensor  # detached
    gamma: float
    target_encoder: nn.Module | None = None  # for targets that encode more than o_{t+1} (MSPL)
    features: torch.Tensor | None = None  # the online encoder on o_t, detached (MSPL's V(s_t))
    critic: EnsembleQ | None = None  # the online critic (MSPL's V(s_t))

    def online(self) -> TargetInputs:
        """These inputs with the online critic and V in the target ones' places, so a
        bootstrap b gives its online counterpart (MSPL's V(s_t))."""
        if self.critic is None:
            raise ValueError("the online value of s_t needs the online critic")
        return replace(self, target_critic=self.critic, target_value=self.value)

    def discount(self) -> torch.Tensor:
        d = self.batch.discount
        base = torch.full_like(self.batch.reward, self.gamma) if d is None else d
        return base * (1.0 - self.batch.terminated)


TargetFn = Callable[[TargetInputs], torch.Tensor]
Bootstrap = Callable[[TargetInputs, torch.Tensor], torch.Tensor]  # (inputs, features) → b(s)


def soft_q_value(x: TargetInputs, features: torch.Tensor) -> torch.Tensor:
    """min_i Q̄_i(s, a′) − α log π(a′|s), a′ ~ π(·|s): the soft state value of SAC v2."""
    action, log_prob = x.actor(features)
    q = x.target_critic(features, action).min(dim=0).values
    return q - x.alpha * log_prob


def target_state_value(x: TargetInputs, features: torch.Tensor) -> torch.Tensor:
    """V̄_ψ(s): V already holds the entropy (SAC v1)."""
    return x.target_value(features)


def paper_state_value(x: TargetInputs, features: torch.Tensor) -> torch.Tensor:
    """V_ψ(s) − α log π(a′|s): §3.5's bootstrap as printed."""
    _, log_prob = x.actor(features)
    return x.value(features) - x.alpha * log_prob


def one_step(x: TargetInputs, bootstrap: Bootstrap) -> torch.Tensor:
    """y = r + γ b(s′) (no bootstrap where s′ is terminal)."""
    return x.batch.reward + x.discount() * bootstrap(x, x.next_features)


def twin_q_target(x: TargetInputs) -> torch.Tensor:
    """y = r + γ (min_i Q̄_i(s′, a′) − α log π(a′|s′)), a′ ~ π(·|s′) (SAC v2; SB3's SAC)."""
    return one_step(x, soft_q_value)


def value_target(x: TargetInputs) -> torch.Tensor:
    """y = r + γ V̄_ψ(s′) (SAC v1, Haarnoja et al. 2018a, eq. 8): V already holds the entropy."""
    return one_step(x, target_state_value)


def paper_target(x: TargetInputs) -> torch.Tensor:
    """y = r + γ (V_ψ(s′) − α log π(a′|s′)): §3.5's L_Q as printed.

    Since L_V trains V_ψ towards min Q − α log π, this counts the entropy bonus
    of s′ twice; it is offered to reproduce the paper, not as the default.
    """
    return one_step(x, paper_state_value)


TARGETS: dict[str, TargetFn] = {
    "twin_q": twin_q_target,
    "value": value_target,
    "paper": paper_target,
}
BOOTSTRAPS: dict[str, Bootstrap] = {
    "twin_q": soft_q_value,
    "value": target_state_value,
    "paper": paper_state_value,
}
