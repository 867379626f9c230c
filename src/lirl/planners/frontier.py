"""Frontier-based exploration (Yamauchi, 1997) for the exploration mode.

A frontier cell is an uncovered cell, not a known obstacle, next to a
covered one: the edge of what the sensor has swept.  The robot drives to
the nearest reachable frontier, found by breadth-first search over the
known-free, unblocked fine cells from the robot (so the first one found is
the nearest by path, and unreachable frontiers are never chosen); a
frontier the driver cannot reach is blacklisted with a disc around it.  A
goal is dropped as soon as it gets covered — the sensor reached it before
the robot did — and the next frontier is searched.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from lirl.planners.known_map import KnownMap, bfs_expand


@numba.njit(cache=True)
def nearest_frontier(
    blocked: np.ndarray,
    seen_free: np.ndarray,
    covered: np.ndarray,
    known_obstacle: np.ndarray,
    banned: np.ndarray,
    start: int,
    min_dist: int,
) -> int:
    """Flat index of the nearest unblocked cell next to a frontier, ≥ ``min_dist`` steps away."""
    h, w = blocked.shape
    dist = np.full(h * w, -1, dtype=np.int32)
    queue = np.empty(h * w, dtype=np.int64)
    head, tail = 0, 0
    queue[tail] = start
    tail += 1
    dist[start] = 0
    while head < tail:
        cur = queue[head]
        head += 1
        r, c = cur // w, cur % w
        if dist[cur] >= min_dist and not banned[r, c]:
            for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                a, b = r + dr, c + dc
                if 0 <= a < h and 0 <= b < w and not covered[a, b] and not known_obstacle[a, b]:
                    return cur
        tail = bfs_expand(cur, blocked, seen_free, covered, dist, queue, tail)
    return -1


class FrontierPlanner:
    """A :class:`lirl.planners.driver.GoalSource` driving to the nearest frontier."""

    def __init__(self, blacklist_radius_m: float = 1.0) -> None:
        self.blacklist_radius_m = blacklist_radius_m
        self.known: KnownMap | None = None
        self.banned = np.zeros((0, 0), dtype=np.uint8)
        self._goal_cell: tuple[int, int] | None = None
        self._covered_at_amnesty = -1

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        self.known = known
        self.banned = np.zeros(known.shape, dtype=np.uint8)
        self._covered_at_amnesty = -1

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        assert self.known is not None
        k = self.known
        start = k.free_cell_near(pose[0], pose[1])
        if start is None:
            return None
        r, c = start
        w = k.shape[1]
        world = k.world
        # Aim a little way off so that a frontier at the robot's feet is not re-picked.
        min_dist = max(1, int(0.5 * world.config.robot.radius / k.cell))
        grids = (k.blocked, world.known_free, world.covered, world.known_obstacle, self.banned)
        found = self._nearest(grids, r * w + c, min_dist)
        if found < 0 and self._amnesty():
            found = self._nearest(grids, r * w + c, min_dist)
        if found < 0:
            return None
        self._goal_cell = divmod(found, w)
        return k.centre_of(*self._goal_cell)

    @staticmethod
    def _nearest(grids: tuple[np.ndarray, ...], start: int, min_dist: int) -> int:
        blocked, seen_free, covered, known_obstacle, banned = grids
        for reach in (min_dist, 0):  # a frontier at the robot's feet only as a last resort
            found = nearest_frontier(
                blocked, seen_free, covered, known_obstacle, banned, start, reach
            )
            if found >= 0:
                return int(found)
        return -1

    def _amnesty(self) -> bool:
        """Lift the blacklist when nothing else is left, once per gain in coverage: a goal
        given up mid-route (issue 9's bounds) is often reachable from where the robot is
        now, and a 1 m ban disc covers much of a small room (frontier ended at 40.8 % of
        rl-cpp's ``train_1_4`` with every frontier banned).  The collision marks are the
        driver's to forget (:class:`lirl.planners.driver.GoalDriver` asks again without
        them when no frontier is left)."""
        assert self.known is not None
        covered = int(self.known.world.covered_cells)
        if not self.banned.any() or covered <= self._covered_at_amnesty:
            return False
        self._covered_at_amnesty = covered
        self.banned[:] = 0
        return True

    def unreachable(self, goal: tuple[float, float]) -> None:
        assert self.known is not None
        k = self.known
        r, c = k.cell_of(*goal)
        rad = int(math.ceil(self.blacklist_radius_m / k.cell))
        self.banned[max(0, r - rad) : r + rad + 1, max(0, c - rad) : c + rad + 1] = 1

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        """The goal's frontier is gone: every neighbour of the goal cell is now covered."""
        assert self.known is not None
        r, c = self.known.cell_of(*goal)
        cov = self.known.world.covered
        obs = self.known.world.known_obstacle
        h, w = cov.shape
        for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            a, b = r + dr, c + dc
            if 0 <= a < h and 0 <= b < w and not cov[a, b] and not obs[a, b]:
                return False
        return True
