"""Planner episodes are stored as the env executed them and fill exactly their share of a batch."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.cli import main
from lirl.learners.config import SACConfig
from lirl.learners.replay import ReplayBuffer, UniformSampler, concat_batches
from lirl.learners.sac import SAC
from lirl.runs.config import PriorDataConfig
from lirl.runs.prior_data import PriorMixSampler, record_planner
from lirl.runs.training_loop import train
from lirl.world.env import CoverageEnv
from tests.learning_fixtures import tiny_map_run, walled_room

CPU = torch.device("cpu")


def test_recorded_actions_replay_to_the_recorded_observations(tmp_path: Path) -> None:
    env = CoverageEnv(walled_room(tmp_path, obstacle=True))
    config = PriorDataConfig("ba-star", episodes=1, capacity=5_000)
    buffer = record_planner(env, config, action_dim=2)
    steps = int(buffer.valid[0].sum())
    assert steps > 20
    actions = buffer.action[0, :steps]
    assert np.all(np.abs(actions) <= 1.0) and np.abs(actions).max() > 0.5
    # The commanded, normalized actions drive a fresh env through the same observations.
    replay = CoverageEnv(walled_room(tmp_path, obstacle=True))
    obs, _ = replay.reset(seed=config.seed)
    for t in range(steps):
        np.testing.assert_array_equal(obs["maps"], buffer.obs["maps"][0, t])
        obs, *_ = replay.step(actions[t])


def _filled(reward: float, n: int = 64) -> ReplayBuffer:
    space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    buffer = ReplayBuffer(space, 2, capacity=n + 2, n_envs=1)
    for _ in range(n):
        obs = np.zeros((1, 3), dtype=np.float32)
        buffer.add(obs, np.zeros((1, 2)), np.asarray([reward]), obs, np.zeros(1), np.zeros(1))
    return buffer


@pytest.mark.parametrize(("share", "batch", "expected"), [(0.5, 32, 16), (0.25, 30, 8)])
def test_a_mixed_batch_holds_exactly_the_prior_share(
    share: float, batch: int, expected: int
) -> None:
    rng = np.random.default_rng(0)
    sampler = PriorMixSampler(UniformSampler(rng), _filled(1.0), share, rng)
    drawn = sampler.sample(_filled(0.0), batch, CPU)
    assert len(drawn) == batch
    assert int(drawn.reward.sum()) == expected


def test_concat_weighs_unweighted_rows_one_and_refuses_a_one_sided_discount() -> None:
    rng = np.random.default_rng(0)
    a = UniformSampler(rng).sample(_filled(0.0), 4, CPU)
    b = UniformSampler(rng).sample(_filled(1.0), 4, CPU)
    a.weight = torch.full((4,), 0.5)
    assert concat_batches(a, b).weight.tolist() == [0.5] * 4 + [1.0] * 4
    a.discount = torch.full((4,), 0.9)
    with pytest.raises(ValueError, match="discount on both batches or on neither"):
        concat_batches(a, b)


def test_layer_norm_reaches_the_critics() -> None:
    space = gym.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    plain = SAC(space, 2, SACConfig(hidden=(8, 8)))
    normed = SAC(space, 2, SACConfig(hidden=(8, 8), critic_layer_norm=True))
    normed.critic.load_state_dict(plain.critic.state_dict())
    x, a = torch.randn(5, 3) * 10, torch.rand(5, 2)
    assert normed.critic.layer_norm and not plain.critic.layer_norm
    assert not torch.allclose(normed.critic(x, a), plain.critic(x, a))


def test_training_with_prior_data_runs_and_refuses_ppo(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config = tiny_map_run(
        walled_room(tmp_path, obstacle=True),
        total_steps=40,
        learning_starts=20,
        sac=SACConfig(batch_size=8, hidden=(16,), critic_layer_norm=True),
        prior_data=PriorDataConfig("ba-star", episodes=1, capacity=3_000),
    )
    run = train(config, tmp_path / "run")
    assert run.prior is not None and len(run.prior) > 20
    assert run.state.step == 40
    code = main(["train", "--agent", "ppo", "--set", "prior_data.planner=ba-star", "--steps", "10"])
    assert code == 2
    assert "not ppo" in capsys.readouterr().err
    code = main(["train", "--set", "prior_data.planner=dijkstra", "--steps", "10"])
    assert code == 2
    assert "prior_data.planner must be one of" in capsys.readouterr().err
