"""Fixtures and tiny configs the learner and run tests share: spaces, a fake Dict env, batches."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.replay import Batch
from lirl.runs.config import RunConfig
from lirl.world.config import EnvConfig

MAP_SPACE = gym.spaces.Dict(
    {
        "maps": gym.spaces.Box(0, 255, (12, 16, 16), np.uint8),
        "lidar": gym.spaces.Box(0, 1, (8,), np.float32),
    }
)


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    torch.set_num_threads(1)
    torch.manual_seed(0)


class FakeCoverageEnv(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """A Dict-observation env shaped like the coverage world, with a trivial task:
    reward = first action component, 'coverage' grows with it; 20-step episodes.
    Like the world, info has ``coverage_rate`` (ΔC/Δt) and ``collided`` (a hard turn)."""

    observation_space = MAP_SPACE
    action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def __init__(self) -> None:
        self.t = 0
        self.coverage = 0.0

    def _obs(self) -> dict[str, np.ndarray]:
        maps = np.full((12, 16, 16), self.t % 256, dtype=np.uint8)
        return {"maps": maps, "lidar": np.full(8, self.coverage, dtype=np.float32)}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        super().reset(seed=seed)
        self.t, self.coverage = 0, 0.0
        return self._obs(), {"coverage": 0.0}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        self.t += 1
        gain = float(np.clip(action[0], 0, 1)) * 0.05
        self.coverage = min(1.0, self.coverage + gain)
        info = {
            "coverage": self.coverage,
            "coverage_rate": gain * 10.0,
            "collided": bool(abs(action[1]) > 0.9),
        }
        return self._obs(), gain, False, self.t >= 20, info


if "lirl-test/FakeCoverage-v0" not in gym.registry:
    gym.register("lirl-test/FakeCoverage-v0", entry_point=FakeCoverageEnv)


def flat_batch(n: int = 4, obs_dim: int = 3, act_dim: int = 2, seed: int = 0) -> Batch:
    g = torch.Generator().manual_seed(seed)
    return Batch(
        obs=torch.randn(n, obs_dim, generator=g),
        action=torch.rand(n, act_dim, generator=g) * 2 - 1,
        reward=torch.randn(n, generator=g),
        next_obs=torch.randn(n, obs_dim, generator=g),
        terminated=torch.tensor([0.0, 1.0] * (n // 2)),
        env_index=np.zeros(n, dtype=np.int64),
        slot=np.arange(n),
    )


def walled_room(directory: Path, obstacle: bool = False) -> EnvConfig:
    """A 3.6 × 4.8 m walled room file (with a box in it if asked), as a map-file world."""
    grid = np.zeros((48, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    if obstacle:
        grid[20:28, 30:36] = 1
    np.save(directory / "room.npy", grid)
    return EnvConfig.from_map_file(directory / "room.npy", 0.075)


SMALL_ENCODER = EncoderConfig(conv_channels=12, conv_layers=1, lidar_hidden=16, feature_dim=16)


def tiny_map_run(world: EnvConfig, **overrides: Any) -> RunConfig:
    """A SAC run on ``world`` small enough for a unit test (updates from step 10: a run
    must train something, and the shortest of these runs takes 10 steps)."""
    base = RunConfig(
        agent="sac",
        env_id="lirl/MapFile-v0",
        env_kwargs={"map_path": world.map_path, "meters_per_pixel": world.meters_per_pixel},
        total_steps=20,
        n_envs=1,
        buffer_capacity=200,
        learning_starts=10,
        eval_episodes=0,
        progress=False,
        encoder=SMALL_ENCODER,
        sac=SACConfig(batch_size=8, hidden=(16,)),
    )
    return replace(base, **overrides)
