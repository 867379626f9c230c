"""Replay stores each observation once, as bytes, and o_{t+1} is the next slot."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lirl.learners.replay import ReplayBuffer, SequenceSampler, UniformSampler
from tests.learning_fixtures import MAP_SPACE


def obs_at(value: int, n_envs: int = 1) -> dict[str, np.ndarray]:
    return {
        "maps": np.full((n_envs, 12, 16, 16), value % 256, dtype=np.uint8),
        "lidar": np.full((n_envs, 8), value / 1000, dtype=np.float32),
    }


def fill(buffer: ReplayBuffer, steps: int, episode: int) -> None:
    """An episode of ``episode`` steps: obs t, next t+1, final obs marked 500 + t."""
    t = 0
    for i in range(steps):
        done = (t + 1) % episode == 0
        nxt = 500 + t + 1 if done else t + 1
        buffer.add(
            obs_at(t), np.full((1, 2), t, np.float32), np.array([float(t)]), obs_at(nxt),
            np.array([done]), np.array([done]),
        )  # fmt: skip
        t = 0 if done else t + 1
        del i


def test_maps_stay_uint8_and_are_stored_once() -> None:
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=100)
    assert buffer.obs["maps"].dtype == np.uint8
    # One observation per slot: 12·16·16 map bytes + 8·4 lidar + action, reward, flags.
    assert buffer.bytes_per_transition() == 12 * 16 * 16 + 8 * 4 + 2 * 4 + 4 + 1 + 1


def test_next_observation_is_the_next_slot_and_the_final_one_at_episode_end() -> None:
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=64)
    fill(buffer, 30, episode=7)
    sampler = UniformSampler(np.random.default_rng(0))
    batch = sampler.sample(buffer, 256, torch.device("cpu"))
    t = batch.reward.numpy().astype(int)
    assert isinstance(batch.obs, dict) and isinstance(batch.next_obs, dict)
    assert np.array_equal(batch.obs["maps"][:, 0, 0, 0].numpy(), t)
    ends = batch.terminated.numpy() == 1
    nxt = batch.next_obs["maps"][:, 0, 0, 0].numpy().astype(int)
    assert ends.any() and (~ends).any()
    assert np.array_equal(nxt[~ends], t[~ends] + 1)
    assert np.array_equal(nxt[ends], (500 + t[ends] + 1) % 256)


def test_a_draw_of_no_rows_is_empty_not_an_error() -> None:
    # MAER's binomial split hands the uniform part 0 rows when every draw is prioritised.
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=64)
    fill(buffer, 30, episode=7)
    env, slot = UniformSampler(np.random.default_rng(0)).indices(buffer, 0)
    assert env.shape == slot.shape == (0,) and env.dtype == slot.dtype == np.int64


def test_wrap_around_never_pairs_an_observation_with_a_stale_successor() -> None:
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=10)
    fill(buffer, 57, episode=5)
    batch = UniformSampler(np.random.default_rng(1)).sample(buffer, 500, torch.device("cpu"))
    assert isinstance(batch.next_obs, dict)
    t = batch.reward.numpy().astype(int)
    nxt = batch.next_obs["maps"][:, 0, 0, 0].numpy().astype(int)
    ends = batch.terminated.numpy() == 1
    assert np.array_equal(nxt[~ends], t[~ends] + 1)
    assert len(buffer) <= 10


def test_state_arrays_round_trip() -> None:
    a = ReplayBuffer(MAP_SPACE, 2, capacity=20, n_envs=2)
    for t in range(13):
        a.add(obs_at(t, 2), np.zeros((2, 2), np.float32), np.ones(2), obs_at(t + 1, 2),
              np.zeros(2, bool), np.array([t == 5, False]))  # fmt: skip
    b = ReplayBuffer(MAP_SPACE, 2, capacity=20, n_envs=2)
    b.load_state_arrays(a.state_arrays())
    for key, value in a.state_arrays().items():
        assert np.array_equal(value, b.state_arrays()[key]), key


def test_sequence_windows_never_cross_an_episode_end_or_the_write_head() -> None:
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=40)
    fill(buffer, 97, episode=7)  # wraps the ring twice, with the head mid-episode
    batch = SequenceSampler(np.random.default_rng(0)).sample(buffer, 400, 4, torch.device("cpu"))
    assert isinstance(batch.obs, dict)
    t = batch.reward.numpy().astype(int)  # (B, 4): the step index within the episode
    assert np.array_equal(np.diff(t, axis=1), np.ones((400, 3), dtype=int))
    # Only a row's last transition may end its episode, and o_{k+1} follows o_k.
    ends = batch.terminated.numpy() == 1
    assert not ends[:, :-1].any() and ends[:, -1].any()
    maps = batch.obs["maps"][:, :, 0, 0, 0].numpy().astype(int)
    assert np.array_equal(maps[:, :4], t)
    assert np.array_equal(
        maps[:, 4], np.where(ends[:, -1], (500 + t[:, -1] + 1) % 256, t[:, -1] + 1)
    )
    # Every window starting at a valid slot with 4 valid slots is drawn (the sampler is exhaustive).
    env, slot = buffer.window_starts(4)
    assert set(zip(batch.env_index, batch.start, strict=True)) <= set(zip(env, slot, strict=True))
    assert len(set(zip(batch.env_index, batch.start, strict=True))) == len(env)


def test_sequence_sampler_refuses_a_buffer_without_a_long_enough_window() -> None:
    buffer = ReplayBuffer(MAP_SPACE, 2, capacity=40)
    fill(buffer, 12, episode=3)
    with pytest.raises(ValueError, match="no window of 4 transitions"):
        SequenceSampler(np.random.default_rng(0)).sample(buffer, 8, 4, torch.device("cpu"))
