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

The cell planners also share the cell size (:class:`CellPlannerConfig`: side
D = swath × (1 − overlap)) and, when their own pattern ends, the search for the
nearest free cell still mostly uncovered (:func:`nearest_leftover`: cells the
sensor revealed only after the pattern passed them, or ones cut off by partially
known walls).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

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


DIRS4 = ((0, 1), (1, 0), (0, -1), (-1, 0))


@dataclass(frozen=True)
class CellPlannerConfig:
    """Cell sizing shared by the cell planners.

    The cell side follows the swath (tool width 2·r_c in mowing, sensor swath
    2·sensing range in exploration, ``world.swath_width``) shrunk by
    ``overlap``: adjacent passes then overlap by that share of the swath,
    which absorbs tracking error so that no strip between two passes is left
    uncovered, at the price of the same share of path efficiency.
    ``leftover_threshold`` is the covered share below which a cell still needs
    a visit after the pattern is done.
    """

    overlap_mowing: float = 0.1
    overlap_exploration: float = 0.3
    leftover_threshold: float = 0.5

    def __post_init__(self) -> None:
        for name in ("overlap_mowing", "overlap_exploration"):
            value = getattr(self, name)
            if not 0.0 <= value < 1.0:
                raise ValueError(f"{name} must be in [0, 1), got {value}")
        if not 0.0 < self.leftover_threshold <= 1.0:
            raise ValueError("leftover_threshold must be in (0, 1]")

    def cell_size(self, swath_width: float, mode: str) -> float:
        overlap = self.overlap_mowing if mode == "mowing" else self.overlap_exploration
        return swath_width * (1.0 - overlap)


def nearest_leftover(
    grid: CellGrid, start: tuple[int, int], threshold: float, skip: np.ndarray | None = None
) -> tuple[int, int] | None:
    """Breadth-first over free cells from ``start``: the first one covered below ``threshold``."""
    seen = np.zeros(grid.shape, dtype=bool)
    if not grid.inside(*start):
        return None
    seen[start] = True
    todo = deque([start])
    while todo:
        i, j = todo.popleft()
        eligible = (i, j) != start and (skip is None or not skip[i, j])
        if eligible and grid.covered_fraction(i, j) < threshold:
            return i, j
        for di, dj in DIRS4:
            a, b = i + di, j + dj
            if grid.inside(a, b) and not seen[a, b]:
                seen[a, b] = True
                if grid.is_free(a, b):
                    todo.append((a, b))
    return None
