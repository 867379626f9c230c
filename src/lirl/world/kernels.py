"""Hot numeric kernels of the coverage world, as small pure Numba functions over arrays.

Every per-step cost here is local — it depends on the robot's speed, tool
and sensor range, never on the map's size — which is what lets a 200 m
outdoor map step as fast as a 50 m office (issue 2, "Speed").

Conventions: grids are indexed ``[row, col]``; a point ``(x, y)`` in metres
lies in cell ``(floor(y / cell), floor(x / cell))``; headings are measured
from +x towards +y. Change logs are flat int64 arrays of cell indices
``row * cols + col`` whose first ``count`` entries are valid.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Channels of the observation maps and of the count pyramid.
COVERAGE, OBSTACLE, FRONTIER = 0, 1, 2
CHANNELS = 3
FLOOR_OFFSET = 1 << 20


@njit(cache=True)
def total_variation(grid: np.ndarray, r0: int, r1: int, c0: int, c1: int) -> float:
    """Isotropic discrete TV (§3.1.3) of the terms whose base cell lies in ``[r0, r1) × [c0, c1)``.

    Σ sqrt((x[i+1,j] − x[i,j])² + (x[i,j+1] − x[i,j])²), differences past the
    last row or column taken as zero (Neumann boundary).
    """
    rows, cols = grid.shape
    r0 = max(r0, 0)
    c0 = max(c0, 0)
    r1 = min(r1, rows)
    c1 = min(c1, cols)
    total = 0.0
    for i in range(r0, r1):
        for j in range(c0, c1):
            here = float(grid[i, j])
            down = float(grid[i + 1, j]) - here if i + 1 < rows else 0.0
            right = float(grid[i, j + 1]) - here if j + 1 < cols else 0.0
            if down != 0.0 or right != 0.0:
                total += math.sqrt(down * down + right * right)
    return total


@njit(cache=True)
def is_feasible(feasible: np.ndarray, x: float, y: float, inv_cell: float) -> bool:
    """True if a robot centred anywhere in the cell of ``(x, y)`` is collision-free."""
    if x < 0.0 or y < 0.0:
        return False
    i = int(y * inv_cell)
    j = int(x * inv_cell)
    if i >= feasible.shape[0] or j >= feasible.shape[1]:
        return False
    return feasible[i, j] != 0


@njit(cache=True)
def sweep_motion(
    pose: np.ndarray,
    v: float,
    w: float,
    dt: float,
    feasible: np.ndarray,
    speed_factor: np.ndarray,
    cell: float,
    track: np.ndarray,
) -> tuple[int, bool, float]:
    """Integrate unicycle motion over ``dt`` in sub-steps no longer than half a cell.

    Every sub-step end is checked against the feasibility grid, whose
    infeasible band around an obstacle is wider than a cell, so no wall can
    be tunnelled through at any speed. On a collision the robot stays at the
    last feasible sub-step, but still turns by the whole ω·dt: a circular robot's
    footprint does not change as it turns, so a wall never blocks the rotation
    (freezing the heading too left a robot that pushes forward while turning stuck
    against the wall for good). ``pose`` is updated in place; sub-step positions
    are written to ``track`` (rows of x, y). Returns (points, collided, length).
    """
    inv_cell = 1.0 / cell
    x, y, theta = pose[0], pose[1], pose[2]
    reach = abs(v) * dt
    steps = max(1, int(math.ceil(reach / (0.5 * cell))))
    steps = min(steps, track.shape[0] - 1)
    h = dt / steps
    track[0, 0] = x
    track[0, 1] = y
    length = 0.0
    collided = False
    points = 1
    for k in range(steps):
        i = min(max(int(y * inv_cell), 0), speed_factor.shape[0] - 1)
        j = min(max(int(x * inv_cell), 0), speed_factor.shape[1] - 1)
        speed = v * speed_factor[i, j]
        turn = w * h
        if abs(turn) < 1e-9:
            nx = x + speed * h * math.cos(theta)
            ny = y + speed * h * math.sin(theta)
        else:
            radius = speed / w
            nx = x + radius * (math.sin(theta + turn) - math.sin(theta))
            ny = y - radius * (math.cos(theta + turn) - math.cos(theta))
        if not is_feasible(feasible, nx, ny, inv_cell):
            collided = True
            theta += turn * (steps - k)  # this sub-step's turn and the ones left, in place
            break
        length += abs(speed) * h
        x, y = nx, ny
        theta += turn
        track[points, 0] = x
        track[points, 1] = y
        points += 1
    pose[0] = x
    pose[1] = y
    pose[2] = math.atan2(math.sin(theta), math.cos(theta))
    return points, collided, length


@njit(cache=True)
def paint_disc(
    covered: np.ndarray,
    reachable: np.ndarray,
    x: float,
    y: float,
    radius: float,
    cell: float,
    log: np.ndarray,
    count: int,
) -> int:
    """Cover every reachable cell whose centre lies within ``radius`` of ``(x, y)``.

    Newly covered cells are appended to ``log``; returns the new log length.
    """
    rows, cols = covered.shape
    r0 = max(int(math.floor((y - radius) / cell)), 0)
    r1 = min(int(math.floor((y + radius) / cell)), rows - 1)
    c0 = max(int(math.floor((x - radius) / cell)), 0)
    c1 = min(int(math.floor((x + radius) / cell)), cols - 1)
    r2 = radius * radius
    for i in range(r0, r1 + 1):
        dy = (i + 0.5) * cell - y
        for j in range(c0, c1 + 1):
            dx = (j + 0.5) * cell - x
            if dx * dx + dy * dy <= r2 and reachable[i, j] != 0 and covered[i, j] == 0:
                covered[i, j] = 1
                if count < log.shape[0]:
                    log[count] = i * cols + j
                    count += 1
    return count


@njit(cache=True)
def dda_axis(start: float, direction: float) -> tuple[int, float, float]:
    """Amanatides–Woo set-up along one axis (coordinates in cells).

    Returns (step, ray length per cell, ray length to the first cell face);
    a zero direction never crosses a face (infinite lengths).
    """
    if direction == 0.0:
        return -1, math.inf, math.inf
    t_delta = abs(1.0 / direction)
    cell = math.floor(start)
    if direction > 0:
        return 1, t_delta, (cell + 1 - start) * t_delta
    return -1, t_delta, (start - cell) * t_delta


@njit(cache=True)
def cast_ray(
    obstacles: np.ndarray,
    x: float,
    y: float,
    angle: float,
    max_range: float,
    cell: float,
    passed: np.ndarray,
) -> tuple[float, int, int, int]:
    """Trace a ray from ``(x, y)`` along ``angle`` to the first obstacle cell (Amanatides–Woo DDA).

    The flat indices of the free cells the ray enters within ``max_range``
    are written to ``passed``. Returns (distance, hit row, hit col, cells
    passed); the row is −1 when nothing was hit within range (distance =
    max_range) and −2 when the ray left the map at ``distance``.
    """
    rows, cols = obstacles.shape
    gx = x / cell
    gy = y / cell
    dx = math.cos(angle)
    dy = math.sin(angle)
    j = int(math.floor(gx))
    i = int(math.floor(gy))
    limit = max_range / cell
    step_j, t_delta_x, t_max_x = dda_axis(gx, dx)
    step_i, t_delta_y, t_max_y = dda_axis(gy, dy)
    t = 0.0
    n = 0
    capacity = passed.shape[0]
    while t < limit:
        if i < 0 or j < 0 or i >= rows or j >= cols:
            return t * cell, -2, -2, n
        if obstacles[i, j]:
            return t * cell, i, j, n
        if n < capacity:
            passed[n] = i * cols + j
            n += 1
        if t_max_x < t_max_y:
            t = t_max_x
            t_max_x += t_delta_x
            j += step_j
        else:
            t = t_max_y
            t_max_y += t_delta_y
            i += step_i
    return max_range, -1, -1, n


@njit(cache=True)
def scan_lidar(
    truth: np.ndarray,
    known_obstacle: np.ndarray,
    known_free: np.ndarray,
    pose: np.ndarray,
    beams: int,
    field_of_view: float,
    max_range: float,
    cell: float,
    depths: np.ndarray,
    passed: np.ndarray,
    added: np.ndarray,
    removed: np.ndarray,
) -> tuple[int, int]:
    """Cast the lidar's beams, write depths, and update what the robot knows of the map.

    Cells a beam crosses become known free; a known obstacle a beam now
    crosses was removed (§4.3.3) and is cleared; the cell a beam stops in
    becomes a known obstacle. Returns how many cells were ``added`` to and
    ``removed`` from the known-obstacle map (their indices are logged).
    """
    cols = truth.shape[1]
    flat_free = known_free.reshape(-1)
    flat_obstacle = known_obstacle.reshape(-1)
    x, y, heading = pose[0], pose[1], pose[2]
    full_circle = field_of_view >= 2.0 * math.pi - 1e-9
    spacing = field_of_view / beams if full_circle else field_of_view / max(beams - 1, 1)
    first = heading if full_circle else heading - 0.5 * field_of_view
    n_added = 0
    n_removed = 0
    for b in range(beams):
        angle = first + b * spacing
        distance, hit_i, hit_j, n = cast_ray(truth, x, y, angle, max_range, cell, passed)
        depths[b] = distance
        for k in range(n):
            index = passed[k]
            flat_free[index] = 1
            if flat_obstacle[index] != 0:
                flat_obstacle[index] = 0
                if n_removed < removed.shape[0]:
                    removed[n_removed] = index
                    n_removed += 1
        if hit_i >= 0 and known_obstacle[hit_i, hit_j] == 0:
            known_obstacle[hit_i, hit_j] = 1
            if n_added < added.shape[0]:
                added[n_added] = hit_i * cols + hit_j
                n_added += 1
    return n_added, n_removed


@njit(cache=True)
def paint_visible(
    truth: np.ndarray,
    covered: np.ndarray,
    reachable: np.ndarray,
    x: float,
    y: float,
    sensing_range: float,
    rays: int,
    cell: float,
    passed: np.ndarray,
    log: np.ndarray,
    count: int,
) -> int:
    """Exploration coverage: cover the reachable cells in line of sight within ``sensing_range``."""
    flat_covered = covered.reshape(-1)
    flat_reachable = reachable.reshape(-1)
    for b in range(rays):
        angle = 2.0 * math.pi * b / rays
        _, _, _, n = cast_ray(truth, x, y, angle, sensing_range, cell, passed)
        for k in range(n):
            index = passed[k]
            if flat_reachable[index] != 0 and flat_covered[index] == 0:
                flat_covered[index] = 1
                if count < log.shape[0]:
                    log[count] = index
                    count += 1
    return count


@njit(cache=True)
def seen_from_cells(
    truth: np.ndarray, rows: np.ndarray, cols: np.ndarray, sensing_range: float, cell: float
) -> np.ndarray:
    """[H, W] uint8: the cells the coverage sensor sees from some of the given cell centres.

    The same rays as :func:`paint_visible` (one per 0.7 cell of arc at the range),
    so a cell counted here is one a robot standing there can paint.
    """
    seen = np.zeros(truth.shape, dtype=np.uint8)
    flat = seen.reshape(-1)
    rays = int(math.ceil(2.0 * math.pi * sensing_range / (0.7 * cell)))
    passed = np.zeros(2 * int(sensing_range / cell) + 4, dtype=np.int64)
    for k in range(rows.shape[0]):
        x, y = (cols[k] + 0.5) * cell, (rows[k] + 0.5) * cell
        for b in range(rays):
            _, _, _, n = cast_ray(
                truth, x, y, 2.0 * math.pi * b / rays, sensing_range, cell, passed
            )
            for m in range(n):
                flat[passed[m]] = 1
    return seen


@njit(cache=True)
def is_frontier(covered: np.ndarray, known_obstacle: np.ndarray, i: int, j: int) -> bool:
    """A frontier cell is uncovered, not a known obstacle, and 4-adjacent to a covered cell."""
    if covered[i, j] != 0 or known_obstacle[i, j] != 0:
        return False
    rows, cols = covered.shape
    return (
        (i > 0 and covered[i - 1, j] != 0)
        or (i + 1 < rows and covered[i + 1, j] != 0)
        or (j > 0 and covered[i, j - 1] != 0)
        or (j + 1 < cols and covered[i, j + 1] != 0)
    )


@njit(cache=True)
def add_to_pyramid(
    levels: tuple, channel: int, i: int, j: int, delta: int, base: int, factor: int
) -> None:
    """Add ``delta`` to the count of every pyramid cell above grid cell ``(i, j)``."""
    block = base
    for level in levels:
        level[i // block, j // block, channel] += delta
        block *= factor


@njit(cache=True)
def refresh_frontier(
    covered: np.ndarray,
    known_obstacle: np.ndarray,
    frontier: np.ndarray,
    levels: tuple,
    i: int,
    j: int,
    base: int,
    factor: int,
) -> None:
    rows, cols = covered.shape
    if i < 0 or j < 0 or i >= rows or j >= cols:
        return
    now = 1 if is_frontier(covered, known_obstacle, i, j) else 0
    if now != frontier[i, j]:
        add_to_pyramid(levels, FRONTIER, i, j, now - int(frontier[i, j]), base, factor)
        frontier[i, j] = now


@njit(cache=True)
def apply_changes(
    covered: np.ndarray,
    known_obstacle: np.ndarray,
    frontier: np.ndarray,
    levels: tuple,
    covered_log: np.ndarray,
    n_covered: int,
    added: np.ndarray,
    n_added: int,
    removed: np.ndarray,
    n_removed: int,
    base: int,
    factor: int,
) -> None:
    """Propagate this step's logged cell changes into the pyramid and the frontier map."""
    cols = covered.shape[1]
    for k in range(n_covered):
        i, j = covered_log[k] // cols, covered_log[k] % cols
        add_to_pyramid(levels, COVERAGE, i, j, 1, base, factor)
    for k in range(n_added):
        i, j = added[k] // cols, added[k] % cols
        add_to_pyramid(levels, OBSTACLE, i, j, 1, base, factor)
    for k in range(n_removed):
        i, j = removed[k] // cols, removed[k] % cols
        add_to_pyramid(levels, OBSTACLE, i, j, -1, base, factor)
    for k in range(n_covered):
        i, j = covered_log[k] // cols, covered_log[k] % cols
        refresh_frontier(covered, known_obstacle, frontier, levels, i, j, base, factor)
        refresh_frontier(covered, known_obstacle, frontier, levels, i - 1, j, base, factor)
        refresh_frontier(covered, known_obstacle, frontier, levels, i + 1, j, base, factor)
        refresh_frontier(covered, known_obstacle, frontier, levels, i, j - 1, base, factor)
        refresh_frontier(covered, known_obstacle, frontier, levels, i, j + 1, base, factor)
    for k in range(n_added):
        i, j = added[k] // cols, added[k] % cols
        refresh_frontier(covered, known_obstacle, frontier, levels, i, j, base, factor)
    for k in range(n_removed):
        i, j = removed[k] // cols, removed[k] % cols
        refresh_frontier(covered, known_obstacle, frontier, levels, i, j, base, factor)


