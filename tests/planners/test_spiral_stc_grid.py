"""Spiral-STC as a grid algorithm, fed by a ground-truth reveal oracle."""

from __future__ import annotations

import numpy as np
import pytest
from grid_reference import bfs_distance, flood_fill, random_rooms

from lirl.planners.spiral_stc import SpiralSTC


def run_stc(free: np.ndarray, start: tuple[int, int]) -> tuple[list[tuple[int, int]], int]:
    """The sub-cells Spiral-STC drives through and its path length in sub-cell moves."""
    stc = SpiralSTC(free.shape, start, lambda i, j: bool(free[i, j]))
    visited, length, here = [start], 0, start
    while (nxt := stc.next_free()) is not None:
        d = bfs_distance(free, here, nxt)
        if d is None:
            continue  # a free sub-cell the robot cannot reach: skipped
        length += d
        here = nxt
        visited.append(nxt)
    length += bfs_distance(free, here, start) or 0  # the walk closes at its start
    return visited, length


@pytest.mark.parametrize(
    ("shape", "start"), [((20, 20), (0, 0)), ((16, 24), (7, 10)), ((9, 13), (4, 4))]
)
def test_free_grid_every_subcell_once_and_length_within_5_percent_of_nD(
    shape: tuple[int, int], start: tuple[int, int]
) -> None:
    free = np.ones(shape, dtype=bool)
    visited, length = run_stc(free, start)
    n = free.size
    assert set(visited) == {(i, j) for i in range(shape[0]) for j in range(shape[1])}
    if shape[0] % 2 == 0 and shape[1] % 2 == 0:
        assert len(visited) == n  # no sub-cell twice on a grid of whole 2D-cells
        assert abs(length - n) <= 0.05 * n
    else:  # the map edge cuts the last row or column of 2D-cells: partial cells
        assert length <= n + boundary_subcells(free)


def boundary_subcells(free: np.ndarray) -> int:
    """m of the (n + m)·D bound: free sub-cells sharing at least a point with an
    obstacle sub-cell or the edge of the area (Gabriely & Rimon 2002), i.e. with
    a non-free cell in their 8-neighbourhood."""
    pad = np.zeros((free.shape[0] + 2, free.shape[1] + 2), dtype=bool)
    pad[1:-1, 1:-1] = free
    all_free = np.ones_like(free)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            all_free &= pad[1 + di : pad.shape[0] - 1 + di, 1 + dj : pad.shape[1] - 1 + dj]
    return int((free & ~all_free).sum())


@pytest.mark.parametrize("seed", range(8))
def test_obstacles_reachable_set_matches_flood_fill_and_length_within_n_plus_m(seed: int) -> None:
    free = random_rooms((24, 30), n_blocks=14, seed=seed)
    start = tuple(int(v) for v in np.argwhere(free)[0])
    reach = flood_fill(free, start)
    visited, length = run_stc(free, start)
    covered = np.zeros_like(free)
    for p in visited:
        covered[p] = True
    assert np.array_equal(covered, reach), "Spiral-STC skipped reachable sub-cells"
    n = int(reach.sum())
    m = boundary_subcells(free & reach)
    assert length <= n + m


def test_runs_on_outdoor_sized_grid_without_recursion() -> None:
    free = random_rooms((400, 400), n_blocks=400, seed=3)
    start = tuple(int(v) for v in np.argwhere(free)[0])
    stc = SpiralSTC(free.shape, start, lambda i, j: bool(free[i, j]))
    count = 0
    while stc.next_free() is not None:
        count += 1
    assert count >= 0.9 * flood_fill(free, start).sum() - 1
