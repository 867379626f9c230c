"""The mirror symmetry used as extra replay data is a symmetry of the simulator itself."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.learners.mirror_symmetry import Mirror, MirrorSampler, lidar_mirror_index
from lirl.learners.replay import ReplayBuffer, UniformSampler
from lirl.world.config import EnvConfig, LidarConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config


def room_with_furniture() -> np.ndarray:
    """A walled 64-cell room with an off-centre desk and pillar: no symmetry of its own."""
    grid = np.zeros((64, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    grid[10:18, 40:52] = 1
    grid[44:48, 12:15] = 1
    return grid


def env_on(grid: np.ndarray, path: Path, pose: tuple[float, float, float]) -> CoverageEnv:
    np.save(path, grid)
    return CoverageEnv(EnvConfig.from_map_file(path, 0.075, start_pose=pose))


def as_tensors(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(np.asarray(v)[None]) for k, v in obs.items()}


def test_stepping_the_mirrored_world_with_negated_turn_gives_the_mirrored_observation(
    tmp_path: Path,
) -> None:
    grid = room_with_furniture()
    height = grid.shape[0] * 0.075
    x, y, theta = 2.0, 1.3, 0.4
    env = env_on(grid, tmp_path / "room.npy", (x, y, theta))
    mirrored = env_on(grid[::-1].copy(), tmp_path / "mirror.npy", (x, height - y, -theta))
    mirror = Mirror(env.config)
    obs, _ = env.reset(seed=0)
    obs_m, _ = mirrored.reset(seed=0)
    rng = np.random.default_rng(0)
    yes = torch.ones(1, dtype=torch.bool)
    tv_gap, tv = [], []
    for step in range(150):
        if step:
            action = rng.uniform(-1, 1, 2).astype(np.float32)
            obs, _, _, _, info = env.step(action)
            obs_m, _, _, _, info_m = mirrored.step(action * np.array([1, -1], dtype=np.float32))
            for term in ("reward_area", "reward_collision", "coverage"):
                assert info_m[term] == pytest.approx(info[term], abs=1e-12), (step, term)
            tv_gap.append(abs(info_m["reward_tv"] - info["reward_tv"]))
            tv.append(abs(info["reward_tv"]))
        expected = mirror.observation(as_tensors(obs), yes)
        got = as_tensors(obs_m)
        # uint8 maps: the bilinear read rounds at .5, where the two float paths may differ.
        diff = (expected["maps"].int() - got["maps"].int()).abs()
        assert int(diff.max()) <= 1, step
        assert float((diff > 0).float().mean()) < 1e-3, step
        torch.testing.assert_close(expected["lidar"], got["lidar"], atol=1e-5, rtol=0)
    assert env.world.coverage > 0.05  # the robot moved and painted
    # R_TV is not exactly symmetric: the isotropic TV's forward differences become
    # backward ones in the mirror. The gap is a discretisation error, smaller than the term
    # (over 1000 steps of this walk: 0.012 against a mean |R_TV| of 0.043 and |r| of 0.73).
    assert 0 < np.mean(tv_gap) < 0.5 * np.mean(tv)


def test_the_lidar_mirror_is_an_involution_and_fixes_the_heading_beam() -> None:
    full = lidar_mirror_index(scenario_config("office"))
    assert full[0] == 0 and np.array_equal(full[full], np.arange(len(full)))
    partial = scenario_config(
        "office", lidar=LidarConfig(beams=9, observed_beams=9, field_of_view=math.pi)
    )
    assert np.array_equal(lidar_mirror_index(partial), np.arange(9)[::-1])
    with pytest.raises(ValueError, match="every lidar beam observed"):
        lidar_mirror_index(
            scenario_config(
                "office", lidar=LidarConfig(beams=32, observed_beams=8, field_of_view=math.pi)
            )
        )


def test_mirror_sampler_mirrors_about_half_of_a_batch_and_negates_turn_only() -> None:
    env = CoverageEnv(scenario_config("office"))
    buffer = ReplayBuffer(env.observation_space, 2, 64, 1)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    for _ in range(40):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        nxt, reward, *_ = env.step(action)
        batched = {k: np.asarray(v)[None] for k, v in obs.items()}
        nxt_b = {k: np.asarray(v)[None] for k, v in nxt.items()}
        buffer.add(batched, action[None], np.array([reward]), nxt_b, np.zeros(1, bool),
                   np.zeros(1, bool))  # fmt: skip
        obs = nxt
    cpu = torch.device("cpu")
    plain = UniformSampler(np.random.default_rng(1)).sample(buffer, 400, cpu)
    mixed = MirrorSampler(UniformSampler(np.random.default_rng(1)), Mirror(env.config),
                          np.random.default_rng(2)).sample(buffer, 400, cpu)  # fmt: skip
    flipped = mixed.action[:, 1] != plain.action[:, 1]
    assert 0.4 < float(flipped.float().mean()) < 0.6
    torch.testing.assert_close(mixed.action[:, 0], plain.action[:, 0])
    torch.testing.assert_close(mixed.action[flipped, 1], -plain.action[flipped, 1])
    torch.testing.assert_close(mixed.obs["maps"][flipped], plain.obs["maps"][flipped].flip(-2))
    torch.testing.assert_close(mixed.next_obs["maps"][~flipped], plain.next_obs["maps"][~flipped])
    torch.testing.assert_close(mixed.reward, plain.reward)
