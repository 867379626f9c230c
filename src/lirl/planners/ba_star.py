"""BA* (Viet et al., 2013): boustrophedon motions, backtracking points, A* to the best one.

On the cell grid of :class:`lirl.planners.coverage_cells.CellGrid` (side D from the
swath), the robot repeats boustrophedon motion with the priority north,
south, east, west: it keeps moving north while the next cell is free and
unvisited, else south, else east, else west.  When no direction is open it
is at a critical point: the backtracking list holds visited cells next to
free unvisited cells (BA*'s corner criterion reduced to adjacency, which
keeps every cell that can start a new sweep); the best one is the nearest by
path length over free cells, reached by A*, and a new boustrophedon starts
there.  The route itself is planned by the driver's A* on the fine map.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from lirl.planners.coverage_cells import CellGrid, CellPlannerConfig
from lirl.planners.known_map import KnownMap

# North, south, east, west as (d_row, d_col); row = +y is north.
PRIORITY = ((1, 0), (-1, 0), (0, 1), (0, -1))


class BAStarPlanner:
    """A :class:`lirl.planners.driver.GoalSource` running BA* on the cell grid."""

    def __init__(self, config: CellPlannerConfig | None = None) -> None:
        self.config = config or CellPlannerConfig()
        self.grid: CellGrid | None = None
        self.visited = np.zeros((0, 0), dtype=bool)
        self.cell: tuple[int, int] = (0, 0)
        self._lost = False  # the last goal was given up: resume from the robot's cell

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        cfg = known.world.config
        size = self.config.cell_size(known.world.swath_width, cfg.coverage.mode)
        self.grid = CellGrid(known, size, (pose[0], pose[1]))
        self.visited = np.zeros(self.grid.shape, dtype=bool)
        self.cell = self.grid.index_of(pose[0], pose[1])
        self._lost = False
        self.visited[self.cell] = True

    def _open(self, i: int, j: int) -> bool:
        assert self.grid is not None
        return self.grid.inside(i, j) and not self.visited[i, j] and self.grid.is_free(i, j)

    def _boustrophedon_step(self) -> tuple[int, int] | None:
        i, j = self.cell
        for di, dj in PRIORITY:
            if self._open(i + di, j + dj):
                return i + di, j + dj
        return None

    def _best_backtracking_point(self) -> tuple[int, int] | None:
        """Nearest (by free-cell path) visited-or-reachable cell with an open neighbour."""
        assert self.grid is not None
        seen = np.zeros(self.grid.shape, dtype=bool)
        seen[self.cell] = True
        todo = deque([self.cell])
        while todo:
            i, j = todo.popleft()
            for di, dj in PRIORITY:
                a, b = i + di, j + dj
                if not self.grid.inside(a, b) or seen[a, b]:
                    continue
                seen[a, b] = True
                if not self.grid.is_free(a, b):
                    continue
                if not self.visited[a, b]:
                    return a, b  # the open cell next to backtracking point (i, j)
                todo.append((a, b))
        return None

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        assert self.grid is not None
        if self._lost:
            # Go on from where the robot is, not from the cell it failed to reach: that one
            # may lie beyond a wall, and a search from there found nothing (rl-cpp
            # train_5_9: the pattern ended at 34 % with 6,918 open cells left).
            self.cell = self.grid.index_of(pose[0], pose[1])
            self._lost = False
        while True:
            nxt = self._boustrophedon_step()
            if nxt is None:
                nxt = self._best_backtracking_point()
                if nxt is None:
                    return None
            self.visited[nxt] = True
            self.cell = nxt
            if self.grid.covered_fraction(*nxt) >= 0.98:
                continue
            target = self.grid.target(*nxt)
            if target is not None:
                return target

    def unreachable(self, goal: tuple[float, float]) -> None:
        assert self.grid is not None
        self.grid.failed[self.cell] = True
        self._lost = True

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False
