"""Obstacles added or removed while running (§4.3.3) change the world and what it counts."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lirl.world.config import ObstacleChange
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config

from .conftest import small_config, walled_room
from .test_invariants import assert_incremental_state_matches_recompute


def drive(env: CoverageEnv, steps: int, turn: float = 0.3) -> dict[str, object]:
    info: dict[str, object] = {}
    for _ in range(steps):
        _, _, _, _, info = env.step(np.array([0.8, turn], dtype=np.float32))
    return info


def test_added_obstacle_appears_at_its_time_and_shrinks_the_reachable_area(room_file: Path) -> None:
    block = ObstacleChange(time=5.0, kind="add", shape="rectangle", geometry=(5.0, 1.0, 2.0, 3.0))
    env = CoverageEnv(small_config(room_file, changes=(block,)))
    env.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    area_before = env.world.reachable_area
    drive(env, 10)  # 5 s: the change is due at the start of the next step
    assert env.world.truth[20, 60] == 0
    drive(env, 1)
    assert env.world.truth[20, 60] == 1
    assert env.world.reachable_area < area_before - 5.0
    assert_incremental_state_matches_recompute(env)


def test_removed_obstacle_is_cleared_from_the_known_map_once_seen(tmp_path: Path) -> None:
    grid = walled_room()
    grid[20:40, 40:44] = 1  # a pillar that will be taken away
    np.save(tmp_path / "pillar.npy", grid)
    removal = ObstacleChange(
        time=1.0, kind="remove", shape="rectangle", geometry=(4.0, 2.0, 0.4, 2.0)
    )
    env = CoverageEnv(small_config(tmp_path / "pillar.npy", changes=(removal,)))
    env.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    assert env.world.known_obstacle[20:40, 40:44].any()
    drive(env, 4, turn=0.0)
    world = env.world
    assert world.truth[20:40, 40:44].sum() == 0
    assert world.known_obstacle[25:35, 40:44].sum() == 0  # the lidar now sees through it
    assert_incremental_state_matches_recompute(env)


def test_an_obstacle_never_lands_on_the_robot(room_file: Path) -> None:
    trap = ObstacleChange(time=0.0, kind="add", shape="disc", geometry=(2.0, 3.0, 1.0))
    env = CoverageEnv(small_config(room_file, changes=(trap,)))
    env.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    info = drive(env, 1, turn=1.0)
    x, y, _ = info["pose"]  # type: ignore[misc]
    i, j = env.world.cell_of(x, y)
    assert env.world.feasible[i, j] == 1
    assert env.world.truth[30, 12] == 1  # the disc's rim exists


def test_changes_schedule_validates_its_entries() -> None:
    with pytest.raises(ValueError, match="change.time"):
        scenario_config("outdoor", changes=(ObstacleChange(-1.0, "add", "disc", (1, 1, 1)),))
