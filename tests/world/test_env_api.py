"""CoverageEnv follows the Gymnasium contract and rejects bad input clearly."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lirl  # noqa: F401  (registers the ids)
from lirl.world.config import EnvConfig, EpisodeConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config

from .conftest import small_config


def test_passes_gymnasium_env_checker(room_config: EnvConfig) -> None:
    check_env(CoverageEnv(room_config), skip_render_check=True)


def test_observations_stay_in_their_spaces(room_config: EnvConfig) -> None:
    env = CoverageEnv(room_config)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(3)
    for _ in range(200):
        assert env.observation_space.contains(obs)
        assert np.isfinite(obs["lidar"]).all()
        obs, reward, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert np.isfinite(reward)


def test_same_seed_same_trajectory(room_config: EnvConfig) -> None:
    def rollout() -> list[tuple[float, float, float]]:
        env = CoverageEnv(room_config)
        env.reset(seed=11)
        env.action_space.seed(11)
        return [env.step(env.action_space.sample())[4]["pose"] for _ in range(100)]

    assert rollout() == rollout()


def test_random_map_variants_follow_the_reset_seed() -> None:
    config = scenario_config("office", map_seed=None)
    first, second = CoverageEnv(config), CoverageEnv(config)
    first.reset(seed=5)
    second.reset(seed=5)
    assert np.array_equal(first.world.truth, second.world.truth)
    second.reset(seed=6)
    assert not np.array_equal(first.world.truth, second.world.truth)


def test_canonical_map_is_fixed_across_resets() -> None:
    env = CoverageEnv(scenario_config("office"))
    env.reset(seed=1)
    truth = env.world.truth.copy()
    env.reset(seed=2)
    assert np.array_equal(env.world.truth, truth)


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, 1.0]])
def test_non_finite_action_is_refused(room_config: EnvConfig, bad: list[float]) -> None:
    env = CoverageEnv(room_config)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array(bad, dtype=np.float32))


def test_wrong_action_shape_is_refused(room_config: EnvConfig) -> None:
    env = CoverageEnv(room_config)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="2 components"):
        env.step(np.zeros(3, dtype=np.float32))


@pytest.mark.parametrize(
    "bad",
    [
        np.array([None, 1.0], dtype=object),  # a TypeError from float(), not the documented error
        np.array([0.5, 0.1], dtype=object),  # numbers, but not a numeric array
        np.array([0.5 + 1j, 0.1]),  # its imaginary part was silently dropped
        np.array(["0.5", "0.1"]),
    ],
)
def test_an_action_that_is_not_real_numbers_is_refused(
    room_config: EnvConfig, bad: np.ndarray
) -> None:
    env = CoverageEnv(room_config)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers"):
        env.step(bad)


def test_out_of_range_actions_are_clipped(room_config: EnvConfig) -> None:
    a, b = CoverageEnv(room_config), CoverageEnv(room_config)
    pose = (3.05, 3.05, 0.0)
    a.reset(seed=0, options={"start_pose": pose})
    b.reset(seed=0, options={"start_pose": pose})
    assert a.step(np.array([5.0, -9.0]))[4]["pose"] == b.step(np.array([1.0, -1.0]))[4]["pose"]


def test_start_pose_inside_a_wall_is_refused(room_config: EnvConfig) -> None:
    with pytest.raises(ValueError, match="inside an obstacle"):
        CoverageEnv(room_config).reset(seed=0, options={"start_pose": (0.05, 0.05, 0.0)})


def test_start_pose_too_close_to_a_wall_is_refused(room_config: EnvConfig) -> None:
    with pytest.raises(ValueError, match="too close"):
        CoverageEnv(room_config).reset(seed=0, options={"start_pose": (0.15, 3.0, 0.0)})


def test_start_pose_outside_the_map_is_refused(room_file: Path) -> None:
    config = small_config(room_file, start_pose=(50.0, 3.0, 0.0))
    with pytest.raises(ValueError, match="outside"):
        CoverageEnv(config).reset(seed=0)


def test_stall_is_a_truncation_not_a_termination(room_file: Path) -> None:
    config = small_config(
        room_file, episode=EpisodeConfig(dt=0.5, max_time=600.0, max_stall_time=5.0)
    )
    env = CoverageEnv(config)
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated and steps < 100:
        _, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert not terminated
        steps += 1
    assert truncated and info["sim_time"] == pytest.approx(5.0) and steps == 10


def test_goal_coverage_terminates(room_file: Path) -> None:
    config = small_config(room_file, episode=EpisodeConfig(goal_coverage=0.006))
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (3.05, 3.05, 0.0)})
    _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert terminated and not truncated and info["coverage"] >= 0.006


def test_registered_ids_make_environments(room_file: Path) -> None:
    office = gym.make("lirl/Office-v0")
    assert office.observation_space["maps"].shape == (12, 32, 32)
    env = gym.make("lirl/MapFile-v0", map_path=str(room_file), meters_per_pixel=0.1)
    obs, info = env.reset(seed=0)
    assert obs["maps"].dtype == np.uint8 and 0 < info["coverage"] <= 1


@pytest.mark.parametrize("vector", [gym.vector.SyncVectorEnv, gym.vector.AsyncVectorEnv])
def test_runs_inside_a_gymnasium_vector_env(room_file: Path, vector: type) -> None:
    envs = vector(
        [lambda: gym.make("lirl/MapFile-v0", map_path=str(room_file), meters_per_pixel=0.1)] * 2
    )
    obs, _ = envs.reset(seed=0)
    assert obs["maps"].shape == (2, 12, 32, 32)
    for _ in range(5):
        obs, rewards, *_ = envs.step(envs.action_space.sample())
    assert rewards.shape == (2,)
    envs.close()


def test_render_draws_an_rgb_frame(room_config: EnvConfig) -> None:
    env = CoverageEnv(room_config, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.array([1.0, 0.2], dtype=np.float32))
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.dtype == np.uint8 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 3


def test_bad_render_mode_is_refused(room_config: EnvConfig) -> None:
    with pytest.raises(ValueError, match="render_mode"):
        CoverageEnv(room_config, render_mode="human")
