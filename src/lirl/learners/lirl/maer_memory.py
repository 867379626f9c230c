"""MAER's attention memory (paper §3.2): K entries from critical decision points, read by attention.

Algorithm 1, line 9 (update memory M) and line 14 (retrieve relevant memories):

1. *What is written.* Entry M_i = [thumbnail(o_t); a_t; r_t; collided]: the
   maps average-pooled to ``memory_pool``² cells per channel (scaled to [0, 1])
   and the lidar, or a flat observation as it is, then the action, the reward
   and whether the step collided. Raw values, not encoder features, so an
   entry does not go stale as the encoder learns.
2. *When.* A step is a critical decision point when the robot collided (a
   "suboptimal path that needs improvement") or its coverage efficiency
   ΔC/Δt is at least ``memory_write_ratio`` × its running mean (a "successful
   exploration"; both §3.2). The K slots are a FIFO ring.
3. *Read.* m_t = Σ_i w_i M_i with w = softmax_i(f(φ(o_t))ᵀ g(M_i)), f and g
   MLPs, φ(o_t) the encoder's features of o_t; the dot product is unscaled, as
   printed. Empty slots are masked out; an empty memory reads as zeros. f and
   g are trained like the encoder, by the critic and value losses through
   s_t = [φ(o_t); m_t; …] (:mod:`lirl.learners.lirl.state_encoder`).
4. *Width.* With ``read_dim`` set, the state holds P m_t = Σ_i w_i P M_i, a
   learned linear projection (no bias, so an empty memory still reads zeros),
   applied to the K entries rather than to the B reads. The paper fixes
   neither the entry nor its width in s_t; the raw entry (D = 228 on office
   maps) was 44 % of the inputs of every actor and critic layer, so every
   SAC and MSPL bootstrap pass paid for it (docs/paper-notes.md, MAER 12).

The bank of entries is knowledge, not a parameter: the target networks'
deep copy shares it with the online networks (:meth:`MemoryBank.__deepcopy__`),
so both read the same memory, and a checkpoint saves it with the agent.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from lirl.learners.networks import mlp
from lirl.learners.observation_encoder import Observation, to_tensor


def observation_summary(obs: Observation, pool: int) -> torch.Tensor:
    """The part of o_t an entry keeps, (B, S) float: map thumbnails + lidar, or the flat obs."""
    if isinstance(obs, dict):
        parts = [v.float().flatten(1) for k, v in sorted(obs.items()) if k != "maps"]
        if "maps" in obs:
            thumb = F.adaptive_avg_pool2d(obs["maps"].float() * (1.0 / 255.0), pool)
            parts.insert(0, thumb.flatten(1))
        return torch.cat(parts, dim=1)
    return obs.float().flatten(1)


def entry_size(space: gym.Space[Any], action_dim: int, pool: int) -> int:
    """D, the length of one memory entry for this observation space."""
    sample = (
        {k: v[None] for k, v in space.sample().items()}
        if isinstance(space, gym.spaces.Dict)
        else space.sample()[None]
    )
    return int(observation_summary(to_tensor(sample), pool).shape[1]) + action_dim + 2


class MemoryBank:
    """K entries of size D in a FIFO ring, shared (not copied) by online and target networks."""

    def __init__(self, size: int, entry_dim: int, device: torch.device | str = "cpu") -> None:
        self.entries = torch.zeros(size, entry_dim, device=device)
        self.count = 0  # entries ever written (the ring holds min(count, K))

    @property
    def size(self) -> int:
        return int(self.entries.shape[0])

    def mask(self) -> torch.Tensor:
        """True for slots holding an entry."""
        return torch.arange(self.size, device=self.entries.device) < min(self.count, self.size)

    def read_mask(self) -> torch.Tensor | None:
        """:meth:`mask` while the ring is filling; None once every slot holds an entry
        (the common case, decided from the host-side count: no device sync)."""
        return self.mask() if self.count < self.size else None

    def write(self, rows: torch.Tensor) -> None:
        rows = rows[-self.size :]
        at = (self.count + torch.arange(rows.shape[0])) % self.size
        self.entries[at.to(self.entries.device)] = rows
        self.count += int(rows.shape[0])

    def __deepcopy__(self, memo: dict[int, Any]) -> MemoryBank:
        return self  # the target encoder reads the same memory

    def state_dict(self) -> dict[str, Any]:
        return {"entries": self.entries.clone(), "count": self.count}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if state["entries"].shape != self.entries.shape:
            raise ValueError(
                f"saved memory is {tuple(state['entries'].shape)}, "
                f"expected {tuple(self.entries.shape)}"
            )
        self.entries.copy_(state["entries"])
        self.count = int(state["count"])


def attend(
    query: torch.Tensor, keys: torch.Tensor, values: torch.Tensor, mask: torch.Tensor | None
) -> tuple[torch.Tensor, torch.Tensor]:
    """m = Σ_i w_i values_i, w = softmax over the keys ``mask`` keeps (None: all) of
    queryᵀ key_i. The mask must keep at least one key (an empty memory is the caller's)."""
    scores = query @ keys.T
    if mask is not None:
        scores = scores.masked_fill(~mask, float("-inf"))
    weights = torch.softmax(scores, dim=1)
    return weights @ values, weights


class AttentionMemory(nn.Module):
    """f(φ(o_t)) against g(M_i): the memory read m_t, shape (B, read_dim) (D when unset)."""

    def __init__(
        self,
        feature_dim: int,
        bank: MemoryBank,
        hidden: int,
        embed: int,
        read_dim: int | None = None,
    ) -> None:
        super().__init__()
        self.bank = bank
        entry_dim = int(bank.entries.shape[1])
        self.f = mlp([feature_dim, hidden, embed])
        self.g = mlp([entry_dim, hidden, embed])
        # P of step 4; None reads the raw entries (configs saved before it existed).
        self.project = None if read_dim is None else nn.Linear(entry_dim, read_dim, bias=False)
        self.read_dim = entry_dim if read_dim is None else read_dim

    def read(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(m_t, w) for a batch of encoder features."""
        if self.bank.count == 0:  # an empty memory reads as zeros (a host-side check)
            weights = features.new_zeros(features.shape[0], self.bank.size)
            return features.new_zeros(features.shape[0], self.read_dim), weights
        entries = self.bank.entries
        values = entries if self.project is None else self.project(entries)
        return attend(self.f(features), self.g(entries), values, self.bank.read_mask())

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.read(features)[0]


class MemoryWriter:
    """Chooses the critical decision points and writes their entries (step 2 of the module doc)."""

    def __init__(self, bank: MemoryBank, pool: int, ratio: float, rate: float) -> None:
        self.bank, self.pool, self.ratio, self.rate = bank, pool, ratio, rate
        self.mean_efficiency = 0.0

    def critical(self, efficiency: np.ndarray, collided: np.ndarray) -> np.ndarray:
        """Which of this step's transitions to write; then the running mean moves."""
        bar = self.ratio * self.mean_efficiency
        chosen = (collided > 0) | ((efficiency > 0) & (efficiency >= bar))
        self.mean_efficiency += self.rate * (float(efficiency.mean()) - self.mean_efficiency)
        return np.asarray(chosen, dtype=np.bool_)

    def observe(
        self,
        obs: Any,
        action: np.ndarray,
        reward: np.ndarray,
        efficiency: np.ndarray,
        collided: np.ndarray,
    ) -> int:
        """Write this step's critical transitions; returns how many were written."""
        chosen = self.critical(efficiency, collided)
        if not chosen.any():
            return 0
        picked = (
            {k: np.asarray(v)[chosen] for k, v in obs.items()}
            if isinstance(obs, dict)
            else np.asarray(obs)[chosen]
        )
        device = self.bank.entries.device
        rows = torch.cat(
            [
                observation_summary(to_tensor(picked, device), self.pool),
                torch.as_tensor(action[chosen], dtype=torch.float32, device=device),
                torch.as_tensor(
                    np.stack([reward[chosen], collided[chosen]], axis=1),
                    dtype=torch.float32,
                    device=device,
                ),
            ],
            dim=1,
        )
        self.bank.write(rows)
        return int(chosen.sum())

    def state_dict(self) -> dict[str, Any]:
        return {"bank": self.bank.state_dict(), "mean_efficiency": self.mean_efficiency}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.bank.load_state_dict(state["bank"])
        self.mean_efficiency = float(state["mean_efficiency"])
