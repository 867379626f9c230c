"""The K steps that follow a stored transition: MSPL's n-step returns and LIM's sequences.

Replay stores each observation once (slot ``i`` holds o_t, slot ``i + 1`` holds
o_{t+1}; :mod:`lirl.learners.replay`), so the steps after a sampled slot are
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

from lirl.learners.observation_encoder import Observation
from lirl.learners.replay import ReplayBuffer


@dataclass
class Window:
    """Up to ``horizon`` real steps after each of B sampled transitions.

    ``action``, ``reward`` and ``terminated`` hold the K steps from o_t on;
    ``length`` (1 ≤ L ≤ K) how many of them belong to the transition's own
    episode and are still stored. Entries past ``length`` are whatever the ring
    holds there: mask them, never use them.

    ``obs`` holds each distinct observation of o_{t+2} … o_{t+L} over all B rows
    once, shape (U, …), and ``index`` (B, K + 1) names the row of ``obs`` that is
    o_{t+k}. It is −1 for o_t and o_{t+1} (the batch's own ``obs`` and
    ``next_obs``, which SAC encodes anyway) and past L (never needed), so an
    n-step estimator encodes no observation twice and none it cannot use.
    """

    obs: Observation  # (U, ...)
    index: torch.Tensor  # (B, K + 1) int64, −1 where o_{t+k} is not in obs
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
    steps = (env[:, None], slots[:, :horizon])
    length = window_lengths(buffer, env, slot, horizon)
    k = np.arange(horizon + 1)
    needed = (k >= 2) & (k <= length[:, None])
    # One key per stored observation; np.unique gives each once and every row its place.
    keys, where = np.unique((env[:, None] * buffer.slots + slots)[needed], return_inverse=True)
    index = np.full(slots.shape, -1, dtype=np.int64)
    index[needed] = where

    def tensor(array: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(array)).to(device)

    stored = (keys // buffer.slots, keys % buffer.slots)
    obs = {name: tensor(v[stored]) for name, v in buffer.obs.items()}
    return Window(
        obs=obs if buffer.is_dict else obs[""],
        index=tensor(index),
        action=tensor(buffer.action[steps]),
        reward=tensor(buffer.reward[steps]),
        terminated=tensor(buffer.terminated[steps].astype(np.float32)),
        length=tensor(length.astype(np.int64)),
    )
