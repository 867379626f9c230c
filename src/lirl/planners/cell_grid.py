"""Coverage cells: a grid of square sub-cells of side D laid over the fine map.

Spiral-STC and BA* plan on cells whose side equals the swath the robot
sweeps (D = tool width when mowing, sensor swath when exploring), so that
driving through the centre of every cell covers the whole area.  The grid is
anchored at the robot's start so the robot starts on a cell centre.

A cell is *free* when some fine cell inside it is seen free and outside the
inflated obstacles; its *target* is such a fine cell closest to the cell's
centre.  Cells cut by a wall therefore still get visited as close to their
centre as the clearance allows, which is how the band along walls gets
covered (the partially occupied cells of Full Spiral-STC, Gabriely & Rimon
2002, §V).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from lirl.planners.known_map import KnownMap


@numba.njit(cache=True)
def cell_target(
    blocked: np.ndarray,
    seen_free: np.ndarray,
    r0: int,
    r1: int,
    c0: int,
    c1: int,
    rc: float,
    cc: float,
) -> int:
    """Flat index of the seen-free, unblocked fine cell of [r0, r1)×[c0, c1) nearest (rc, cc).

    −1 if there is none.
    """
    h, w = blocked.shape
    best = -1
    best_d = 1e18
    for r in range(max(r0, 0), min(r1, h)):
        for c in range(max(c0, 0), min(c1, w)):
            if blocked[r, c] or not seen_free[r, c]:
                continue
            d = (r + 0.5 - rc) ** 2 + (c + 0.5 - cc) ** 2
            if d < best_d:
                best_d = d
                best = r * w + c
    return best


class CellGrid:
    """Sub-cells of side ``size_m`` over a :class:`KnownMap`, row i = y, col j = x."""

    def __init__(self, known: KnownMap, size_m: float, start_xy: tuple[float, float]) -> None:
        if size_m <= 0:
            raise ValueError(f"cell size must be positive, got {size_m}")
        self.known = known
        self.size = size_m
        self.ox = start_xy[0] - size_m * math.floor(start_xy[0] / size_m)
        self.oy = start_xy[1] - size_m * math.floor(start_xy[1] / size_m)
        h, w = known.shape
        extent_y, extent_x = h * known.cell, w * known.cell
        self.shape = (
            int(math.ceil((extent_y - self.oy) / size_m + 0.5)) + 1,
            int(math.ceil((extent_x - self.ox) / size_m + 0.5)) + 1,
        )
        self.failed = np.zeros(self.shape, dtype=bool)  # unreachable when tried

    def index_of(self, x: float, y: float) -> tuple[int, int]:
        return int(math.floor((y - self.oy) / self.size + 0.5)), int(
            math.floor((x - self.ox) / self.size + 0.5)
        )

    def centre(self, i: int, j: int) -> tuple[float, float]:
        return self.ox + j * self.size, self.oy + i * self.size

    def inside(self, i: int, j: int) -> bool:
        return 0 <= i < self.shape[0] and 0 <= j < self.shape[1]

    def fine_span(self, i: int, j: int) -> tuple[int, int, int, int]:
        cs = self.known.cell
        x, y = self.centre(i, j)
        half = self.size / 2
        return (
            int(math.floor((y - half) / cs + 0.5)),
            int(math.floor((y + half) / cs + 0.5)),
            int(math.floor((x - half) / cs + 0.5)),
            int(math.floor((x + half) / cs + 0.5)),
        )

    def target(self, i: int, j: int) -> tuple[float, float] | None:
        """Where to drive to visit cell (i, j), or None if it is not (known) free."""
        if not self.inside(i, j) or self.failed[i, j]:
            return None
        r0, r1, c0, c1 = self.fine_span(i, j)
        x, y = self.centre(i, j)
        cs = self.known.cell
        k = cell_target(
            self.known.blocked, self.known.world.known_free, r0, r1, c0, c1, y / cs, x / cs
        )
        if k < 0:
            return None
        w = self.known.shape[1]
        r, c = divmod(k, w)
        if (r, c) == (int(math.floor(y / cs)), int(math.floor(x / cs))):
            return x, y  # the exact centre when it is free: straight, evenly spaced passes
        return self.known.centre_of(r, c)

    def is_free(self, i: int, j: int) -> bool:
        return self.target(i, j) is not None

    def covered_fraction(self, i: int, j: int) -> float:
        """Share of the cell's fine cells the world marks covered."""
        r0, r1, c0, c1 = self.fine_span(i, j)
        h, w = self.known.shape
        block = self.known.world.covered[max(r0, 0) : min(r1, h), max(c0, 0) : min(c1, w)]
        return float(block.mean()) if block.size else 1.0
