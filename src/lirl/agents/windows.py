"""The K steps that follow a stored transition: MSPL's n-step returns and LIM's sequences.

Replay stores each observation once (slot ``i`` holds o_t, slot ``i + 1`` holds
o_{t+1}; :mod:`lirl.agents.replay`), so the steps after a sampled slot are
simply the next slots of the same env's ring. A chain stops where the next
slot does not start a transition: that slot holds the final observation of a
finished episode (terminated or truncated) or the newest o_{t+1} at the ring's
head. Either way the stopping slot's observation is the true o_{t+L}, so an
n-step return can bootstrap from it (unless the episode terminated there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from lirl.agents.encoder import Observation
from lirl.agents.replay import ReplayBuffer


@dataclass
class Window:
    """Up to ``horizon`` real steps after each of B sampled transitions.

    ``obs`` holds o_t … o_{t+K}, shape (B, K + 1, …); ``action``, ``reward`` and
    ``terminated`` the K steps from o_t on; ``length`` (1 ≤ L ≤ K) how many of
    them belong to the transition's own episode and are still stored. Entries
    past ``length`` are whatever the ring holds there: mask them, never use them.
    """

    obs: Observation
    action: torch.Tensor  # (B, K, A)
    reward: torch.Tensor  # (B, K)
    terminated: torch.Tensor  # (B, K), 1.0 where o_{t+k+1} is terminal
    length: torch.Tensor  # (B,) int64

    @property
    def horizon(self) -> int:
        return int(self.reward.shape[1])

    def __len__(self) -> int:
        return int(self.reward.shape[0])


def window_lengths(
    buffer: ReplayBuffer, env: np.ndarray, slot: np.ndarray, horizon: int
) -> np.ndarray:
    """L per sampled transition: 1 + the number of following slots that continue its chain."""
    offsets = np.arange(1, horizon)
    following = (slot[:, None] + offsets) % buffer.slots
    continues = buffer.valid[env[:, None], following]
    return 1 + np.cumprod(continues, axis=1).sum(axis=1)


def gather_window(
    buffer: ReplayBuffer, env: np.ndarray, slot: np.ndarray, horizon: int, device: torch.device
) -> Window:
    """The :class:`Window` of ``horizon`` steps after each (env, slot) pair."""
    if horizon >= buffer.slots:
        raise ValueError(
            f"a window of {horizon} steps needs more than {buffer.slots} slots per env"
        )
    slots = (slot[:, None] + np.arange(horizon + 1)) % buffer.slots
    rows = env[:, None]
    steps = (rows, slots[:, :horizon])

    def tensor(array: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(array)).to(device)

    obs = {k: tensor(v[rows, slots]) for k, v in buffer.obs.items()}
    return Window(
        obs=obs if buffer.is_dict else obs[""],
        action=tensor(buffer.action[steps]),
        reward=tensor(buffer.reward[steps]),
        terminated=tensor(buffer.terminated[steps].astype(np.float32)),
        length=tensor(window_lengths(buffer, env, slot, horizon).astype(np.int64)),
    )


def flatten_steps(obs: Observation) -> Observation:
    """(B, T, …) observations → (B·T, …), for one encoder pass over every step."""
    if isinstance(obs, dict):
        return {k: v.flatten(0, 1) for k, v in obs.items()}
    return obs.flatten(0, 1)
