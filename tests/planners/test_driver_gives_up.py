"""No goal is driven at forever (issue 9, §2): an unreachable goal is given up within the
driver's bounds, and a planner with nothing reachable left ends the episode as ``done``.

The robot's lidar reaches 5 cm, less than its own radius, so the wall between the two
rooms is never seen: only collisions reveal it, as with an obstacle under the lidar or a
map edge no sensor reports.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lirl.evaluation.harness import run_episode
from lirl.planners.driver import DriverConfig, GoalDriver
from lirl.planners.known_map import KnownMap
from lirl.world.config import EnvConfig, LidarConfig

GOAL = (4.5, 2.0)  # in the room beyond the wall


class OneGoal:
    """A goal source with one goal, behind a wall; nothing once it is given up."""

    def __init__(self) -> None:
        self.offered = 0
        self.unreachable_calls = 0

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        self.offered = self.unreachable_calls = 0

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        if self.unreachable_calls:
            return None
        self.offered += 1
        return GOAL

    def unreachable(self, goal: tuple[float, float]) -> None:
        self.unreachable_calls += 1

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False


@pytest.fixture(scope="module")
def walled_config(tmp_path_factory: pytest.TempPathFactory) -> EnvConfig:
    grid = np.zeros((40, 60), dtype=np.uint8)  # 0.1 m/px: 6 m × 4 m
    grid[:, 30] = 1  # a closed wall at x = 3 m
    path = Path(tmp_path_factory.mktemp("maps")) / "walled.npy"
    np.save(path, grid)
    return EnvConfig.from_map_file(
        path,
        0.1,
        start_pose=(1.5, 2.0, 0.0),
        lidar=LidarConfig(beams=8, observed_beams=8, max_range=0.05),
    )


def test_a_goal_behind_an_unseen_wall_is_given_up_and_the_episode_ends_done(
    walled_config: EnvConfig,
) -> None:
    source = OneGoal()
    driver = GoalDriver(source)
    # Without the bounds the robot backs off and drives into the wall until the 300 s stall.
    stall_steps = int(walled_config.episode.max_stall_time / walled_config.episode.dt)
    result = run_episode(driver, walled_config, seed=0, max_steps=2 * stall_steps)
    assert result["end"] == "done", "the driver kept driving at an unreachable goal"
    assert source.unreachable_calls == 1 and driver.given_up == 1
    assert result["collisions"] <= DriverConfig().max_goal_bumps
    # The bound: about 6 steps to the wall, then at most max_goal_bumps collisions or
    # max_no_progress_steps without advancing, each with a back-off, long before a stall.
    assert result["steps"] < stall_steps // 5


def test_a_bump_blocks_the_spot_in_front_but_never_the_robots_own_cell(
    walled_config: EnvConfig,
) -> None:
    from lirl.world.env import CoverageEnv

    env = CoverageEnv(walled_config)
    env.reset(seed=0)
    known = KnownMap(env.world, clearance_m=0.3, sense_range_m=0.05)
    pose = (2.5, 2.0, 0.0)
    known.mark_bump(pose, 1.0)
    assert not known.free(*known.cell_of(2.9, 2.0)), "the spot ahead stays drivable"
    assert known.free(*known.cell_of(*pose[:2])), "the robot's own cell got blocked"
    assert known.free(*known.cell_of(2.2, 2.0)), "a bump blocked the way back"
    assert not known.segment_clear(pose[:2], GOAL)


def test_a_route_sealed_only_by_collision_marks_is_planned_without_them(
    walled_config: EnvConfig,
) -> None:
    """Bump marks ahead and behind (a narrow passage) must not leave the robot with no
    route anywhere: the known map's planner forgets them, and keeps what the lidar saw."""
    from lirl.world.env import CoverageEnv

    env = CoverageEnv(walled_config)
    env.reset(seed=0)
    world = env.world
    known = KnownMap(world, clearance_m=0.2, sense_range_m=0.05)
    lidar_only = known.blocked.copy()
    x, y = 1.5, 2.0
    for heading in np.linspace(0.0, 2 * np.pi, 16, endpoint=False):
        known.mark_bump((x, y, float(heading)), 1.0)  # sealed in on every side
    assert known.bumped and not known.segment_clear((x, y), (2.5, 2.0))
    assert known.plan((x, y), (2.5, 2.0)) is not None
    np.testing.assert_array_equal(known.blocked, lidar_only)
    assert not known.forget_bumps()  # nothing left to forget
