"""Grid helpers shared by the planners: the planner's inflated map, line checks, A*.

Planners see only what the lidar revealed.  :class:`KnownMap` turns the
world's ``known_obstacle`` grid into ``blocked`` — cells where the robot's
centre may not go because a known obstacle cell's square lies closer than the
planning clearance (robot radius + collision margin + a small slack for
tracking error, the same test the world uses for a collision).  It is kept
incrementally: each update compares only the window the lidar can have
touched and stamps a precomputed disk around each newly seen obstacle cell.

The numeric kernels (stamping, segment checks, A* with octile heuristic on
the 8-connected grid, Hart, Nilsson & Raphael 1968) are small Numba
functions over arrays; unknown cells are traversable at a higher cost so the
planner is optimistic about space it has not seen yet but prefers seen space.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from lirl.world.kernels import dda_axis

UNKNOWN_COST = 3.0  # unseen cells cost 3× a seen one: optimistic, yet prefers seen space


def disk_offsets(clearance_m: float, cell_size_m: float) -> np.ndarray:
    """[K, 2] (drow, dcol) of cells whose centre is nearer than ``clearance_m`` to the origin's.

    Centre-to-centre distance, the world's own feasibility test
    (:func:`lirl.world.state.feasible_centres`): with clearance = radius +
    collision margin, ``blocked`` equals the world's infeasible set wherever
    the obstacles are known.
    """
    reach = int(math.ceil(clearance_m / cell_size_m)) + 1
    d = np.arange(-reach, reach + 1)
    dr, dc = np.meshgrid(d, d, indexing="ij")
    inside = np.hypot(dr, dc) * cell_size_m < clearance_m
    return np.stack([dr[inside], dc[inside]], axis=1).astype(np.int64)


@numba.njit(cache=True)
def stamp_disks(blocked: np.ndarray, rows: np.ndarray, cols: np.ndarray, off: np.ndarray) -> None:
    """Mark ``blocked`` around each (rows[k], cols[k]) with the offsets ``off``."""
    h, w = blocked.shape
    for k in range(rows.shape[0]):
        r0, c0 = rows[k], cols[k]
        for m in range(off.shape[0]):
            r = r0 + off[m, 0]
            c = c0 + off[m, 1]
            if 0 <= r < h and 0 <= c < w:
                blocked[r, c] = 1


@numba.njit(cache=True)
def bfs_expand(
    cur: int,
    blocked: np.ndarray,
    seen_free: np.ndarray,
    covered: np.ndarray,
    dist: np.ndarray,
    queue: np.ndarray,
    tail: int,
) -> int:
    """One breadth-first step over the known drivable cells: queue the unvisited 4-neighbours
    of flat cell ``cur`` that are unblocked and seen (free or covered); returns the new tail."""
    h, w = blocked.shape
    r, c = cur // w, cur % w
    for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        a, b = r + dr, c + dc
        if 0 <= a < h and 0 <= b < w:
            nxt = a * w + b
            if dist[nxt] < 0 and not blocked[a, b] and (seen_free[a, b] or covered[a, b]):
                dist[nxt] = dist[cur] + 1
                queue[tail] = nxt
                tail += 1
    return tail


@numba.njit(cache=True)
def segment_clear(blocked: np.ndarray, r0: float, c0: float, r1: float, c1: float) -> bool:
    """True if no cell the segment passes through is blocked; coordinates in cells (floor = index).

    Exact grid traversal (Amanatides & Woo, 1987): every cell the segment
    touches is visited once, so a sub-segment is never judged differently from
    the segment it lies on (the follower and the planner agree).
    """
    h, w = blocked.shape
    r, c = int(math.floor(r0)), int(math.floor(c0))
    r_end, c_end = int(math.floor(r1)), int(math.floor(c1))
    step_r, t_delta_r, t_max_r = dda_axis(r0, r1 - r0)
    step_c, t_delta_c, t_max_c = dda_axis(c0, c1 - c0)
    for _ in range(abs(r_end - r) + abs(c_end - c) + 3):
        if r < 0 or r >= h or c < 0 or c >= w or blocked[r, c]:
            return False
        if r == r_end and c == c_end:
            return True
        if abs(t_max_r - t_max_c) < 1e-9:
            # Through a cell corner: both side cells count (conservative, and
            # immune to rounding deciding which side the line passed).
            for rr, cc in ((r + step_r, c), (r, c + step_c)):
                if rr < 0 or rr >= h or cc < 0 or cc >= w or blocked[rr, cc]:
                    return False
            r += step_r
            c += step_c
            t_max_r += t_delta_r
            t_max_c += t_delta_c
        elif t_max_r < t_max_c:
            r += step_r
            t_max_r += t_delta_r
        else:
            c += step_c
            t_max_c += t_delta_c
    return True


@numba.njit(cache=True)
def _heap_push(keys: np.ndarray, vals: np.ndarray, size: int, key: float, val: int) -> int:
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@numba.njit(cache=True)
def _heap_pop(keys: np.ndarray, vals: np.ndarray, size: int) -> tuple[float, int, int]:
    key, val = keys[0], vals[0]
    size -= 1
    keys[0] = keys[size]
    vals[0] = vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        j = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            j = left + 1
        if keys[i] <= keys[j]:
            break
        keys[i], keys[j] = keys[j], keys[i]
        vals[i], vals[j] = vals[j], vals[i]
        i = j
    return key, val, size


@numba.njit(cache=True)
def astar(
    blocked: np.ndarray,
    seen_free: np.ndarray,
    start: int,
    goal: int,
    g: np.ndarray,
    came: np.ndarray,
    stamp: np.ndarray,
    generation: int,
    max_expansions: int,
) -> np.ndarray:
    """Cell path (flat indices, start..goal) on the 8-connected grid, or empty if none.

    ``g``, ``came`` and ``stamp`` are caller-owned buffers of the grid's size
    reused across calls (an entry counts only where ``stamp == generation``),
    so a search costs what it expands, not the size of the map.  The start
    cell is always allowed (the robot is there).
    """
    h, w = blocked.shape
    gr, gc = goal // w, goal % w
    cap = 1024
    keys = np.empty(cap, dtype=np.float64)
    vals = np.empty(cap, dtype=np.int64)
    size = 0
    g[start] = 0.0
    came[start] = -1
    stamp[start] = generation
    size = _heap_push(keys, vals, size, 0.0, start)
    dr8 = (0, 1, 0, -1, 1, 1, -1, -1)
    dc8 = (1, 0, -1, 0, 1, -1, 1, -1)
    expansions = 0
    found = False
    while size > 0:
        f, cur, size = _heap_pop(keys, vals, size)
        if cur == goal:
            found = True
            break
        r, c = cur // w, cur % w
        dr0, dc0 = abs(r - gr), abs(c - gc)
        h_cur = max(dr0, dc0) + (math.sqrt(2.0) - 1.0) * min(dr0, dc0)
        if f > g[cur] + h_cur + 1e-9:
            continue  # stale heap entry
        expansions += 1
        if expansions > max_expansions:
            break
        for k in range(8):
            nr, nc = r + dr8[k], c + dc8[k]
            if nr < 0 or nr >= h or nc < 0 or nc >= w or blocked[nr, nc]:
                continue
            if k >= 4 and (blocked[r, nc] or blocked[nr, c]):
                continue  # no corner cutting
            step = 1.0 if k < 4 else math.sqrt(2.0)
            if not seen_free[nr, nc]:
                step *= UNKNOWN_COST
            nxt = nr * w + nc
            cand = g[cur] + step
            if stamp[nxt] != generation or cand < g[nxt]:
                stamp[nxt] = generation
                g[nxt] = cand
                came[nxt] = cur
                dr1, dc1 = abs(nr - gr), abs(nc - gc)
                hn = max(dr1, dc1) + (math.sqrt(2.0) - 1.0) * min(dr1, dc1)
                if size >= cap:
                    cap *= 2
                    k2 = np.empty(cap, dtype=np.float64)
                    v2 = np.empty(cap, dtype=np.int64)
                    k2[:size] = keys[:size]
                    v2[:size] = vals[:size]
                    keys, vals = k2, v2
                size = _heap_push(keys, vals, size, cand + hn, nxt)
    if not found:
        return np.empty(0, dtype=np.int64)
    n = 1
    cur = goal
    while came[cur] != -1:
        cur = came[cur]
        n += 1
    out = np.empty(n, dtype=np.int64)
    cur = goal
    for i in range(n - 1, -1, -1):
        out[i] = cur
        cur = came[cur]
    return out


@numba.njit(cache=True)
def shortcut(blocked: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """Indices of a line-of-sight simplification of a cell path (greedy string pulling)."""
    n = rows.shape[0]
    keep = np.empty(n, dtype=np.int64)
    m = 0
    i = 0
    keep[m] = 0
    m += 1
    while i < n - 1:
        j = n - 1
        while j > i + 1 and not segment_clear(
            blocked, rows[i] + 0.5, cols[i] + 0.5, rows[j] + 0.5, cols[j] + 0.5
        ):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m]


class KnownMap:
    """The planner's view of the world: what the lidar revealed, inflated by the clearance.

    ``world`` is anything with ``known_obstacle``, ``known_free``, ``covered``
    ([H, W] uint8 grids, row = y, col = x) and ``cell_size``; only those
    revealed grids are read, never the ground truth.
    """

    def __init__(self, world: Any, clearance_m: float, sense_range_m: float) -> None:
        self.world = world
        self.cell = float(world.cell_size)
        self.clearance = clearance_m
        self.offsets = disk_offsets(clearance_m, self.cell)
        self.window = int(math.ceil(sense_range_m / self.cell)) + 2
        shape = world.known_obstacle.shape
        self.seen = np.zeros(shape, dtype=np.uint8)
        self.blocked = np.zeros(shape, dtype=np.uint8)
        self.bumped = False  # whether blocked holds collision marks (mark_bump)
        n = shape[0] * shape[1]
        self._g = np.zeros(n, dtype=np.float64)
        self._came = np.zeros(n, dtype=np.int64)
        self._stamp = np.zeros(n, dtype=np.int64)
        self._generation = 0
        self.refresh_all()

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape

    def refresh_all(self) -> None:
        """Re-stamp every known obstacle (used at reset)."""
        obs = self.world.known_obstacle
        self.blocked[:] = 0
        self.bumped = False
        self.seen[:] = obs
        rows, cols = np.nonzero(obs)
        stamp_disks(self.blocked, rows.astype(np.int64), cols.astype(np.int64), self.offsets)

    def update(self, x: float, y: float) -> bool:
        """Take in obstacles newly seen near (x, y); True if any were new."""
        r, c = self.cell_of(x, y)
        h, w = self.shape
        r0, r1 = max(0, r - self.window), min(h, r + self.window + 1)
        c0, c1 = max(0, c - self.window), min(w, c + self.window + 1)
        now = self.world.known_obstacle[r0:r1, c0:c1]
        new = now > self.seen[r0:r1, c0:c1]
        if not new.any():
            return False
        rows, cols = np.nonzero(new)
        self.seen[r0:r1, c0:c1] |= now
        stamp_disks(
            self.blocked, (rows + r0).astype(np.int64), (cols + c0).astype(np.int64), self.offsets
        )
        return True

    def mark_bump(self, pose: tuple[float, float, float], direction: float) -> None:
        """Block where a collision shows an obstacle the lidar has not (issue 9, §2).

        The world stopped the robot short of an infeasible centre within half a
        cell along its motion (``direction`` +1 forward, −1 backward), so the
        centres in a disc of the clearance's radius just beyond the pose are
        blocked — only those ahead of the robot and never its own cell, so it
        can still turn away and leave.  Without this memory a goal behind an
        unseen obstacle (the map's undrawn edge, say) was driven into again at
        every replan.  The driver also calls it where a route stopped making
        progress, facing the way on.
        """
        x, y, th = pose
        ux, uy = direction * math.cos(th), direction * math.sin(th)
        px, py = x + self.clearance * ux, y + self.clearance * uy
        r0, c0 = self.cell_of(px, py)
        reach = int(math.ceil(self.clearance / self.cell)) + 1
        h, w = self.shape
        rows = np.arange(max(0, r0 - reach), min(h, r0 + reach + 1))
        cols = np.arange(max(0, c0 - reach), min(w, c0 + reach + 1))
        if rows.size == 0 or cols.size == 0:
            return
        cy, cx = np.meshgrid((rows + 0.5) * self.cell, (cols + 0.5) * self.cell, indexing="ij")
        mark = ((cx - x) * ux + (cy - y) * uy > 0) & (np.hypot(cx - px, cy - py) < self.clearance)
        own_r, own_c = self.cell_of(x, y)
        mark &= ~((rows[:, None] == own_r) & (cols[None, :] == own_c))
        self.blocked[np.ix_(rows, cols)] |= mark.astype(np.uint8)
        self.bumped = self.bumped or bool(mark.any())

    def forget_bumps(self) -> bool:
        """Drop every collision mark, keeping what the lidar saw; True if there were any.

        Marks ahead of the robot in a narrow passage can seal it in with no route
        anywhere (BA* then gave up every goal and ended at 23 % of rl-cpp's
        ``train_5_9``); a goal that cannot be routed is tried once more without them
        (:meth:`plan`), and so is a goal source that has nothing left
        (:class:`lirl.planners.driver.GoalDriver`).
        """
        if not self.bumped:
            return False
        self.refresh_all()
        return True

    # geometry ------------------------------------------------------------
    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        return int(math.floor(y / self.cell)), int(math.floor(x / self.cell))

    def centre_of(self, r: int, c: int) -> tuple[float, float]:
        return (c + 0.5) * self.cell, (r + 0.5) * self.cell

    def inside(self, r: int, c: int) -> bool:
        h, w = self.shape
        return 0 <= r < h and 0 <= c < w

    def free(self, r: int, c: int) -> bool:
        """The centre may stand in cell (r, c) given what is known."""
        return self.inside(r, c) and not self.blocked[r, c]

    def segment_clear(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """True if the straight drive from a to b (metres) stays out of blocked cells."""
        cs = self.cell
        return bool(segment_clear(self.blocked, a[1] / cs, a[0] / cs, b[1] / cs, b[0] / cs))

    def plan(
        self, start: tuple[float, float], goal: tuple[float, float], max_expansions: int = 2_000_000
    ) -> np.ndarray | None:
        """Waypoints ([N, 2] metres, start excluded) from start to goal, or None if unreachable.

        A goal with no route is tried once more without the collision marks
        (:meth:`forget_bumps`): marks ahead of the robot in a narrow passage can
        seal it in, and every planner's routes must get that second chance.
        """
        path = self._plan(start, goal, max_expansions)
        if path is None and self.forget_bumps():
            path = self._plan(start, goal, max_expansions)
        return path

    def _plan(
        self, start: tuple[float, float], goal: tuple[float, float], max_expansions: int
    ) -> np.ndarray | None:
        if self.segment_clear(start, goal):
            return np.array([goal], dtype=np.float64)
        sr, sc = self.cell_of(*start)
        gr, gc = self.cell_of(*goal)
        if not (self.inside(sr, sc) and self.free(gr, gc)):
            return None
        prefix: list[tuple[float, float]] = []
        if self.blocked[sr, sc]:
            # Tracking error left the centre inside the inflation: step out first.
            found = self.nearest_free(sr, sc, radius=int(self.clearance / self.cell) + 3)
            if found is None:
                return None
            sr, sc = found
            prefix.append(self.centre_of(sr, sc))
        h, w = self.shape
        self._generation += 1
        cells = astar(
            self.blocked,
            self.world.known_free,
            sr * w + sc,
            gr * w + gc,
            self._g,
            self._came,
            self._stamp,
            self._generation,
            max_expansions,
        )
        if cells.size == 0:
            return None
        rows, cols = cells // w, cells % w
        keep = shortcut(self.blocked, rows.astype(np.float64), cols.astype(np.float64))
        pts = np.stack([(cols[keep] + 0.5) * self.cell, (rows[keep] + 0.5) * self.cell], axis=1)
        before = (float(pts[-2, 0]), float(pts[-2, 1])) if pts.shape[0] > 1 else start
        if self.segment_clear(before, goal):
            pts[-1] = goal
        else:  # the goal lies off its cell's centre (on a corner, say): through the centre
            pts = np.vstack([pts, [goal]])
        if pts.shape[0] > 1 and self.segment_clear(start, (float(pts[1, 0]), float(pts[1, 1]))):
            pts = pts[1:]  # else keep the start cell's centre: the pose is off-centre
        return np.vstack([np.array(prefix).reshape(-1, 2), pts]) if prefix else pts

    def free_cell_near(self, x: float, y: float) -> tuple[int, int] | None:
        """The robot's cell, or the nearest unblocked one when tracking error left it blocked."""
        r, c = self.cell_of(x, y)
        if self.free(r, c):
            return r, c
        return self.nearest_free(r, c, radius=int(self.clearance / self.cell) + 3)

    def nearest_free(self, r: int, c: int, radius: int) -> tuple[int, int] | None:
        """The unblocked cell nearest to (r, c) within ``radius`` cells, if any."""
        h, w = self.shape
        r0, r1 = max(0, r - radius), min(h, r + radius + 1)
        c0, c1 = max(0, c - radius), min(w, c + radius + 1)
        free = np.argwhere(self.blocked[r0:r1, c0:c1] == 0)
        if free.size == 0:
            return None
        d = (free[:, 0] + r0 - r) ** 2 + (free[:, 1] + c0 - c) ** 2
        k = int(np.argmin(d))
        return int(free[k, 0] + r0), int(free[k, 1] + c0)
