"""MAER: the sum tree is a sum tree, draws follow P(i) = β p_i + (1 − β)/N, memory attends."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from scipy.stats import chisquare

from lirl.learners.lirl.config import LirlConfig
from lirl.learners.lirl.maer_memory import (
    AttentionMemory,
    MemoryBank,
    MemoryWriter,
    attend,
    entry_size,
)
from lirl.learners.lirl.maer_priorities import PrioritizedReplay, info_values
from lirl.learners.lirl.sum_tree import find, rebuild, reference_find, set_leaves, tree_leaves
from lirl.learners.replay import ReplayBuffer
from tests.learning_fixtures import MAP_SPACE

TINY = gym.spaces.Box(-1, 1, (1,), np.float32)


def test_tree_descent_matches_the_cumulative_sum_reference() -> None:
    rng = np.random.default_rng(0)
    leaves = rng.integers(0, 5, size=1000).astype(np.float64)  # integers: exact sums, zeros too
    tree = np.zeros(2 * tree_leaves(1000))
    set_leaves(tree, np.arange(1000), leaves)
    assert tree[1] == leaves.sum()
    mass = rng.random(20_000) * tree[1]
    out = np.empty(20_000, dtype=np.int64)
    find(tree, mass, out)
    assert np.array_equal(out, reference_find(leaves, mass))
    assert np.all(leaves[out] > 0)


def test_rebuilding_from_the_leaves_gives_the_incremental_tree_bit_for_bit() -> None:
    rng = np.random.default_rng(1)
    tree = np.zeros(2 * tree_leaves(777))
    for _ in range(50):  # many overlapping incremental updates
        index = rng.integers(0, 777, size=40)
        set_leaves(tree, index, rng.random(40) ** 3)
    rebuilt = tree.copy()
    rebuilt[: tree_leaves(777)] = 0.0
    rebuild(rebuilt)
    assert np.array_equal(tree, rebuilt)


def test_a_mass_at_the_very_top_never_lands_on_an_empty_leaf() -> None:
    leaves = np.array([0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0])
    tree = np.zeros(16)
    set_leaves(tree, np.arange(8), leaves)
    out = np.empty(3, dtype=np.int64)
    find(tree, np.array([np.nextafter(tree[1], 0), tree[1], tree[1] * (1 + 1e-12)]), out)
    assert np.all(out == 2)


def fill(buffer: ReplayBuffer, replay: PrioritizedReplay, steps: int, seed: int) -> np.ndarray:
    """Random episodes; returns the efficiency each slot's transition was stored with."""
    rng = np.random.default_rng(seed)
    stored = np.full((buffer.n_envs, buffer.slots), np.nan)
    n = buffer.n_envs
    for _ in range(steps):
        done = rng.random(n) < 0.12
        efficiency = np.where(rng.random(n) < 0.3, 0.0, rng.exponential(0.2, n))
        obs = rng.random((n, 1)).astype(np.float32)
        written = buffer.add(obs, np.zeros((n, 1), np.float32), np.zeros(n), obs, done, done)
        replay.record(written, efficiency)
        stored[np.arange(n), written] = efficiency
    return stored


@pytest.mark.parametrize("steps", [40, 400], ids=["before-wrap", "after-wrap"])
def test_sampling_frequencies_match_the_mixed_priorities(steps: int) -> None:
    config = LirlConfig()
    buffer = ReplayBuffer(TINY, 1, capacity=120, n_envs=2)
    replay = PrioritizedReplay(2, buffer.slots, config)
    stored = fill(buffer, replay, steps, seed=steps)
    valid = buffer.valid
    q = np.where(valid, (np.nan_to_num(stored) + 1e-5) ** 0.6, 0.0)
    expected = 0.7 * q / q.sum() + 0.3 * valid / valid.sum()
    assert np.allclose(replay.leaves, q)
    rng = np.random.default_rng(7)
    counts = np.zeros_like(expected)
    for _ in range(100):  # 10^5 draws
        env, slot = replay.indices(buffer, 1000, rng)
        np.add.at(counts, (env, slot), 1)
    assert counts[~valid].sum() == 0
    assert chisquare(counts[valid], expected[valid] * counts.sum()).pvalue > 1e-3


def test_priorities_follow_the_buffer_through_episode_ends_and_wraps() -> None:
    buffer = ReplayBuffer(TINY, 1, capacity=50, n_envs=2)
    replay = PrioritizedReplay(2, buffer.slots, LirlConfig())
    fill(buffer, replay, 333, seed=3)
    assert np.array_equal(replay.leaves > 0, buffer.valid)


