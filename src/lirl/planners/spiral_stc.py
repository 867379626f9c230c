"""On-line Spiral-STC (Gabriely & Rimon, ICRA 2002), iterative, with partial cells.

The area is divided into 2D-cells of 2×2 sub-cells of side D.  The robot grows
a spanning tree over 2D-cells as its sensor reveals them and circumnavigates
the tree counter-clockwise, keeping it on its left, i.e. "moving along the
right side of the tree edges".  At each sub-cell of a 2D-cell the robot would
next move counter-clockwise around the cell's centre (direction ``m``); the
direction to its right (``m`` turned clockwise) points into a neighbouring
2D-cell.  If that neighbour is already joined by a tree edge the robot crosses
into it; if it is new and free, a tree edge is added (the neighbour's parent is
the current cell) and the robot crosses; otherwise it moves on by ``m``.  This
local rule visits the neighbours of each new cell in counter-clockwise order
starting from its parent, exactly the scan of the recursive STC(w, x), but as a
loop with O(1) state per step — no recursion, so it runs on maps hundreds of
cells a side.  The walk ends back at the start sub-cell.

Partially occupied 2D-cells (Full Spiral-STC): a 2D-cell joins the tree when it
has a free sub-cell next to a free sub-cell of the current cell; sub-cells of
the circumnavigation that are occupied are skipped, and the robot goes to the
next free one by the shortest way, which may re-cross a sub-cell (the
``+ m·D`` of the (n + m)·D bound).

:class:`SpiralSTC` is the grid algorithm, fed by an ``is_free(i, j)`` oracle
over sub-cells (what the sensor has revealed); the planner that drives the
robot is :class:`SpiralSTCPlanner`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

# Directions in counter-clockwise order: E, N, W, S as (d_row, d_col); row = +y.
DIRS = ((0, 1), (1, 0), (0, -1), (-1, 0))
# Counter-clockwise move of each quadrant (q_row, q_col) around its 2D-cell's centre.
CCW_MOVE = {(0, 0): 0, (0, 1): 1, (1, 1): 2, (1, 0): 3}


class SpiralSTC:
    """Sub-cell sequence of on-line Spiral-STC over a sub-cell grid of ``shape``."""

    def __init__(
        self,
        shape: tuple[int, int],
        start: tuple[int, int],
        is_free: Callable[[int, int], bool],
        visited: np.ndarray | None = None,
    ) -> None:
        self.shape = shape
        self.is_free = is_free
        big = ((shape[0] + 1) // 2, (shape[1] + 1) // 2)
        self.visited = np.zeros(big, dtype=bool) if visited is None else visited
        self.edges = np.zeros((*big, 4), dtype=bool)  # tree edge from 2D-cell in direction d
        self.start = start
        self.pos = start
        self.visited[start[0] // 2, start[1] // 2] = True
        self.finished = False

    def _free_sub(self, i: int, j: int) -> bool:
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1] and self.is_free(i, j)

    def _joinable(self, cell: tuple[int, int], d: int) -> bool:
        """A new neighbour in direction d with a free sub-cell facing a free one of ``cell``."""
        ni, nj = cell[0] + DIRS[d][0], cell[1] + DIRS[d][1]
        if not (0 <= ni < self.visited.shape[0] and 0 <= nj < self.visited.shape[1]):
            return False
        if self.visited[ni, nj]:
            return False
        dr, dc = DIRS[d]
        for k in range(2):
            # The two sub-cell pairs straddling the shared side.
            if dr == 0:
                a = (2 * cell[0] + k, 2 * cell[1] + (1 if dc > 0 else 0))
            else:
                a = (2 * cell[0] + (1 if dr > 0 else 0), 2 * cell[1] + k)
            b = (a[0] + dr, a[1] + dc)
            if self._free_sub(*a) and self._free_sub(*b):
                return True
        return False

    def step(self) -> tuple[int, int] | None:
        """Advance one sub-cell along the circumnavigation; None once back at the start."""
        if self.finished:
            return None
        i, j = self.pos
        cell = (i // 2, j // 2)
        m = CCW_MOVE[(i % 2, j % 2)]
        right = (m + 3) % 4
        if self.edges[cell[0], cell[1], right]:
            d = right
        elif self._joinable(cell, right):
            ni, nj = cell[0] + DIRS[right][0], cell[1] + DIRS[right][1]
            self.visited[ni, nj] = True
            self.edges[cell[0], cell[1], right] = True
            self.edges[ni, nj, (right + 2) % 4] = True
            d = right
        else:
            d = m
        self.pos = (i + DIRS[d][0], j + DIRS[d][1])
        if self.pos == self.start:
            self.finished = True
            return None
        return self.pos

    def next_free(self) -> tuple[int, int] | None:
        """The next free sub-cell along the circumnavigation (occupied ones skipped)."""
        while True:
            p = self.step()
            if p is None:
                return None
            if self._free_sub(*p):
                return p
