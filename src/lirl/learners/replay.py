"""Replay storage: each observation stored once, in its own dtype (paper §3.2, §4.2).

Transitions (o_t, a_t, r_t, o_{t+1}) are kept per environment as a ring of
observation slots. Slot ``i`` holds o_t, the action, reward and termination
of the step taken from it, and o_{t+1} is slot ``i + 1`` — no second copy of
the (uint8, 12×32×32) maps. When an episode ends, its final observation takes
the next slot, which is marked as not starting a transition, and the reset
observation starts after it; one wasted slot per episode.

Storage and sampling are separate: :class:`ReplayBuffer` stores and gathers
by index, a sampler (:class:`UniformSampler` here, MAER's
:class:`~lirl.learners.lirl.maer_priorities.PrioritizedReplay`) chooses the indices. A
:class:`Batch` carries its indices, optional importance weights and an
optional :class:`~lirl.learners.replay_windows.Window` of the steps that follow, so a
prioritised replay can keep per-experience state and a return estimator
(MSPL) can read the next K rewards and observations.

The world model of LIM (§3.3) learns from *sequences*: :class:`SequenceSampler`
draws contiguous windows of one env's slots. A window is usable exactly when
every slot in it starts a stored transition: the slot after an episode's last
transition holds its final observation and is not valid, and either the slot at
an env's write head or the one before it is not valid, so no valid window
crosses an episode end or runs from new data into old.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import gymnasium as gym
import numpy as np
import torch

from lirl.learners.observation_encoder import Observation

if TYPE_CHECKING:
    from lirl.learners.replay_windows import Window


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
    sequences: SequenceBatch | None = None  # the world model's training windows (LIM)

    def __len__(self) -> int:
        return int(self.action.shape[0])


@dataclass
class SequenceBatch:
    """``L`` consecutive transitions of one episode per row: o_0..o_L and a, r, done of 0..L−1.

    Observations are (B, L + 1, ...), the rest (B, L, ...); only the last
    transition of a row can be terminal, since windows end at episode ends.
    """

    obs: Observation
    action: torch.Tensor
    reward: torch.Tensor
    terminated: torch.Tensor
    env_index: np.ndarray
    start: np.ndarray

    @property
    def length(self) -> int:
        return int(self.action.shape[1])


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

    def truncate_pending(self) -> np.ndarray:
        """End every env's open episode as a truncation (done, not terminated).

        After a step that did not end the episode, slot ``head`` holds o_{t+1} of
        the transition at ``head − 1``, waiting to become the next o_t. When the
        envs are reset instead (a resume), that wait is over: ``head`` moves past
        the slot as ``add`` does for a finished episode, so the reset observation
        never overwrites o_{t+1}. Returns the mask of envs that had one pending.
        """
        before = (self.head - 1) % self.slots
        pending = self.valid[np.arange(self.n_envs), before]
        self.head[pending] = (self.head[pending] + 1) % self.slots
        return pending

    def gather(self, env_index: np.ndarray, slot: np.ndarray, device: torch.device) -> Batch:
        nxt = (slot + 1) % self.slots

        def pick(at: np.ndarray) -> Observation:
            out = {k: _to_device(v[env_index, at], device) for k, v in self.obs.items()}
            return out if self.is_dict else out[""]

        return Batch(
            obs=pick(slot),
            action=_to_device(self.action[env_index, slot], device),
            reward=_to_device(self.reward[env_index, slot], device),
            next_obs=pick(nxt),
            terminated=_to_device(self.terminated[env_index, slot].astype(np.float32), device),
            env_index=env_index,
            slot=slot,
        )

    def window_starts(self, length: int) -> tuple[np.ndarray, np.ndarray]:
        """(env, slot) of every window of ``length`` valid consecutive slots (ring order)."""
        if length < 1:
            raise ValueError(f"sequence length must be positive, got {length}")
        envs: list[np.ndarray] = []
        slots: list[np.ndarray] = []
        for e in range(self.n_envs):
            filled = int(self.filled[e])
            valid = self.valid[e, :filled]
            if filled == self.slots:  # wrapped: windows may run past the end of the array
                valid = np.concatenate([valid, valid[: length - 1]])
            runs = np.concatenate([[0], np.cumsum(valid, dtype=np.int64)])
            ok = np.flatnonzero(runs[length:] - runs[:-length] == length)
            envs.append(np.full(len(ok), e, dtype=np.int64))
            slots.append(ok)
        return np.concatenate(envs), np.concatenate(slots)

    def gather_sequences(
        self, env_index: np.ndarray, start: np.ndarray, length: int, device: torch.device
    ) -> SequenceBatch:
        """The ``length`` transitions from each (env, start): starts from :meth:`window_starts`."""
        steps = (start[:, None] + np.arange(length + 1)) % self.slots  # (B, L + 1)
        rows = env_index[:, None]
        obs = {k: torch.from_numpy(v[rows, steps]).to(device) for k, v in self.obs.items()}
        at = rows, steps[:, :length]
        return SequenceBatch(
            obs=obs if self.is_dict else obs[""],
            action=torch.from_numpy(self.action[at]).to(device),
            reward=torch.from_numpy(self.reward[at]).to(device),
            terminated=torch.from_numpy(self.terminated[at].astype(np.float32)).to(device),
            env_index=env_index,
            start=start,
        )

    # -- state for checkpoints ------------------------------------------------------------
    _FLAT = ("action", "reward", "terminated", "valid")  # per-slot arrays besides the obs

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
        """Restore :meth:`state_arrays`; a missing, object or wrong-shape array is a ValueError."""
        names = [*(f"obs/{k}" for k in self.obs), *self._FLAT, "head", "filled", "added"]
        missing = [name for name in names if name not in arrays]
        if missing:
            raise ValueError(f"replay arrays missing: {', '.join(missing)}")
        for k in self.obs:
            self._copy(self.obs[k], arrays[f"obs/{k}"], f"obs/{k}")
        for name in self._FLAT:
            self._copy(getattr(self, name), arrays[name], name)
        for name in ("head", "filled"):
            self._copy(getattr(self, name), arrays[name], name, prefix=False)
        if not (
            np.all((self.head >= 0) & (self.head < self.slots))
            and np.all((self.filled >= 0) & (self.filled <= self.slots))
        ):
            raise ValueError(
                f"replay counters out of range: head {self.head}, filled {self.filled}"
            )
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


def _to_device(array: np.ndarray, device: torch.device) -> torch.Tensor:
    """A gathered (fresh) array as a tensor on ``device``. Storage stays in host memory —
    10⁵ observations are 1.2 GB — and a batch goes to a GPU through pinned memory,
    so the copy is asynchronous."""
    tensor = torch.from_numpy(array)
    if device.type == "cuda":
        return tensor.pin_memory().to(device, non_blocking=True)
    return tensor.to(device)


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
        # Seeded with an empty part: a draw of 0 (MAER's binomial split can ask for it) is valid.
        env_parts: list[np.ndarray] = [np.empty(0, dtype=np.int64)]
        slot_parts: list[np.ndarray] = [np.empty(0, dtype=np.int64)]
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


class SequenceSampler:
    """Uniform over all windows of ``length`` transitions within one episode (LIM, §3.3).

    The windows are enumerated exactly on each call (a cumulative sum over the
    ``valid`` flags; 5 ms for 10⁵ slots on the loaded 2-core VM, a few % of a
    world-model step): no rejection loop that could spin on a buffer of short
    episodes, and a buffer without a window is a clear error.
    """

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def sample(
        self, buffer: ReplayBuffer, batch_size: int, length: int, device: torch.device
    ) -> SequenceBatch:
        env, slot = buffer.window_starts(length)
        if len(env) == 0:
            raise ValueError(
                f"the replay holds no window of {length} transitions within one episode yet"
            )
        pick = self.rng.integers(0, len(env), size=batch_size)
        return buffer.gather_sequences(env[pick], slot[pick], length, device)


def concat_batches(a: Batch, b: Batch) -> Batch:
    """Rows of ``a`` then ``b`` (real and imagined, online and prior transitions).

    A missing ``weight`` counts as 1; ``discount`` must be set on both or
    neither, since only its producer knows γ. ``env_index`` / ``slot`` keep each
    row's place in its own source.
    """
    if (a.discount is None) != (b.discount is None):
        raise ValueError("set discount on both batches or on neither")
    weight = None
    if a.weight is not None or b.weight is not None:
        weight = torch.cat(
            [torch.ones_like(x.reward) if x.weight is None else x.weight for x in (a, b)]
        )
    discount = None
    if a.discount is not None and b.discount is not None:
        discount = torch.cat([a.discount, b.discount])
    return Batch(
        obs=_cat_obs(a.obs, b.obs),
        action=torch.cat([a.action, b.action]),
        reward=torch.cat([a.reward, b.reward]),
        next_obs=_cat_obs(a.next_obs, b.next_obs),
        terminated=torch.cat([a.terminated, b.terminated]),
        env_index=np.concatenate([a.env_index, b.env_index]),
        slot=np.concatenate([a.slot, b.slot]),
        weight=weight,
        discount=discount,
        window=a.window,  # it covers a's first rows, which stay first
        sequences=a.sequences,
    )


def _cat_obs(a: Observation, b: Observation) -> Observation:
    if isinstance(a, dict) and isinstance(b, dict):
        return {k: torch.cat([a[k], b[k]]) for k in a}
    assert isinstance(a, torch.Tensor) and isinstance(b, torch.Tensor)
    return torch.cat([a, b])
