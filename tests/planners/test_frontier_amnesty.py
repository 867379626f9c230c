"""A frontier planner that has banned every frontier lifts the bans once per gain in
coverage, so goals given up mid-route are tried again, and still ends when nothing is gained."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lirl.planners.frontier import FrontierPlanner
from lirl.planners.known_map import KnownMap
from lirl.world.config import CoverageConfig, EnvConfig
from lirl.world.env import CoverageEnv


def test_bans_are_lifted_once_per_coverage_gain(tmp_path: Path) -> None:
    np.save(tmp_path / "room.npy", np.zeros((60, 80), dtype=np.uint8))
    config = EnvConfig.from_map_file(
        tmp_path / "room.npy",
        0.05,
        start_pose=(1.0, 1.5, 0.0),
        coverage=CoverageConfig(mode="exploration", sensing_range=0.8),
    )
    env = CoverageEnv(config)
    env.reset(seed=0)
    planner = FrontierPlanner()
    planner.reset(KnownMap(env.world, clearance_m=0.25, sense_range_m=4.0), (1.0, 1.5, 0.0))
    assert planner.next_goal((1.0, 1.5, 0.0)) is not None
    planner.banned[:] = 1
    assert planner.next_goal((1.0, 1.5, 0.0)) is not None  # the amnesty
    assert not planner.banned.any()
    planner.banned[:] = 1
    assert planner.next_goal((1.0, 1.5, 0.0)) is None  # no coverage gained since: done
    env.step(np.array([1.0, 0.0], dtype=np.float32))  # covers more
    assert planner.next_goal((1.0, 1.5, 0.0)) is not None
