"""Heads that sit on the shared features: actors, twin critics, a value function.

Small MLPs. The twin critics of SAC (and DDPG's single critic) are one
:class:`EnsembleQ`, whose members are evaluated in one batched matmul per layer
instead of one call per network: same maths as separate networks, fewer and
larger kernels on a CPU.
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F


def mlp(sizes: tuple[int, ...] | list[int], *, last_activation: bool = False) -> nn.Sequential:
    """Linear layers with ReLU between them (and after the last if asked)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2 or last_activation:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class EnsembleQ(nn.Module):
    """``members`` independent Q(s, a) MLPs evaluated together; returns (members, B).

    ``layer_norm`` normalises every hidden layer (per member, no affine: RLPD,
    Ball et al. 2023), which keeps Q bounded on actions the data never took.
    """

    def __init__(
        self,
        feature_dim: int,
        action_dim: int,
        hidden: tuple[int, ...],
        members: int,
        layer_norm: bool = False,
    ):
        super().__init__()
        sizes = [feature_dim + action_dim, *hidden, 1]
        self.members = members
        self.layer_norm = layer_norm
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for a, b in zip(sizes[:-1], sizes[1:], strict=True):
            # Same initialisation as nn.Linear, per member.
            bound = 1.0 / math.sqrt(a)
            self.weights.append(nn.Parameter(torch.empty(members, a, b).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(members, 1, b).uniform_(-bound, bound)))

    def forward(
        self, features: torch.Tensor, action: torch.Tensor, *, frozen: bool = False
    ) -> torch.Tensor:
        """Q values, shape (members, B). ``frozen`` reads detached weights, so a loss on
        the output (the actor's) sends gradient to the inputs only."""
        x = torch.cat([features, action], dim=1)
        ws = [w.detach() if frozen else w for w in self.weights]
        bs = [b.detach() if frozen else b for b in self.biases]
        n = len(ws)
        w0, b0 = ws[0], bs[0]
        # First layer: the input is shared, so one (B, in) × (in, M·h) matmul.
        h = (x @ w0.permute(1, 0, 2).reshape(x.shape[1], -1)).view(x.shape[0], self.members, -1)
        h = h.transpose(0, 1) + b0
        for i in range(1, n):
            if self.layer_norm:
                h = F.layer_norm(h, h.shape[-1:])
            h = torch.baddbmm(bs[i], F.relu(h), ws[i])
        return h.squeeze(-1)


class TanhGaussianActor(nn.Module):
    """π(a|s) = tanh(N(μ(s), σ(s))) with its exact log-density (Haarnoja et al. 2018, App. C)."""

    def __init__(
        self,
        feature_dim: int,
        action_dim: int,
        hidden: tuple[int, ...],
        log_std_bounds: tuple[float, float] = (-20.0, 2.0),
    ) -> None:
        super().__init__()
        self.body = mlp([feature_dim, *hidden], last_activation=True)
        self.mean = nn.Linear(hidden[-1], action_dim)
        self.log_std = nn.Linear(hidden[-1], action_dim)
        self.log_std_bounds = log_std_bounds

    def distribution(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.body(features)
        log_std = self.log_std(h).clamp(*self.log_std_bounds)
        return self.mean(h), log_std

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """A reparameterised sample in (−1, 1) and its log-probability, shape (B,)."""
        mean, log_std = self.distribution(features)
        noise = torch.randn_like(mean)
        u = mean + noise * log_std.exp()
        return torch.tanh(u), squashed_gaussian_log_prob(u, noise, log_std)

    def deterministic(self, features: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.distribution(features)[0])


def squashed_gaussian_log_prob(
    u: torch.Tensor, noise: torch.Tensor, log_std: torch.Tensor
) -> torch.Tensor:
    """log π(tanh u) = log N(u) − Σ log(1 − tanh²u), the tanh Jacobian in a stable form.

    ``noise`` is (u − μ)/σ. log(1 − tanh²u) = 2(log 2 − u − softplus(−2u)).
    """
    gaussian = -0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)
    jacobian = 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
    return (gaussian - jacobian).sum(dim=-1)


class DeterministicActor(nn.Module):
    """μ(s) ∈ (−1, 1)^d (DDPG)."""

    def __init__(self, feature_dim: int, action_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.net = mlp([feature_dim, *hidden, action_dim])

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(features))


class ValueHead(nn.Module):
    """V(s): the state value of §3.5 (L_V) and of PPO's critic."""

    def __init__(self, feature_dim: int, hidden: tuple[int, ...]) -> None:
        super().__init__()
        self.net = mlp([feature_dim, *hidden, 1])

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features).squeeze(-1)


@torch.no_grad()
def polyak_update(target: nn.Module, online: nn.Module, tau: float) -> None:
    """θ̄ ← (1 − τ) θ̄ + τ θ, over all parameters, in one fused call."""
    t: list[torch.Tensor] = list(target.parameters())
    o: list[torch.Tensor] = list(online.parameters())
    torch._foreach_lerp_(t, o, tau)
