"""What the cell planners share: the cell size and the search for leftover cells.

Both Spiral-STC and BA* plan on :class:`lirl.planners.cell_grid.CellGrid` cells of
side D = swath × (1 − overlap) and, when their own pattern ends, look for the
nearest free cell that is still mostly uncovered (cells the sensor revealed
only after the pattern passed them, or ones cut off by partially known walls).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from lirl.planners.cell_grid import CellGrid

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
