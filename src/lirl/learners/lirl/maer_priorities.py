"""MAER's prioritised sampling: coverage efficiency as priority, mixed with uniform (§3.2).

Algorithm 1, lines 8 and 12, as this module does them:

1. (line 8, store) each new transition i gets the raw priority
   q_i = (ΔC_i/Δt_i + ε)^α, ΔC/Δt from the env's ``info["coverage_rate"]``
   (newly covered m² per simulated second); ε = 1e-5, α = 0.6. The slot after
   it (o_{t+1}, not a transition) gets q = 0. q lives in the leaves of a sum
   tree (:mod:`lirl.learners.lirl.sum_tree`), one leaf per replay slot, so the
   buffer itself stores nothing extra and a FIFO overwrite replaces the leaf.
2. (line 12, sample) P(i) = β·q_i/Σ_j q_j + (1 − β)/N, β = 0.7: each draw is
   prioritised with probability β (one O(log N) tree descent) and uniform over
   the N stored transitions otherwise.
3. Importance weights w_i = (N·P(i))^−b / max_j w_j are returned only when
   ``importance_exponent`` b > 0. The default is b = 0, no correction: the
   paper's priority is a fixed task prior (how much an experience covered), not
   PER's TD error, and §3.2 means it to shift what is learned ("experiences
   leading to efficient coverage are more likely to be sampled, allowing the
   agent to learn more effectively from successful strategies"); full
   correction would undo exactly that in expectation.

On an env whose ``info`` has no ``coverage_rate`` (Pendulum) every q_i is ε^α:
the prioritised part is uniform and MAER's sampling reduces to SAC's.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from lirl.learners.lirl.config import LirlConfig
from lirl.learners.lirl.sum_tree import find, rebuild, set_leaves, tree_leaves
from lirl.learners.replay import ReplayBuffer, UniformSampler


def info_values(infos: dict[str, Any], key: str, done: np.ndarray, default: float) -> np.ndarray:
    """``infos[key]`` per env as float64, the episode's last step where ``done``.

    With same-step autoreset a finished env's ``infos`` are its reset's; the
    step that finished it is in ``infos["final_info"]``.
    """
    n = done.shape[0]
    values = np.asarray(infos.get(key, np.full(n, default)), dtype=np.float64).copy()
    final = infos.get("final_info", {})
    if done.any() and key in final:
        values[done] = np.asarray(final[key], dtype=np.float64)[done]
    return values


class PrioritizedReplay:
    """Coverage-efficiency priorities of every replay slot and the mixed sampling over them."""

    def __init__(self, n_envs: int, slots: int, config: LirlConfig) -> None:
        self.n_envs, self.slots = n_envs, slots
        self.alpha = config.priority_exponent
        self.epsilon = config.priority_epsilon
        self.mix = config.priority_mix
        self.importance = config.importance_exponent
        self.tree = np.zeros(2 * tree_leaves(n_envs * slots), dtype=np.float64)

    def priority(self, efficiency: np.ndarray) -> np.ndarray:
        """q = (ΔC/Δt + ε)^α (a negative rate, impossible in the coverage world, counts as 0)."""
        return (np.maximum(efficiency, 0.0) + self.epsilon) ** self.alpha

    def record(self, written: np.ndarray, efficiency: np.ndarray) -> None:
        """Algorithm 1 line 8: env e's transition went to slot ``written[e]``."""
        envs = np.arange(self.n_envs)
        slot = envs * self.slots + written
        successor = envs * self.slots + (written + 1) % self.slots
        index = np.concatenate([successor, slot]).astype(np.int64)
        value = np.concatenate([np.zeros(self.n_envs), self.priority(efficiency)])
        set_leaves(self.tree, index, value)

    @property
    def leaves(self) -> np.ndarray:
        """q per slot, shape (n_envs, slots) (a view)."""
        half = self.tree.shape[0] // 2
        return self.tree[half : half + self.n_envs * self.slots].reshape(self.n_envs, self.slots)

    def probabilities(self, buffer: ReplayBuffer, env: np.ndarray, slot: np.ndarray) -> np.ndarray:
        """P(i) = β q_i / Σ q + (1 − β) / N of the given transitions."""
        return self.mix * self.leaves[env, slot] / self.tree[1] + (1.0 - self.mix) / len(buffer)

    def indices(
        self, buffer: ReplayBuffer, count: int, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """``count`` (env, slot) draws from P(i), prioritised ones first."""
        if (buffer.n_envs, buffer.slots) != (self.n_envs, self.slots):
            raise ValueError(
                f"priorities are for {self.n_envs}×{self.slots} slots, "
                f"the buffer has {buffer.n_envs}×{buffer.slots}"
            )
        if self.tree[1] <= 0.0:
            raise ValueError("no priorities recorded: call record() after each buffer.add")
        prioritised = int(rng.binomial(count, self.mix))
        found = np.empty(prioritised, dtype=np.int64)
        find(self.tree, rng.random(prioritised) * self.tree[1], found)
        env_u, slot_u = UniformSampler(rng).indices(buffer, count - prioritised)
        env = np.concatenate([found // self.slots, env_u])
        slot = np.concatenate([found % self.slots, slot_u])
        return env, slot

    def weights(self, buffer: ReplayBuffer, env: np.ndarray, slot: np.ndarray) -> np.ndarray | None:
        """Importance weights (N·P(i))^−b / max, or None when b = 0."""
        if self.importance == 0.0:
            return None
        w = (len(buffer) * self.probabilities(buffer, env, slot)) ** -self.importance
        return (w / w.max()).astype(np.float32)

    def sample(
        self, buffer: ReplayBuffer, count: int, rng: np.random.Generator, device: torch.device
    ) -> tuple[np.ndarray, np.ndarray, torch.Tensor | None]:
        """Indices and (optional) importance weights of one batch's real rows."""
        env, slot = self.indices(buffer, count, rng)
        w = self.weights(buffer, env, slot)
        return env, slot, None if w is None else torch.from_numpy(w).to(device)

    # -- state for checkpoints: the leaves; the inner sums are rebuilt bit-for-bit ---------
    def state_dict(self) -> dict[str, torch.Tensor]:
        return {"leaves": torch.from_numpy(self.leaves.copy())}

    def load_state_dict(self, state: dict[str, torch.Tensor]) -> None:
        leaves = state["leaves"].numpy()
        if leaves.shape != (self.n_envs, self.slots):
            raise ValueError(
                f"saved priorities are {tuple(leaves.shape)}, expected {(self.n_envs, self.slots)}"
            )
        self.tree[:] = 0.0
        self.leaves[...] = leaves
        rebuild(self.tree)
