"""The map's edge is a wall: the lidar hits it, the robot learns it, the observation shows it."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lirl.world import kernels
from lirl.world.config import LidarConfig, ObstacleChange
from lirl.world.env import CoverageEnv
from lirl.world.grid import GroundTruthMap, edge_ring, uniform_terrain, with_edge_wall

from .conftest import CELL, small_config, walled_room

ROWS, COLS = 30, 40
START = (0.65, 1.55, math.pi)  # 0.55 m from the west edge wall, facing it
RANGE = 1.0


@pytest.fixture
def open_env(tmp_path: Path) -> CoverageEnv:
    """An empty map with no drawn border and a dense full-circle lidar of 1 m."""
    np.save(tmp_path / "open.npy", np.zeros((ROWS, COLS), dtype=np.uint8))
    lidar = LidarConfig(beams=720, observed_beams=16, max_range=RANGE)
    env = CoverageEnv(small_config(tmp_path / "open.npy", lidar=lidar))
    env.reset(seed=0, options={"start_pose": START})
    return env


def distance_to_edge_wall(x: float, y: float, angle: float) -> float:
    """Along ``angle`` from (x, y) to the inner faces of the one-cell edge wall, or the range."""
    dx, dy = math.cos(angle), math.sin(angle)
    faces = []
    if abs(dx) > 1e-12:
        faces.append(((COLS - 1) * CELL - x) / dx if dx > 0 else (CELL - x) / dx)
    if abs(dy) > 1e-12:
        faces.append(((ROWS - 1) * CELL - y) / dy if dy > 0 else (CELL - y) / dy)
    return min(min(faces), RANGE)


def test_first_scan_reads_the_analytic_distance_to_the_edge(open_env: CoverageEnv) -> None:
    world = open_env.world
    beams = world.config.lidar.beams
    angles = START[2] + 2 * math.pi * np.arange(beams) / beams
    expected = [distance_to_edge_wall(START[0], START[1], a) for a in angles]
    np.testing.assert_allclose(world.depths, expected, atol=1e-9)
    assert (world.depths < RANGE).sum() > beams // 4  # a good part of the scan hits the edge


def test_first_scan_reveals_the_edge_cells_in_range(open_env: CoverageEnv) -> None:
    world = open_env.world
    known = world.known_obstacle.astype(bool)
    assert np.all(edge_ring(known.shape)[known])  # nothing else is an obstacle
    # Every west-edge cell whose face is in range (with a cell of slack) was hit.
    reach = math.sqrt(RANGE**2 - (START[0] - CELL) ** 2) - CELL
    rows = np.arange(ROWS)
    in_range = np.abs((rows + 0.5) * CELL - START[1]) < reach
    assert known[in_range, 0].all()
    assert in_range.sum() >= 14
    assert not known[:, -1].any()  # the east edge is 3.3 m away, out of range


def test_the_observation_shows_the_edge_wall(open_env: CoverageEnv) -> None:
    """Facing the edge, the finest obstacle map is half-lit between the wall cell and free."""
    obs = open_env._observation()
    obstacles = obs["maps"][kernels.OBSTACLE]  # scale 0
    # Column 21 samples halfway between the edge cell (x < 0.1) and the free one beside it.
    assert np.all(obstacles[15:17, 21] == 128)
    assert np.all(obstacles[15:17, 20] == 0)
    level = open_env.world.levels[0][:ROWS, :COLS, kernels.OBSTACLE]
    np.testing.assert_array_equal(level, open_env.world.known_obstacle)


def test_a_drawn_border_is_kept_and_an_open_edge_is_walled() -> None:
    bordered = walled_room().astype(bool)
    assert with_edge_wall(bordered) is bordered
    open_grid = np.zeros((10, 12), dtype=bool)
    walled = GroundTruthMap(open_grid, CELL, uniform_terrain(open_grid.shape)).obstacles
    np.testing.assert_array_equal(walled, edge_ring(open_grid.shape))
    assert not open_grid.any()  # the caller's array is left alone


def test_removing_obstacles_never_opens_the_edge(tmp_path: Path) -> None:
    np.save(tmp_path / "room.npy", walled_room())
    everything = ObstacleChange(
        time=0.0, kind="remove", shape="rectangle", geometry=(-1.0, -1.0, 20.0, 20.0)
    )
    env = CoverageEnv(small_config(tmp_path / "room.npy", changes=(everything,)))
    env.reset(seed=0, options={"start_pose": (2.0, 3.0, 0.0)})
    env.step(np.zeros(2, dtype=np.float32))
    truth = env.world.truth.astype(bool)
    np.testing.assert_array_equal(truth, edge_ring(truth.shape))