def test_importance_weights_are_off_by_default_and_follow_n_p_when_asked() -> None:
    buffer = ReplayBuffer(TINY, 1, capacity=60, n_envs=1)
    replay = PrioritizedReplay(1, buffer.slots, LirlConfig())
    fill(buffer, replay, 80, seed=4)
    env, slot = replay.indices(buffer, 64, np.random.default_rng(0))
    assert replay.weights(buffer, env, slot) is None
    weighted = PrioritizedReplay(1, buffer.slots, LirlConfig(importance_exponent=0.4))
    weighted.load_state_dict(replay.state_dict())
    w = weighted.weights(buffer, env, slot)
    assert w is not None
    raw = (len(buffer) * replay.probabilities(buffer, env, slot)) ** -0.4
    assert np.allclose(w, raw / raw.max()) and w.max() == pytest.approx(1.0)


def test_final_step_info_is_taken_where_an_episode_ended() -> None:
    infos = {
        "coverage_rate": np.array([0.0, 0.0]),
        "final_info": {"coverage_rate": np.array([0.0, 3.0])},
    }
    assert info_values(infos, "coverage_rate", np.array([False, True]), 0.0).tolist() == [0.0, 3.0]
    assert info_values({}, "coverage_rate", np.array([False]), 0.0).tolist() == [0.0]


# -- attention memory ----------------------------------------------------------------------
def test_attention_weights_sum_to_one_over_the_written_entries_only() -> None:
    bank = MemoryBank(8, 5)
    bank.write(torch.randn(3, 5))
    memory = AttentionMemory(feature_dim=6, bank=bank, hidden=16, embed=4)
    _, w = memory.read(torch.randn(10, 6))
    assert torch.allclose(w.sum(dim=1), torch.ones(10))
    assert torch.all(w[:, 3:] == 0)


def test_attention_retrieves_the_matching_entry() -> None:
    values = torch.arange(12.0).view(4, 3)
    keys = torch.eye(4)
    query = 50.0 * keys[[2, 0]]  # strongly aligned with entries 2 and 0
    m, w = attend(query, keys, values, torch.ones(4, dtype=torch.bool))
    assert w.argmax(dim=1).tolist() == [2, 0]
    assert torch.allclose(m, values[[2, 0]], atol=1e-6)
    # A full ring needs no mask (MemoryBank.read_mask): the same read.
    unmasked, w_all = attend(query, keys, values, None)
    assert torch.equal(unmasked, m) and torch.equal(w_all, w)


def test_an_empty_memory_reads_zeros() -> None:
    memory = AttentionMemory(6, MemoryBank(4, 5), 8, 4)
    assert torch.equal(memory(torch.randn(3, 6)), torch.zeros(3, 5))
    projected = AttentionMemory(6, MemoryBank(4, 5), 8, 4, read_dim=2)
    assert torch.equal(projected(torch.randn(3, 6)), torch.zeros(3, 2))


def test_a_projected_read_is_the_projection_of_the_raw_read() -> None:
    bank = MemoryBank(8, 5)
    bank.write(torch.randn(6, 5))
    memory = AttentionMemory(6, bank, 16, 4, read_dim=3)
    assert memory.read_dim == 3
    features = torch.randn(10, 6)
    m, w = memory.read(features)
    assert memory.project is not None
    # Σ_i w_i P M_i = P Σ_i w_i M_i: the read holds what the raw one does, at width 3.
    assert torch.allclose(m, memory.project(w @ bank.entries), atol=1e-6)


def test_memory_keeps_collisions_and_high_efficiency_steps_fifo() -> None:
    size = entry_size(MAP_SPACE, 2, pool=4)
    assert size == 12 * 4 * 4 + 8 + 2 + 2
    bank = MemoryBank(3, size)
    writer = MemoryWriter(bank, pool=4, ratio=1.5, rate=0.5)
    obs = {
        "maps": np.full((2, 12, 16, 16), 255, np.uint8),
        "lidar": np.full((2, 8), 0.5, np.float32),
    }
    action = np.array([[0.1, 0.2], [0.3, 0.4]], np.float32)
    reward = np.array([1.0, 2.0])
    # Running mean 0: any progress counts; then the bar is 1.5 × the mean of (4 + 0) / 2 · 0.5.
    assert writer.observe(obs, action, reward, np.array([4.0, 0.0]), np.array([0.0, 1.0])) == 2
    assert writer.mean_efficiency == pytest.approx(1.0)
    assert writer.observe(obs, action, reward, np.array([1.4, 1.6]), np.array([0.0, 0.0])) == 1
    row = bank.entries[2]
    assert torch.allclose(row[: 12 * 16], torch.ones(12 * 16))  # the thumbnail of full maps
    assert torch.allclose(row[-4:], torch.tensor([0.3, 0.4, 2.0, 0.0]))
    writer.observe(obs, action, reward, np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    assert bank.count == 4 and bool(bank.mask().all())
    assert torch.allclose(bank.entries[0, -4:], torch.tensor([0.1, 0.2, 1.0, 1.0]))  # oldest out
