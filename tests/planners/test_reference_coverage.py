"""BA* and frontier exploration cover what a brute-force reference says is reachable.

Two levels.  On sub-cell grids, BA*'s boustrophedon + backtracking logic is
fed a ground-truth oracle and the set of cells it visits must equal a plain
flood fill of the cells reachable from the start.  In the world, the cells a
planner covered on a small map are compared with a brute-force reachable set
(every cell checked against every obstacle cell, every feasible cell's disc
stamped), so a planner that skips reachable area fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from grid_reference import flood_fill, random_rooms

from lirl.evaluation.harness import run_episode
from lirl.planners.ba_star import BAStarPlanner
from lirl.world.config import CoverageConfig, EnvConfig
from lirl.world.env import CoverageEnv


class OracleGrid:
    """The slice of :class:`~lirl.planners.coverage_cells.CellGrid` BA* uses, from the truth."""

    def __init__(self, free: np.ndarray) -> None:
        self.free = free
        self.shape = free.shape
        self.failed = np.zeros(free.shape, dtype=bool)

    def inside(self, i: int, j: int) -> bool:
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1]

    def is_free(self, i: int, j: int) -> bool:
        return self.inside(i, j) and bool(self.free[i, j])

    def target(self, i: int, j: int) -> tuple[float, float] | None:
        return (float(j), float(i)) if self.is_free(i, j) else None

    def covered_fraction(self, i: int, j: int) -> float:
        return 0.0


def run_ba_star(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    planner = BAStarPlanner()
    planner.grid = OracleGrid(free)  # type: ignore[assignment]
    planner.visited = np.zeros(free.shape, dtype=bool)
    planner.cell = start
    planner.visited[start] = True
    seen = np.zeros(free.shape, dtype=bool)
    seen[start] = True
    for _ in range(4 * free.size):
        goal = planner.next_goal((0.0, 0.0, 0.0))
        if goal is None:
            return seen
        seen[int(goal[1]), int(goal[0])] = True
    raise AssertionError("BA* did not end")


@pytest.mark.parametrize("seed", range(8))
def test_ba_star_visits_exactly_the_flood_filled_cells(seed: int) -> None:
    free = random_rooms((24, 30), n_blocks=14, seed=seed)
    start = tuple(int(v) for v in np.argwhere(free)[len(np.argwhere(free)) // 2])
    assert np.array_equal(run_ba_star(free, start), flood_fill(free, start))


def brute_force_reachable(config: EnvConfig, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(reachable, obstacles) from first principles, independent of lirl.world's EDT code."""
    env = CoverageEnv(config)
    env.reset(seed=seed)
    world = env.world
    obst = world.truth.astype(bool)
    c = world.cell_size
    h, w = obst.shape
    # Feasible: every obstacle cell, and the outside of the map, at least r + √2·c away.
    pad = np.pad(obst, 1, constant_values=True)
    oi, oj = np.nonzero(pad)
    ii, jj = np.mgrid[0:h, 0:w]
    d2 = (ii[..., None] + 1 - oi) ** 2 + (jj[..., None] + 1 - oj) ** 2
    limit = (config.robot.radius + math.sqrt(2) * c) / c
    feasible = d2.min(axis=-1) >= limit * limit - 1e-9
    # The robot's component (8-connected flood fill), then every cell within reach of it.
    comp = np.zeros_like(feasible)
    todo = [world.start_cell]
    comp[world.start_cell] = True
    while todo:
        i, j = todo.pop()
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if 0 <= a < h and 0 <= b < w and feasible[a, b] and not comp[a, b]:
                    comp[a, b] = True
                    todo.append((a, b))
    mowing = config.coverage.mode == "mowing"
    # Within the tool radius (or sensing range) less half a cell, as docs/environment.md defines.
    reach = (config.robot.tool_radius if mowing else config.coverage.sensing_range) / c - 0.5
    reachable = np.zeros_like(feasible)
    k = int(reach) + 1
    for i, j in zip(*np.nonzero(comp), strict=True):
        a0, a1, b0, b1 = max(i - k, 0), min(i + k + 1, h), max(j - k, 0), min(j + k + 1, w)
        di, dj = np.mgrid[a0:a1, b0:b1]
        reachable[a0:a1, b0:b1] |= (di - i) ** 2 + (dj - j) ** 2 <= reach * reach + 1e-9
    reachable &= ~obst
    if not mowing:  # the sensor does not see into free space cut off from the start
        reachable &= flood_fill(~obst, world.start_cell)
    env.close()
    return reachable, obst


@pytest.fixture(scope="module")
def rooms_map(tmp_path_factory: pytest.TempPathFactory) -> str:
    grid = np.zeros((70, 100), dtype=np.uint8)  # 0.05 m/px: 5 m × 3.5 m
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    grid[:, 60:62] = 1
    grid[25:45, 60:62] = 0  # door to the side room
    grid[20:34, 20:30] = 1  # pillar
    grid[50:60, 75:85] = 1  # crate in the side room
    path = tmp_path_factory.mktemp("maps") / "rooms.npy"
    np.save(path, grid)
    return str(path)


@pytest.mark.parametrize(
    ("agent", "mode", "least"),
    [
        ("ba-star", "mowing", 97.0),
        ("spiral-stc", "mowing", 97.0),
        ("frontier", "exploration", 97.0),
    ],
)
def test_planner_covers_the_brute_force_reachable_set(
    agent: str, mode: str, least: float, rooms_map: str
) -> None:
    config = EnvConfig.from_map_file(
        rooms_map,
        0.05,
        start_pose=(0.5, 0.5, 0.0),
        coverage=CoverageConfig(mode=mode, sensing_range=0.6),  # type: ignore[arg-type]
    )
    reference, _ = brute_force_reachable(config, seed=0)
    env = CoverageEnv(config)
    env.reset(seed=0)
    assert np.array_equal(env.world.reachable.astype(bool), reference), "world ≠ brute force"
    env.close()
    result = run_episode(agent, config, seed=0, max_steps=6000)
    assert result["coverage"] >= least, f"{agent} skipped reachable area"
