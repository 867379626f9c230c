"""Properties that must hold on any map under any actions."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from lirl.world import reference
from lirl.world.config import RobotConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config
from lirl.world.state import build_pyramid, recompute_frontier

from .conftest import CELL, small_config, walled_room


def disc_overlaps_obstacle(
    truth: np.ndarray, x: float, y: float, radius: float, cell: float
) -> bool:
    """Exact test: does the disc touch any obstacle square (or leave the map)?"""
    rows, cols = truth.shape
    if x - radius < 0 or y - radius < 0 or x + radius > cols * cell or y + radius > rows * cell:
        return True
    r0, r1 = int((y - radius) // cell), int((y + radius) // cell)
    c0, c1 = int((x - radius) // cell), int((x + radius) // cell)
    for i in range(max(r0, 0), min(r1, rows - 1) + 1):
        for j in range(max(c0, 0), min(c1, cols - 1) + 1):
            if truth[i, j]:
                nearest_x = min(max(x, j * cell), (j + 1) * cell)
                nearest_y = min(max(y, i * cell), (i + 1) * cell)
                if math.hypot(nearest_x - x, nearest_y - y) < radius:
                    return True
    return False


def random_map(seed: int) -> np.ndarray:
    """A walled room with random boxes and one-cell-thin walls."""
    rng = np.random.default_rng(seed)
    grid = walled_room(50, 50)
    for _ in range(rng.integers(1, 6)):
        r, c = rng.integers(2, 45, size=2)
        h, w = rng.integers(1, 8, size=2)
        grid[r : r + h, c : c + w] = 1
    row = int(rng.integers(10, 40))
    grid[row, 5:45] = 1  # a thin wall with a gap
    grid[row, int(rng.integers(8, 40)) : int(rng.integers(8, 40)) + 8] = 0
    return grid


def env_on(grid: np.ndarray, **overrides: object) -> CoverageEnv:
    directory = Path(tempfile.mkdtemp())
    np.save(directory / "map.npy", grid)
    return CoverageEnv(small_config(directory / "map.npy", **overrides))


@given(
    map_seed=st.integers(0, 10_000),
    actions=st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1)), min_size=20, max_size=80),
)
def test_robot_never_overlaps_an_obstacle_and_coverage_never_decreases(
    map_seed: int, actions: list[tuple[float, float]]
) -> None:
    env = env_on(random_map(map_seed))
    _, info = env.reset(seed=map_seed)
    world = env.world
    radius = env.config.robot.radius
    previous = info["coverage"]
    for action in actions:
        _, _, _, _, info = env.step(np.array(action, dtype=np.float32))
        x, y, _ = info["pose"]
        assert not disc_overlaps_obstacle(world.truth, x, y, radius, CELL)
        assert previous <= info["coverage"] <= 1.0
        previous = info["coverage"]


@given(map_seed=st.integers(0, 10_000), speed=st.floats(5.0, 40.0))
def test_no_tunnelling_through_thin_walls_at_any_speed(map_seed: int, speed: float) -> None:
    """A one-cell wall stops a robot that moves many cells per step."""
    grid = walled_room(50, 50)
    grid[25, :] = 1
    robot = RobotConfig(radius=0.2, tool_radius=0.2, max_linear_speed=speed, max_angular_speed=2.0)
    env = env_on(grid, robot=robot)
    rng = np.random.default_rng(map_seed)
    env.reset(seed=map_seed, options={"start_pose": (2.5, 1.2, rng.uniform(0.3, 2.8))})
    for _ in range(30):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        x, y, _ = info["pose"]
        assert y < 2.5  # never on the far side of the wall
        assert not disc_overlaps_obstacle(env.world.truth, x, y, 0.2, CELL)


def assert_incremental_state_matches_recompute(env: CoverageEnv) -> None:
    world = env.world
    assert world.covered_cells == int((world.covered & world.reachable).sum())
    rows, cols = world.covered.shape
    assert math.isclose(
        world.total_variation, reference.total_variation(world.covered), abs_tol=1e-6
    )
    assert np.array_equal(world.frontier, recompute_frontier(world.covered, world.known_obstacle))
    obs = env.config.observation
    channels = np.stack([world.covered, world.known_obstacle, world.frontier], axis=-1)
    fresh = build_pyramid(channels, world.pixel_cells, obs.scale_factor, obs.scales)
    for ours, theirs in zip(world.levels, fresh, strict=True):
        assert np.array_equal(ours, theirs)
    maps = np.empty((obs.scales * 3, obs.size, obs.size), dtype=np.uint8)
    world.observe_maps(maps)
    difference = np.abs(maps.astype(int) - reference.observation(world).astype(int))
    assert difference.max() <= 1  # the two differ only in float rounding


def test_incremental_maps_equal_a_full_recompute_after_many_steps() -> None:
    env = env_on(random_map(7))
    env.reset(seed=7)
    rng = np.random.default_rng(7)
    for _ in range(400):
        env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    assert_incremental_state_matches_recompute(env)


def test_outdoor_exploration_state_equals_a_full_recompute() -> None:
    env = CoverageEnv(scenario_config("outdoor"))
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(150):
        env.step(np.array([1.0, rng.uniform(-0.3, 0.3)], dtype=np.float32))
    assert env.world.pixel_cells == 2  # the 200 m map needs coarser pixels to fit the top scale
    assert_incremental_state_matches_recompute(env)


def test_coarsest_scale_reaches_across_the_map() -> None:
    for scenario in ("office", "warehouse", "outdoor"):
        env = CoverageEnv(scenario_config(scenario))
        env.reset(seed=0)
        world, obs = env.world, env.config.observation
        top_side = (
            world.pixel_cells * obs.scale_factor ** (obs.scales - 1) * obs.size * world.cell_size
        )
        rows, cols = world.truth.shape
        assert top_side / 2 >= math.hypot(rows, cols) * world.cell_size
