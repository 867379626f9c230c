"""The closing sweep of the cell planners: reach what the cell pattern left uncovered.

A cell pattern (Spiral-STC, BA*) drives through cell targets D apart, so it
misses what only a pose pressed against the clearance limit can paint: the
band along walls and around obstacles (in the office, the cells 0.2–0.6 m
from a wall hold ~15 % of the reachable floor, and a third of them were
left) and slivers between passes.  The world counts a cell reachable when it
lies within the tool radius less half a cell of a feasible cell, so the sweep looks, on the
fine map, for the nearest unblocked cell whose tool disc still holds an
uncovered, seen-free cell, and drives there.  Cells the robot will paint at
the query pose anyway are ignored, so chained goals step along a wall instead
of creeping; a cell once aimed at is not aimed at again, so the sweep ends.

:class:`Phases` composes goal sources: the pattern first, then the sweep.
In exploration the sensor footprint depends on line of sight, so there the
closing sweep is frontier exploration instead (:func:`closing_sweep`).
"""

from __future__ import annotations

import numba
import numpy as np

from lirl.planners.driver import GoalSource
from lirl.planners.frontier import FrontierPlanner
from lirl.planners.known_map import KnownMap, bfs_expand, disk_offsets


@numba.njit(cache=True)
def nearest_paint_spot(
    blocked: np.ndarray,
    seen_free: np.ndarray,
    covered: np.ndarray,
    known_obstacle: np.ndarray,
    tried: np.ndarray,
    disc: np.ndarray,
    start: int,
    min_dist: int,
    query_r: float,
    query_c: float,
    skip_r2: float,
    min_gain: int,
    max_dist: int,
) -> int:
    """Flat index of the unblocked cell nearest ``start`` (4-connected BFS, ≥ ``min_dist`` steps)
    whose ``disc`` (offsets) holds at least ``min_gain`` seen-free, uncovered, non-obstacle,
    not yet ``tried`` cells farther than √``skip_r2`` cells from (``query_r``, ``query_c``);
    −1 if none within ``max_dist`` steps."""
    h, w = blocked.shape
    dist = np.full(h * w, -1, dtype=np.int32)
    queue = np.empty(h * w, dtype=np.int64)
    head, tail = 0, 1
    queue[0] = start
    dist[start] = 0
    while head < tail:
        cur = queue[head]
        head += 1
        if dist[cur] > max_dist:
            return -1
        r, c = cur // w, cur % w
        if dist[cur] >= min_dist:
            gain = 0
            for m in range(disc.shape[0]):
                a, b = r + disc[m, 0], c + disc[m, 1]
                if a < 0 or a >= h or b < 0 or b >= w:
                    continue
                if covered[a, b] or known_obstacle[a, b] or tried[a, b] or not seen_free[a, b]:
                    continue
                if (a + 0.5 - query_r) ** 2 + (b + 0.5 - query_c) ** 2 > skip_r2:
                    gain += 1
            if gain >= min_gain:
                return cur
        tail = bfs_expand(cur, blocked, seen_free, covered, dist, queue, tail)
    return -1