@njit(cache=True)
def _tap(level: np.ndarray, i: int, j: int, ch: int, full: float) -> float:
    """One pyramid count; outside the map a cell is all obstacle (``full`` cells of it)."""
    if 0 <= i < level.shape[0] and 0 <= j < level.shape[1]:
        return float(level[i, j, ch])
    return full if ch == OBSTACLE else 0.0


@njit(cache=True, fastmath=True)
def sample_egocentric(
    levels: tuple,
    pose: np.ndarray,
    cell: float,
    base: int,
    factor: int,
    size: int,
    out: np.ndarray,
) -> None:
    """Sample the multi-scale egocentric maps (§3.1.1) from the count pyramid, bilinearly.

    Scale ``s`` reads pyramid level ``s``, whose cells are exactly the
    scale's pixels, so coarse scales are true averages of the fine cells.
    The image's columns run along the heading and its rows along the
    heading's left normal; everything outside the map is obstacle.
    ``out`` has shape (scales·3, size, size), uint8 in [0, 255].
    """
    x, y, theta = pose[0], pose[1], pose[2]
    ct = math.cos(theta)
    st = math.sin(theta)
    half = 0.5 * (size - 1)
    block = base
    for scale, level in enumerate(levels):
        inv_pixel = 1.0 / (block * cell)
        full = float(block * block)
        inv_area = 255.0 / full
        rows = level.shape[0]
        cols = level.shape[1]
        # Level coordinates are affine in (row, col): step along the rotated axes.
        gx_origin = x * inv_pixel - 0.5 - half * ct + half * st
        gy_origin = y * inv_pixel - 0.5 - half * st - half * ct
        for r in range(size):
            gx_row = gx_origin - r * st
            gy_row = gy_origin + r * ct
            for c in range(size):
                gx = gx_row + c * ct
                gy = gy_row + c * st
                # Shifted truncation is floor for any coordinate above −OFFSET.
                j0 = int(gx + FLOOR_OFFSET) - FLOOR_OFFSET
                i0 = int(gy + FLOOR_OFFSET) - FLOOR_OFFSET
                fx = gx - j0
                fy = gy - i0
                w00 = (1.0 - fx) * (1.0 - fy) * inv_area
                w01 = fx * (1.0 - fy) * inv_area
                w10 = (1.0 - fx) * fy * inv_area
                w11 = fx * fy * inv_area
                if i0 >= 0 and i0 + 1 < rows and j0 >= 0 and j0 + 1 < cols:
                    for ch in range(CHANNELS):
                        acc = (
                            w00 * level[i0, j0, ch]
                            + w01 * level[i0, j0 + 1, ch]
                            + w10 * level[i0 + 1, j0, ch]
                            + w11 * level[i0 + 1, j0 + 1, ch]
                        )
                        out[scale * CHANNELS + ch, r, c] = np.uint8(min(acc + 0.5, 255.0))
                elif i0 + 1 < 0 or i0 >= rows or j0 + 1 < 0 or j0 >= cols:
                    out[scale * CHANNELS + COVERAGE, r, c] = 0
                    out[scale * CHANNELS + OBSTACLE, r, c] = 255
                    out[scale * CHANNELS + FRONTIER, r, c] = 0
                else:
                    for ch in range(CHANNELS):
                        acc = (
                            w00 * _tap(level, i0, j0, ch, full)
                            + w01 * _tap(level, i0, j0 + 1, ch, full)
                            + w10 * _tap(level, i0 + 1, j0, ch, full)
                            + w11 * _tap(level, i0 + 1, j0 + 1, ch, full)
                        )
                        out[scale * CHANNELS + ch, r, c] = np.uint8(min(acc + 0.5, 255.0))
        block *= factor


