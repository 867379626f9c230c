"""Replay storage: each observation stored once, in its own dtype (paper §3.2, §4.2).

Transitions (o_t, a_t, r_t, o_{t+1}) are kept per environment as a ring of
observation slots. Slot ``i`` holds o_t, the action, reward and termination
of the step taken from it, and o_{t+1} is slot ``i + 1`` — no second copy of
the (uint8, 12×32×32) maps. When an episode ends, its final observation takes
the next slot, which is marked as not starting a transition, and the reset
observation starts after it; one wasted slot per episode.

Storage and sampling are separate: :class:`ReplayBuffer` stores and gathers
by index, a sampler (:class:`UniformSampler` here, MAER's
:class:`~lirl.agents.maer.PrioritizedReplay`) chooses the indices. A
:class:`Batch` carries its indices, optional importance weights and an
optional :class:`~lirl.agents.windows.Window` of the steps that follow, so a
prioritised replay can keep per-experience state and a return estimator
(MSPL) can read the next K rewards and observations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import gymnasium as gym
import numpy as np
import torch

from lirl.agents.encoder import Observation

if TYPE_CHECKING:
    from lirl.agents.windows import Window


@dataclass
class Batch:
    """A training batch of transitions, as tensors.

    ``weight`` is None for uniform sampling; ``env_index`` / ``slot`` name
    where each transition lives, so a replay can update its priorities and a
    return estimator (MSPL) can read the steps that follow.
    """

    obs: Observation
    action: torch.Tensor
    reward: torch.Tensor
    next_obs: Observation
    terminated: torch.Tensor  # 1.0 where o_{t+1} is terminal (no bootstrap)
    env_index: np.ndarray
    slot: np.ndarray
    weight: torch.Tensor | None = None
    discount: torch.Tensor | None = None  # γ^n per sample for n-step targets; None: γ
    window: Window | None = None  # the K steps after each of the first len(window) rows

    def __len__(self) -> int:
        return int(self.action.shape[0])


def _obs_spaces(space: gym.Space[Any]) -> dict[str, gym.spaces.Box]:
    if isinstance(space, gym.spaces.Dict):
        out = {}
        for key, sub in space.spaces.items():
            if not isinstance(sub, gym.spaces.Box):
                raise ValueError(f"observation key {key!r} must be a Box, got {sub}")
            out[key] = sub
        return out
    if isinstance(space, gym.spaces.Box):
        return {"": space}
    raise ValueError(f"replay supports Box and Dict-of-Box observations, got {space}")


def replay_slots(capacity: int, n_envs: int) -> int:
    """Slots per env of a buffer of ``capacity`` (per-slot state elsewhere is sized by it)."""
    return math.ceil(capacity / n_envs)


class ReplayBuffer:
    """Ring buffer of transitions for ``n_envs`` lock-stepped environments."""

    def __init__(
        self,
        observation_space: gym.Space[Any],
        action_dim: int,
        capacity: int = 100_000,
        n_envs: int = 1,
    ) -> None:
        if capacity < 2 * n_envs:
            raise ValueError(f"capacity {capacity} must hold at least two slots per env")
        self.n_envs = n_envs
        self.slots = replay_slots(capacity, n_envs)
        self._spaces = _obs_spaces(observation_space)
        self.is_dict = isinstance(observation_space, gym.spaces.Dict)
        shape = (n_envs, self.slots)
        self.obs = {
            k: np.zeros(shape + tuple(s.shape), dtype=s.dtype) for k, s in self._spaces.items()
        }
        self.action = np.zeros((*shape, action_dim), dtype=np.float32)
        self.reward = np.zeros(shape, dtype=np.float32)
        self.terminated = np.zeros(shape, dtype=np.bool_)
        self.valid = np.zeros(shape, dtype=np.bool_)  # slot starts a stored transition
        self.head = np.zeros(n_envs, dtype=np.int64)  # next slot to write, per env
        self.filled = np.zeros(n_envs, dtype=np.int64)  # slots ever written, ≤ slots
        self.added = 0

    def __len__(self) -> int:
        return int(self.valid.sum())

    @property
    def nbytes(self) -> int:
        arrays = [*self.obs.values(), self.action, self.reward, self.terminated, self.valid]
        return int(sum(a.nbytes for a in arrays))

    def bytes_per_transition(self) -> int:
        """Bytes one stored slot costs (observation once, action, reward, flags)."""
        return self.nbytes // (self.n_envs * self.slots)

    def _write_obs(self, env: int, slot: int, obs: Any, i: int | None) -> None:
        for k, store in self.obs.items():
            value = obs[k] if self.is_dict else obs
            store[env, slot] = value if i is None else value[i]

    def add(
        self,
        obs: Any,
        action: np.ndarray,
        reward: np.ndarray,
        next_obs: Any,
        terminated: np.ndarray,
        done: np.ndarray,
    ) -> np.ndarray:
        """Store one step of every env. ``next_obs`` is the true o_{t+1} (the final
        observation where ``done``), not the reset observation of a new episode.

        Returns the slot each env's transition went to (slot + 1, holding o_{t+1},
        is now invalid), so per-slot state kept elsewhere (priorities) can follow."""
        written = self.head.copy()
        for e in range(self.n_envs):
            slot = int(self.head[e])
            nxt = (slot + 1) % self.slots
            self._write_obs(e, slot, obs, e)
            self.action[e, slot] = action[e]
            self.reward[e, slot] = reward[e]
            self.terminated[e, slot] = terminated[e]
            self.valid[e, slot] = True
            self._write_obs(e, nxt, next_obs, e)
            self.valid[e, nxt] = False  # its old transition lost its o_t
            step = 2 if done[e] else 1
            self.head[e] = (slot + step) % self.slots
            self.filled[e] = min(self.slots, max(int(self.filled[e]), slot + 2))
        self.added += self.n_envs
        return written

    def gather(self, env_index: np.ndarray, slot: np.ndarray, device: torch.device) -> Batch:
        nxt = (slot + 1) % self.slots

        def pick(at: np.ndarray) -> Observation:
            out = {k: torch.from_numpy(v[env_index, at]).to(device) for k, v in self.obs.items()}
            return out if self.is_dict else out[""]

        return Batch(
            obs=pick(slot),
            action=torch.from_numpy(self.action[env_index, slot]).to(device),
            reward=torch.from_numpy(self.reward[env_index, slot]).to(device),
            next_obs=pick(nxt),
            terminated=torch.from_numpy(self.terminated[env_index, slot].astype(np.float32)).to(
                device
            ),
            env_index=env_index,
            slot=slot,
        )

    # -- state for checkpoints ------------------------------------------------------------
    def state_arrays(self) -> dict[str, np.ndarray]:
        """The written part of the ring (slots ``[0, max filled)``) and the counters."""
        n = int(self.filled.max())
        arrays: dict[str, np.ndarray] = {f"obs/{k}": v[:, :n] for k, v in self.obs.items()}
        arrays.update(
            action=self.action[:, :n],
            reward=self.reward[:, :n],
            terminated=self.terminated[:, :n],
            valid=self.valid[:, :n],
            head=self.head,
            filled=self.filled,
            added=np.asarray(self.added, dtype=np.int64),
        )
        return arrays

    def load_state_arrays(self, arrays: Mapping[str, np.ndarray]) -> None:
        for k in self.obs:
            self._copy(self.obs[k], arrays[f"obs/{k}"], f"obs/{k}")
        for name in ("action", "reward", "terminated", "valid"):
            self._copy(getattr(self, name), arrays[name], name)
        for name in ("head", "filled"):
            self._copy(getattr(self, name), arrays[name], name, prefix=False)
        self.added = int(arrays["added"])

    @staticmethod
    def _copy(dst: np.ndarray, src: np.ndarray, name: str, prefix: bool = True) -> None:
        ok = src.dtype == dst.dtype and (
            src.shape[:1] + src.shape[2:] == dst.shape[:1] + dst.shape[2:]
            and src.shape[1] <= dst.shape[1]
            if prefix
            else src.shape == dst.shape
        )
        if not ok:
            raise ValueError(
                f"replay array {name!r} is {src.dtype}{src.shape}, expected {dst.dtype}{dst.shape}"
            )
        if prefix:
            dst[:, : src.shape[1]] = src
            dst[:, src.shape[1] :] = 0
        else:
            dst[...] = src


class Sampler(Protocol):
    """Chooses which stored transitions make a batch (uniform here; MAER's p_i in maer.py)."""

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch: ...


class UniformSampler:
    """Every stored transition equally likely (the SAC baseline's replay)."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def indices(self, buffer: ReplayBuffer, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``count`` (env, slot) pairs, each stored transition with probability 1/len(buffer).

        Slots are drawn over ``[0, max filled)`` for every env (not each env's own
        ``filled``), so envs whose rings filled at different rates stay equally likely.
        """
        if len(buffer) == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        env_parts: list[np.ndarray] = []
        slot_parts: list[np.ndarray] = []
        need = count
        top = int(buffer.filled.max())
        # Invalid slots (one per episode end, one per env head) are rare: rejection is cheap.
        while need > 0:
            n = need + need // 8 + 4
            env = self.rng.integers(0, buffer.n_envs, size=n)
            slot = (self.rng.random(n) * top).astype(np.int64)
            keep = buffer.valid[env, slot]
            env_parts.append(env[keep][:need])
            slot_parts.append(slot[keep][:need])
            need -= len(env_parts[-1])
        return np.concatenate(env_parts), np.concatenate(slot_parts)

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch:
        return buffer.gather(*self.indices(buffer, batch_size), device)
