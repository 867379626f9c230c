"""Small random rooms: the first worlds of a training curriculum.

Sizes are in metres and scale with the robot, so the same curriculum data
serves the office scrubber (r = 0.6 m) and a vacuum-cleaner robot
(r = 0.15 m): an empty room of ~16–40 robot radii a side is the easy end of
the task, like rl-cpp's first training level (4.8 m rooms for a 0.15 m robot).
Obstacles keep a clearance of three radii from the walls and from each other,
so a room stays passable; what the robot still cannot reach is excluded from
coverage by the world's reachability check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lirl.world.grid import GroundTruthMap, uniform_terrain


@dataclass(frozen=True)
class RoomSpec:
    """How a random room is drawn; lengths in robot radii so one spec fits every robot."""

    min_side: float = 16.0
    max_side: float = 40.0
    max_obstacles: int = 0
    partition_probability: float = 0.0

    def __post_init__(self) -> None:
        if not 8.0 <= self.min_side <= self.max_side:
            raise ValueError(
                f"rooms: need 8 <= min_side <= max_side (in robot radii), "
                f"got min_side={self.min_side!r}, max_side={self.max_side!r}"
            )
        if not isinstance(self.max_obstacles, int) or self.max_obstacles < 0:
            raise ValueError(
                f"rooms: max_obstacles must be a non-negative integer, got {self.max_obstacles!r}"
            )
        if not 0.0 <= self.partition_probability <= 1.0:
            raise ValueError(
                f"rooms: partition_probability must be in [0, 1], "
                f"got {self.partition_probability!r}"
            )


EMPTY_ROOMS = RoomSpec(16.0, 40.0)
"""The first curriculum stage: empty rooms of 16–40 robot radii a side."""

FURNISHED_ROOMS = RoomSpec(16.0, 60.0, max_obstacles=6, partition_probability=0.5)
"""The second: up to 60 radii, up to six obstacles, half of them split by a wall with a door."""


def generate_room(
    rng: np.random.Generator, cell: float, robot_radius: float, spec: RoomSpec
) -> GroundTruthMap:
    """A walled rectangular room, optionally split by a wall with a door and furnished."""
    r = robot_radius
    width, height = (float(rng.uniform(spec.min_side, spec.max_side)) * r for _ in range(2))
    wall = max(cell, 0.5 * r)
    cols, rows = math.ceil((width + 2 * wall) / cell), math.ceil((height + 2 * wall) / cell)
    grid = np.zeros((rows, cols), dtype=np.bool_)
    thick = max(1, round(wall / cell))
    grid[:thick, :] = grid[-thick:, :] = True
    grid[:, :thick] = grid[:, -thick:] = True
    if rng.random() < spec.partition_probability:
        _partition(grid, rng, thick, door_cells=math.ceil(6 * r / cell))
    _scatter_obstacles(grid, rng, cell, r, int(rng.integers(0, spec.max_obstacles + 1)))
    return GroundTruthMap(grid, cell, uniform_terrain(grid.shape))


def _partition(grid: np.ndarray, rng: np.random.Generator, thick: int, door_cells: int) -> None:
    """A wall across the longer side at 35–65 % of it, with one door of six radii."""
    rows, cols = grid.shape
    vertical = cols >= rows
    length, across = (cols, rows) if vertical else (rows, cols)
    at = int(rng.uniform(0.35, 0.65) * length)
    span = across - 2 * thick
    if span <= door_cells + 2:
        return
    door = thick + int(rng.integers(0, span - door_cells + 1))
    band = slice(at, at + thick)
    opening = slice(door, door + door_cells)
    if vertical:
        grid[:, band] = True
        grid[opening, band] = False
    else:
        grid[band, :] = True
        grid[band, opening] = False


def _scatter_obstacles(
    grid: np.ndarray, rng: np.random.Generator, cell: float, r: float, count: int
) -> None:
    """Boxes and discs of one to three radii, three radii clear of walls and each other."""
    rows, cols = grid.shape
    clearance = math.ceil(3 * r / cell)
    for _ in range(count):
        half = math.ceil(float(rng.uniform(1.0, 3.0)) * r / (2 * cell))
        for _attempt in range(20):
            ci = int(rng.integers(half, max(half + 1, rows - half)))
            cj = int(rng.integers(half, max(half + 1, cols - half)))
            window = grid[
                max(ci - half - clearance, 0) : ci + half + clearance + 1,
                max(cj - half - clearance, 0) : cj + half + clearance + 1,
            ]
            if window.any():
                continue
            ii, jj = np.ogrid[-half : half + 1, -half : half + 1]
            shape = (ii * ii + jj * jj <= half * half) if rng.random() < 0.5 else True
            block = grid[ci - half : ci + half + 1, cj - half : cj + half + 1]
            block |= shape
            break
