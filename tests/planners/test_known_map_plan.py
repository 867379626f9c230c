"""Every leg of a route KnownMap.plan returns is clear, wherever in its cell the goal lies."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from grid_reference import random_rooms

from lirl.planners.known_map import KnownMap


@pytest.mark.parametrize("seed", range(4))
def test_route_legs_are_clear_even_to_goals_on_cell_corners(seed: int) -> None:
    obstacles = ~random_rooms((40, 40), n_blocks=25, seed=seed)
    world = SimpleNamespace(
        known_obstacle=obstacles.astype(np.uint8),
        known_free=(~obstacles).astype(np.uint8),
        covered=np.zeros(obstacles.shape, dtype=np.uint8),
        cell_size=0.5,
    )
    known = KnownMap(world, clearance_m=0.8, sense_range_m=5.0)
    free = np.argwhere(known.blocked == 0)
    rng = np.random.default_rng(seed)
    start = known.centre_of(*free[0])
    checked = 0
    for r, c in free[rng.choice(len(free), size=60, replace=False)]:
        goal = (c * 0.5, r * 0.5)  # the cell's lower-left corner, touching its neighbours
        route = known.plan(start, goal)
        if route is None:
            continue
        checked += 1
        legs = np.vstack([start, route])
        assert np.allclose(legs[-1], goal)
        for a, b in zip(legs[:-1], legs[1:], strict=True):
            assert known.segment_clear(tuple(a), tuple(b)), f"leg {a}→{b} clips a blocked cell"
    assert checked >= 20