@njit(cache=True)
def normalized_depths(depths: np.ndarray, stride: int, max_range: float, out: np.ndarray) -> None:
    """Every ``stride``-th beam's depth over the range, clipped to [0, 1] (§3.1.1)."""
    for k in range(out.shape[0]):
        out[k] = min(max(depths[k * stride] / max_range, 0.0), 1.0)


@njit(cache=True)
def advance(
    pose: np.ndarray,
    v: float,
    w: float,
    dt: float,
    cell: float,
    truth: np.ndarray,
    feasible: np.ndarray,
    speed_factor: np.ndarray,
    reachable: np.ndarray,
    covered: np.ndarray,
    known_obstacle: np.ndarray,
    known_free: np.ndarray,
    frontier: np.ndarray,
    levels: tuple,
    base: int,
    factor: int,
    sensor: np.ndarray,
    track: np.ndarray,
    passed: np.ndarray,
    covered_log: np.ndarray,
    added: np.ndarray,
    removed: np.ndarray,
    depths: np.ndarray,
    stats: np.ndarray,
) -> None:
    """One world step: move, cover, scan, and update the TV, the frontier and the pyramid.

    ``sensor`` packs (mowing flag, tool radius, sensing range, coverage rays,
    lidar beams, field of view, lidar range). ``stats`` receives (newly
    covered cells, collided, path length, TV change in cell edges).
    """
    mowing = sensor[0] != 0.0
    tool_radius = sensor[1]
    sensing_range = sensor[2]
    points, collided, length = sweep_motion(pose, v, w, dt, feasible, speed_factor, cell, track)
    # TV changes only next to cells painted this step: measure it on their bounding box.
    reach = tool_radius if mowing else sensing_range
    if mowing:
        x_lo, x_hi = track[0, 0], track[0, 0]
        y_lo, y_hi = track[0, 1], track[0, 1]
        for k in range(1, points):
            x_lo = min(x_lo, track[k, 0])
            x_hi = max(x_hi, track[k, 0])
            y_lo = min(y_lo, track[k, 1])
            y_hi = max(y_hi, track[k, 1])
    else:
        x_lo, x_hi, y_lo, y_hi = pose[0], pose[0], pose[1], pose[1]
    r0 = int(math.floor((y_lo - reach) / cell)) - 1
    r1 = int(math.floor((y_hi + reach) / cell)) + 2
    c0 = int(math.floor((x_lo - reach) / cell)) - 1
    c1 = int(math.floor((x_hi + reach) / cell)) + 2
    tv_before = total_variation(covered, r0, r1, c0, c1)
    n_covered = 0
    if mowing:
        # Discs d apart sweep all but a sliver of depth r − sqrt(r² − d²/4) at their
        # joins; d = 2·sqrt(2·r·ε) keeps it under ε = 2 % of a cell (office: d = 0.1 m,
        # every other sub-step). Against painting along the exact arc every millimetre,
        # 200 random office steps differ in 49 of 10,964 new cells (35 at every sub-step).
        spacing = max(2.0 * math.sqrt(2.0 * tool_radius * 0.02 * cell), 0.5 * cell)
        last_x, last_y = track[0, 0], track[0, 1]
        for k in range(points):
            x, y = track[k, 0], track[k, 1]
            if k == 0 or k == points - 1 or math.hypot(x - last_x, y - last_y) >= spacing:
                n_covered = paint_disc(
                    covered, reachable, x, y, tool_radius, cell, covered_log, n_covered
                )
                last_x, last_y = x, y
    else:
        n_covered = paint_visible(
            truth,
            covered,
            reachable,
            pose[0],
            pose[1],
            sensing_range,
            int(sensor[3]),
            cell,
            passed,
            covered_log,
            n_covered,
        )
    tv_after = total_variation(covered, r0, r1, c0, c1)
    n_added, n_removed = scan_lidar(
        truth,
        known_obstacle,
        known_free,
        pose,
        int(sensor[4]),
        sensor[5],
        sensor[6],
        cell,
        depths,
        passed,
        added,
        removed,
    )
    apply_changes(
        covered,
        known_obstacle,
        frontier,
        levels,
        covered_log,
        n_covered,
        added,
        n_added,
        removed,
        n_removed,
        base,
        factor,
    )
    stats[0] = n_covered
    stats[1] = 1.0 if collided else 0.0
    stats[2] = length
    stats[3] = tv_after - tv_before