class PaintSweep:
    """A :class:`lirl.planners.driver.GoalSource`: drive to the nearest spot that still paints.

    For mowing (tool disc painting).  ``step_m`` is the least route length
    between two spots, so the sweep moves along a wall in strides, not cell by
    cell; ``settle_m`` is the tracking error allowed for: cells that close to
    the tool's edge at the query pose are not yet counted as painted.
    ``gains`` are the least new area a spot must offer, as shares of the tool
    disc: within ``local_m`` of route the wide strips come first, then the
    slivers, and only then does the robot travel to the nearest spot farther
    away — so it sweeps a wall in one run instead of zig-zagging over its band,
    and finishes a room before it leaves.  The cells a spot was chosen for are
    tried once: if tracking error leaves one unpainted, the sweep does not come
    back for it (returning costs far more than the sliver is worth).
    """

    def __init__(
        self,
        step_m: float = 0.5,
        settle_m: float = 0.05,
        gains: tuple[float, ...] = (0.1, 0.03),
        local_m: float = 3.0,
    ) -> None:
        if step_m <= 0 or settle_m < 0 or local_m <= 0 or not gains or min(gains) <= 0:
            raise ValueError("step_m, local_m and gains must be positive, settle_m non-negative")
        self.step_m = step_m
        self.settle_m = settle_m
        self.gains = gains
        self.local_m = local_m
        self.known: KnownMap | None = None
        self.tried = np.zeros((0, 0), dtype=np.uint8)
        self.disc = np.zeros((0, 2), dtype=np.int64)

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        self.known = known
        self.tried = np.zeros(known.shape, dtype=np.uint8)
        # Only cells the world can count: it calls a cell reachable within the tool radius
        # less half a cell of a feasible centre (lirl.world.state.reachable_cells).  With the
        # full radius the sweep chased a ring of cells no pose ever paints, along every wall,
        # and stalled (rl-cpp train_3_2, Spiral-STC: 98.6 %, 300 s without new coverage).
        # disk_offsets is strict (<): a hair more keeps the world's "≤" cells.
        reach = known.world.config.robot.tool_radius - 0.5 * known.cell
        self.disc = disk_offsets(reach + 1e-6, known.cell)

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        assert self.known is not None
        k = self.known
        start = k.free_cell_near(pose[0], pose[1])
        if start is None:
            return None
        r, c = start
        world = k.world
        skip = max(world.config.robot.tool_radius - self.settle_m, 0.0) / k.cell
        w = k.shape[1]
        min_dist = max(1, int(self.step_m / k.cell))
        local = int(self.local_m / k.cell)
        # Finish the neighbourhood (wide strips, then slivers) before travelling on.
        searches = [(g, local) for g in self.gains] + [(self.gains[-1], k.shape[0] * w)]
        found = -1
        for share, max_dist in searches:
            gain = max(1, int(round(share * self.disc.shape[0])))
            for reach in (min_dist, 1):
                found = nearest_paint_spot(
                    k.blocked,
                    world.known_free,
                    world.covered,
                    world.known_obstacle,
                    self.tried,
                    self.disc,
                    r * w + c,
                    reach,
                    pose[1] / k.cell,
                    pose[0] / k.cell,
                    skip * skip,
                    gain,
                    max_dist,
                )
                if found >= 0:
                    break
            if found >= 0:
                break
        if found < 0:
            return None
        fr, fc = divmod(found, w)
        rows, cols = fr + self.disc[:, 0], fc + self.disc[:, 1]
        keep = (rows >= 0) & (rows < k.shape[0]) & (cols >= 0) & (cols < w)
        self.tried[rows[keep], cols[keep]] = 1
        return k.centre_of(fr, fc)

    def unreachable(self, goal: tuple[float, float]) -> None:
        return None  # the cells it was chosen for are already marked tried

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return False


class Phases:
    """Goal sources run one after another: each until it has nothing left."""

    def __init__(self, *sources: GoalSource) -> None:
        if not sources:
            raise ValueError("Phases needs at least one goal source")
        self.sources = sources
        self.phase = 0

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        self.phase = 0
        for source in self.sources:
            source.reset(known, pose)

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        """The current source's goal; the last source is asked again at every call (the
        driver asks once more after forgetting its collision marks)."""
        while True:
            goal = self.sources[self.phase].next_goal(pose)
            if goal is not None or self.phase == len(self.sources) - 1:
                return goal
            self.phase += 1

    def unreachable(self, goal: tuple[float, float]) -> None:
        self.sources[self.phase].unreachable(goal)

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return self.sources[self.phase].goal_obsolete(goal)


class ClosingSweep:
    """The sweep that suits the world's coverage mode: :class:`PaintSweep` when mowing,
    :class:`lirl.planners.frontier.FrontierPlanner` when exploring."""

    def __init__(self) -> None:
        self.inner: GoalSource = PaintSweep()

    def reset(self, known: KnownMap, pose: tuple[float, float, float]) -> None:
        mowing = known.world.config.coverage.mode == "mowing"
        self.inner = PaintSweep() if mowing else FrontierPlanner()
        self.inner.reset(known, pose)

    def next_goal(self, pose: tuple[float, float, float]) -> tuple[float, float] | None:
        return self.inner.next_goal(pose)

    def unreachable(self, goal: tuple[float, float]) -> None:
        self.inner.unreachable(goal)

    def goal_obsolete(self, goal: tuple[float, float]) -> bool:
        return self.inner.goal_obsolete(goal)
