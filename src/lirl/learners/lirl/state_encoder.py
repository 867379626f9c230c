"""The state the policy and critics see: s_t = [φ(o_t); m_t; z_t, u_t] (paper §3.5, §3.2, §3.1).

SAC takes any encoder with a ``feature_dim``; LIRL hands it this one, so the
SAC update runs unchanged on the augmented state. Each part is optional:

* φ(o_t) — the observation encoder (:mod:`lirl.learners.observation_encoder`), always;
* m_t — MAER's memory read (:class:`~lirl.learners.lirl.maer_memory.AttentionMemory`; P m_t at
  ``lirl.memory_read_dim``), when MAER is on;
* z_t, u_t — LIM's latent (the posterior mean, no gradient: the ELBO trains it;
  standardised to unit norm with ``lim.latent_norm``) and its uncertainty estimate
  (§3.1: "uncertainty estimates from the world model are also included in S"), when a
  world model is given.

With neither, :func:`compose_encoder` returns φ itself: a LIRL agent with every
part off has exactly SAC's networks.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Generic, TypeVar, cast

import torch
import torch.nn.functional as F
from torch import nn

from lirl.learners.lirl.maer_memory import AttentionMemory
from lirl.learners.observation_encoder import Observation, scale_maps

if TYPE_CHECKING:
    from lirl.learners.lirl.lim_world_model import WorldModel

T = TypeVar("T")


class Shared(Generic[T]):
    """A reference that ``copy.deepcopy`` keeps and ``nn.Module`` does not register.

    The world model is trained by its own loss and read by the online and the
    target encoder alike; held through this, it is neither copied into the
    target networks nor added to SAC's optimiser.
    """

    def __init__(self, value: T) -> None:
        self.value = value

    def __deepcopy__(self, memo: dict[int, Any]) -> Shared[T]:
        return self


class AugmentedEncoder(nn.Module):
    """φ(o_t), then m_t and (z_t, u_t) where present, concatenated."""

    def __init__(
        self,
        base: nn.Module,
        memory: AttentionMemory | None = None,
        world_model: WorldModel | None = None,
    ) -> None:
        super().__init__()
        self.base = base
        self.memory = memory
        self.world_model = Shared(world_model)
        self.feature_dim = sum(width for _, width in state_blocks(self))

    def forward(self, obs: Observation) -> torch.Tensor:
        model = self.world_model.value
        if model is not None:
            assert isinstance(obs, dict)  # the world model reads maps
            obs = {**obs, "maps": scale_maps(obs["maps"])}  # once for both encoders
        features = self.base(obs)
        parts = [features]
        if self.memory is not None:
            parts.append(self.memory(features))
        if model is not None:
            with torch.no_grad():
                # One encoder pass for both: u_t is WorldModel.uncertainty, the posterior's
                # mean variance, taken from the same q_φ(z | o_t) as z_t.
                posterior = model.posterior(obs)
                parts += [_latent(posterior.mean, model), posterior.variance.mean(-1, keepdim=True)]
        return torch.cat(parts, dim=1) if len(parts) > 1 else features


def _latent(mean: torch.Tensor, model: WorldModel) -> torch.Tensor:
    """z_t as the state holds it: the posterior mean, or (``lim.latent_norm``) that mean
    standardised across its dimensions and scaled to unit norm."""
    if not model.config.latent_norm:
        return mean
    return F.layer_norm(mean, mean.shape[-1:]) / math.sqrt(mean.shape[-1])


def state_blocks(encoder: nn.Module) -> list[tuple[str, int]]:
    """The parts of ``encoder``'s output in order, each with its width: what a probe of the
    critic's input (benchmarks/state_input_scale.py) splits the state into; their sum is
    its ``feature_dim``."""
    if not isinstance(encoder, AugmentedEncoder):
        return [("φ", int(cast(int, encoder.feature_dim)))]
    blocks = [("φ", int(cast(int, encoder.base.feature_dim)))]
    if encoder.memory is not None:  # projected, or the raw read of configs saved before P
        blocks.append(
            ("P m" if encoder.memory.project is not None else "m", encoder.memory.read_dim)
        )
    model = encoder.world_model.value
    if model is not None:
        blocks += [("z", int(model.config.latent_dim)), ("u", 1)]
    return blocks


def compose_encoder(
    base: nn.Module, memory: AttentionMemory | None, world_model: WorldModel | None
) -> nn.Module:
    """φ alone when there is nothing to add, else :class:`AugmentedEncoder`."""
    if memory is None and world_model is None:
        return base
    return AugmentedEncoder(base, memory, world_model)
