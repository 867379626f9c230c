"""The closing sweep's spot search against a brute-force reference, and phase composition."""

from __future__ import annotations

import numpy as np
import pytest
from grid_reference import bfs_distance, flood_fill

from lirl.planners.known_map import disk_offsets
from lirl.planners.sweep import Phases, nearest_paint_spot
from lirl.world.scenarios import scenario_config


def brute_force_spot_distance(
    open_: np.ndarray, todo: np.ndarray, disc: np.ndarray, start: tuple[int, int], gain: int
) -> int | None:
    """Least BFS distance from ``start`` to an open cell whose disc holds ≥ ``gain`` todo cells."""
    h, w = open_.shape
    dist = np.full(open_.shape, -1)
    dist[start] = 0
    frontier, d = [start], 0
    while frontier:
        for r, c in frontier:
            cells = [(r + a, c + b) for a, b in disc if 0 <= r + a < h and 0 <= c + b < w]
            if sum(bool(todo[p]) for p in cells) >= gain:
                return d
        nxt = []
        for r, c in frontier:
            for a, b in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if 0 <= a < h and 0 <= b < w and open_[a, b] and dist[a, b] < 0:
                    dist[a, b] = d + 1
                    nxt.append((a, b))
        frontier, d = nxt, d + 1
    return None


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("gain", [1, 4])
def test_spot_is_a_nearest_cell_whose_disc_still_paints(seed: int, gain: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = 30, 36
    blocked = (rng.random((h, w)) < 0.25).astype(np.uint8)
    seen = (rng.random((h, w)) < 0.9).astype(np.uint8)
    covered = ((rng.random((h, w)) < 0.85) & (seen == 1)).astype(np.uint8)
    obstacle = (rng.random((h, w)) < 0.05).astype(np.uint8)
    tried = (rng.random((h, w)) < 0.1).astype(np.uint8)
    start = (h // 2, w // 2)
    blocked[start], seen[start] = 0, 1
    disc = disk_offsets(2.0 + 1e-6, 1.0)
    todo = (seen == 1) & (covered == 0) & (obstacle == 0) & (tried == 0)
    open_ = (blocked == 0) & ((seen == 1) | (covered == 1))
    found = nearest_paint_spot(
        blocked, seen, covered, obstacle, tried, disc, start[0] * w + start[1], 0, -99.0, -99.0,
        0.0, gain, h * w,
    )  # fmt: skip
    expected = brute_force_spot_distance(open_, todo, disc, start, gain)
    if expected is None:
        assert found == -1
        return
    r, c = divmod(found, w)
    assert flood_fill(open_, start)[r, c]
    cells = [(r + a, c + b) for a, b in disc if 0 <= r + a < h and 0 <= c + b < w]
    assert sum(bool(todo[p]) for p in cells) >= gain
    assert bfs_distance(open_, start, (r, c)) == expected, "a qualifying cell lies nearer"


def test_cells_near_the_query_pose_and_tried_cells_are_not_targets() -> None:
    blocked = np.zeros((9, 9), dtype=np.uint8)
    seen = np.ones((9, 9), dtype=np.uint8)
    covered = np.ones((9, 9), dtype=np.uint8)
    covered[4, 8] = 0  # one uncovered cell, 4 cells east of the query at (4, 4)
    none = np.zeros((9, 9), dtype=np.uint8)
    disc = disk_offsets(1.0 + 1e-6, 1.0)
    args = (blocked, seen, covered, none)
    spot = nearest_paint_spot(*args, none, disc, 4 * 9 + 4, 0, 4.5, 4.5, 0.0, 1, 81)
    assert divmod(spot, 9) == (4, 7)  # the nearest cell whose disc reaches it
    # Within √skip_r2 of the query pose it counts as painted already.
    assert nearest_paint_spot(*args, none, disc, 4 * 9 + 4, 0, 4.5, 4.5, 25.0, 1, 81) == -1
    tried = none.copy()
    tried[4, 8] = 1
    assert nearest_paint_spot(*args, tried, disc, 4 * 9 + 4, 0, 4.5, 4.5, 0.0, 1, 81) == -1
    assert nearest_paint_spot(*args, none, disc, 4 * 9 + 4, 0, 4.5, 4.5, 0.0, 1, 2) == -1


class ListSource:
    def __init__(self, goals: list[tuple[float, float]]) -> None:
        self.goals = list(goals)
        self.lost: list[tuple[float, float]] = []

    def reset(self, known: object, pose: tuple[float, float, float]) -> None:
        return None

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        return self.goals.pop(0) if self.goals else None

    def unreachable(self, goal: tuple[float, float]) -> None:
        self.lost.append(goal)

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False


def test_phases_run_each_source_until_it_is_empty() -> None:
    a, b = ListSource([(1.0, 1.0)]), ListSource([(2.0, 2.0), (3.0, 3.0)])
    phases = Phases(a, b)
    pose = (0.0, 0.0, 0.0)
    assert phases.next_goal(pose) == (1.0, 1.0)
    assert phases.next_goal(pose) == (2.0, 2.0)
    phases.unreachable((2.0, 2.0))
    assert b.lost == [(2.0, 2.0)] and not a.lost
    assert phases.next_goal(pose) == (3.0, 3.0)
    assert phases.next_goal(pose) is None


def test_the_sweep_counts_only_cells_the_world_can_count() -> None:
    """Its disc is the world's reach (tool radius less half a cell, world.state.reachable_cells):
    a cell beyond it is never painted, and chasing such cells along every wall stalled runs."""
    from lirl.planners.known_map import KnownMap
    from lirl.planners.sweep import PaintSweep
    from lirl.world.env import CoverageEnv

    env = CoverageEnv(scenario_config("office", map_seed=0))
    env.reset(seed=0)
    world = env.world
    known = KnownMap(world, world.config.robot.radius + world.collision_margin, 10.0)
    sweep = PaintSweep()
    sweep.reset(known, tuple(world.pose))
    reach = world.config.robot.tool_radius - 0.5 * known.cell
    distance = np.hypot(sweep.disc[:, 0], sweep.disc[:, 1]) * known.cell
    assert distance.max() <= reach + 1e-9
    assert distance.max() > reach - known.cell, "the disc lost cells the world does count"
