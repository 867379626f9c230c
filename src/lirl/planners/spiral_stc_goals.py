"""Spiral-STC as a goal source: runs :class:`lirl.planners.spiral_stc.SpiralSTC`.

Sub-cells are :class:`lirl.planners.coverage_cells.CellGrid` cells (side D from the
swath, see :class:`lirl.planners.coverage_cells.CellPlannerConfig`), so 2D-cells
are 2D × 2D.  A sub-cell is free when the lidar has shown a place in it where
the robot fits; the sensor reveals neighbours as the robot moves, which is
the on-line setting of Gabriely & Rimon (2002).  When the spiral closes, any
cell revealed too late (or skipped because it was unknown when scanned) is
reached by a new spiral started from the nearest leftover cell, with the
2D-cells already in a tree kept out of the new one.
"""

from __future__ import annotations

import numpy as np

from lirl.planners.coverage_cells import CellGrid, CellPlannerConfig, nearest_leftover
from lirl.planners.known_map import KnownMap
from lirl.planners.spiral_stc import SpiralSTC

SKIP_COVERED = 0.98


class SpiralSTCPlanner:
    """On-line Spiral-STC with leftover spirals; a :class:`lirl.planners.driver.GoalSource`."""

    def __init__(self, config: CellPlannerConfig | None = None, leftovers: bool = True) -> None:
        """``leftovers``: start new spirals from leftover cells when the first closes.  Off
        when a :class:`lirl.planners.sweep.PaintSweep` follows: the sweep reaches the same
        cells with less travel (office seed 0, Spiral-STC: path efficiency 0.46 → 0.54 at equal
        coverage, 98.4 → 98.3 %)."""
        self.config = config or CellPlannerConfig()
        self.leftovers = leftovers
        self.grid: CellGrid | None = None
        self.stc: SpiralSTC | None = None
        self._current: tuple[int, int] | None = None
        self._tried = np.zeros((0, 0), dtype=bool)

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        cfg = known.world.config
        size = self.config.cell_size(known.world.swath_width, cfg.coverage.mode)
        self.grid = CellGrid(known, size, (pose[0], pose[1]))
        start = self.grid.index_of(pose[0], pose[1])
        self.stc = SpiralSTC(self.grid.shape, start, self.grid.is_free)
        self._current = start
        self._tried = np.zeros(self.grid.shape, dtype=bool)

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        assert self.grid is not None and self.stc is not None
        while True:
            cell = self.stc.next_free()
            if cell is None:
                if not self.leftovers:
                    return None
                here = self.grid.index_of(pose[0], pose[1])
                leftover = nearest_leftover(
                    self.grid, here, self.config.leftover_threshold, skip=self._tried
                )
                if leftover is None:
                    return None
                self._tried[leftover] = True
                self.stc = SpiralSTC(
                    self.grid.shape, leftover, self.grid.is_free, visited=self.stc.visited
                )
                cell = leftover
            if self.grid.covered_fraction(*cell) >= SKIP_COVERED:
                continue  # already swept (e.g. by a neighbour's pass): the spiral moves on
            target = self.grid.target(*cell)
            if target is not None:
                self._current = cell
                return target

    def unreachable(self, goal: tuple[float, float]) -> None:
        assert self.grid is not None
        if self._current is not None:
            self.grid.failed[self._current] = True

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False
