"""The faults that kept Spiral-STC and BA* short of 95 % on rl-cpp's large maps with the
rl-cpp robot (issue 9 §4), each on a small constructed map.

* A slow-turning robot (ω_max 1 rad/s) needs more than 12 steps for a detour's two turns
  in place; the driver's no-progress bound gave up goals in open space, and the marks of
  those give-ups walled the robot in.
* A goal source whose own search is sealed by collision marks ended the episode ``done``
  (Spiral-STC at 28 % of ``train_5_1``); the driver now forgets the marks and asks again.
* BA* searched for a backtracking point from the cell it had just failed to reach, which
  may lie beyond a wall, and ended its pattern with thousands of open cells left.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lirl.planners.ba_star import BAStarPlanner
from lirl.planners.driver import DriverConfig, GoalDriver
from lirl.planners.known_map import KnownMap
from lirl.planners.sweep import PaintSweep
from lirl.world.config import EnvConfig, LidarConfig
from lirl.world.env import CoverageEnv


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory) -> Path:
    grid = np.zeros((40, 60), dtype=np.uint8)  # 0.05 m/px: 3 m × 2 m, the edge is the wall
    path = Path(tmp_path_factory.mktemp("maps")) / "room.npy"
    np.save(path, grid)
    return path


def test_the_no_progress_bound_allows_a_slow_robot_two_half_turns() -> None:
    config = DriverConfig()
    assert config.no_progress_bound(2.0, 0.5) == config.max_no_progress_steps  # as before
    slow = config.no_progress_bound(1.0, 0.5)  # the rl-cpp robot
    assert slow > 2 * math.ceil(math.pi / 0.5), "a detour's two turns in place exceed the bound"
    assert config.no_progress_bound(0.1, 0.5) > slow


def test_a_source_sealed_in_by_collision_marks_is_asked_again_without_them(room: Path) -> None:
    config = EnvConfig.from_map_file(room, 0.05, start_pose=(1.5, 1.0, 0.0))
    env = CoverageEnv(config)
    obs, info = env.reset(seed=0)
    driver = GoalDriver(PaintSweep())
    driver.reset(env)
    known = driver.known
    assert known is not None
    for heading in np.linspace(0.0, 2 * np.pi, 16, endpoint=False):
        known.mark_bump((1.5, 1.0, float(heading)), 1.0)  # sealed in on every side
    driver.act(obs, info)
    assert not driver.done, "the marks around the robot ended the episode"
    assert driver.goal is not None and not known.bumped


def test_ba_star_goes_on_from_the_robot_after_a_goal_is_given_up(room: Path) -> None:
    # A 1 m lidar: the far end of the room is unseen, so its cells are not free.
    config = EnvConfig.from_map_file(
        room, 0.05, start_pose=(0.5, 1.0, 0.0), lidar=LidarConfig(max_range=1.0)
    )
    env = CoverageEnv(config)
    env.reset(seed=0)
    planner = BAStarPlanner()
    pose = (0.5, 1.0, 0.0)
    planner.reset(KnownMap(env.world, clearance_m=0.2, sense_range_m=1.0), pose)
    goal = planner.next_goal(pose)
    assert goal is not None and planner.grid is not None
    far = planner.grid.index_of(2.8, 1.0)
    assert not planner.grid.is_free(*far)
    planner.cell = far  # as if the goal had been a cell cut off from the robot
    planner.unreachable(goal)
    assert planner.next_goal(pose) is not None, "BA* ended with open cells next to the robot"


class OneGoal:
    """A goal source with a single goal."""

    def __init__(self, goal: tuple[float, float]) -> None:
        self.goal: tuple[float, float] | None = goal
        self.given_up: list[tuple[float, float]] = []

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        return None

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        goal, self.goal = self.goal, None
        return goal

    def unreachable(self, goal: tuple[float, float]) -> None:
        self.given_up.append(goal)

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False


def test_a_follower_refusing_the_way_past_collision_marks_gets_it_without_them(
    room: Path,
) -> None:
    """The route, planned from the cell's centre, clears the marks beside the robot; the
    follower's chord from the pose does not.  The driver forgets the marks instead of giving
    up the goal (and every next one in turn: BA* stalled at 48.8 % of ``train_5_16``)."""
    config = EnvConfig.from_map_file(room, 0.05, start_pose=(0.5, 1.0, 0.0))
    env = CoverageEnv(config)
    obs, info = env.reset(seed=0)
    source = OneGoal((2.0, 1.0))
    driver = GoalDriver(source)
    driver.reset(env)
    known, follower = driver.known, driver.follower
    assert known is not None and follower is not None
    known.mark_bump((2.5, 1.8, 1.5), 1.0)  # a mark off the route
    clear = known.segment_clear
    # While there are marks, the follower finds every chord unsafe.
    follower.is_safe = lambda a, b: not known.bumped and clear(a, b)
    for _ in range(200):
        obs, _, _, _, info = env.step(driver.act(obs, info))
        if driver.goal is None:
            break
    assert not source.given_up, "the goal was given up over marks the route did not need"
    x, y = env.unwrapped.world.pose[:2]
    assert abs(x - 2.0) < 0.2 and abs(y - 1.0) < 0.2
