"""The state of one coverage world: ground truth, what the robot knows, what it has covered.

:class:`World` owns the arrays and their meaning; the per-step work is one
call into :func:`lirl.world.kernels.advance`. Everything a planner may read
(``known_obstacle``, ``known_free``, ``covered``, ``pose``) is the robot's
own knowledge; ``truth``, ``feasible`` and ``reachable`` are ground truth
for the simulator and for scoring only.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from lirl.world import kernels
from lirl.world.config import EnvConfig, ObstacleChange
from lirl.world.grid import GroundTruthMap, edge_ring

EIGHT_CONNECTED = np.ones((3, 3), dtype=bool)


def collision_margin(cell: float) -> float:
    """Extra clearance the grid check adds: a robot centre may be anywhere in its cell (√2·cell)."""
    return math.sqrt(2.0) * cell


def feasible_centres(obstacles: NDArray[np.bool_], cell: float, radius: float) -> NDArray[np.uint8]:
    """Cells in which a robot centre can be anywhere without its disc touching an obstacle.

    Outside the map counts as obstacle. The EDT gives centre-to-centre
    distances; subtracting both half diagonals (√2·cell) bounds the distance
    from any point of the cell to any point of the obstacle cell.
    """
    padded = np.pad(obstacles, 1, constant_values=True)
    distance = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * cell
    return (distance >= radius + collision_margin(cell)).astype(np.uint8)


def reachable_cells(
    obstacles: NDArray[np.bool_],
    component: NDArray[np.bool_],
    cell: float,
    reach: float,
    line_of_sight: bool,
) -> NDArray[np.uint8]:
    """Free cells within ``reach`` − cell/2 of a cell of ``component``, the robot's drivable region.

    Mowing: ``reach`` is the tool radius. Exploration: the sensing range,
    restricted to what the sensor sees from some pose of the region — not
    every free cell connected to it: a gap narrower than the robot can lead
    to rooms no drivable pose sees into (rl-cpp ``train_5_9``: 13 % of its
    floor, which made 95 % unattainable). The sight lines leave the region
    through its boundary, so casting from the boundary cells finds them all.
    The half-cell tolerance makes every counted cell paintable from anywhere
    within half a cell of a drivable cell's centre: without it, a tool radius
    that is a whole number of cells (office: 0.6 m = 6 cells) counts the cells
    at exactly that distance, which only a robot standing exactly on a cell
    centre ever paints — 3.4 % of the office's floor, which made its 99 % goal
    unattainable.
    """
    distance = ndimage.distance_transform_edt(~component) * cell
    reachable = (distance <= reach - 0.5 * cell) & ~obstacles
    if line_of_sight:
        boundary = component & ~ndimage.binary_erosion(component, structure=EIGHT_CONNECTED)
        rows, cols = np.nonzero(boundary)
        seen = kernels.seen_from_cells(
            obstacles.astype(np.uint8), rows.astype(np.int64), cols.astype(np.int64), reach, cell
        )
        reachable &= component | (seen > 0)
    return reachable.astype(np.uint8)


def coverage_reach(config: EnvConfig) -> tuple[float, bool]:
    """How far from its centre the robot covers, and whether only in line of sight."""
    if config.coverage.mode == "mowing":
        return config.robot.tool_radius, False
    return config.coverage.sensing_range, True


def nothing_reachable(config: EnvConfig, cell: float) -> str:
    """Why a drivable start reaches no area: most often cells too coarse for the coverage reach.

    :func:`reachable_cells` counts a cell within reach − cell/2 of a drivable cell's
    centre, so above a cell of twice the reach (the tool radius when mowing, the
    sensing range when exploring) not even the cell the robot stands in counts.
    """
    reach, line_of_sight = coverage_reach(config)
    if reach >= 0.5 * cell:
        return "no free area is reachable from the start pose"
    largest = 2.0 * reach
    what = "sensing range" if line_of_sight else "tool radius"
    fix = f"--set cell_size={largest:g} or finer"
    if config.map_path is not None:
        fix += (
            f" (the map resampled to finer cells), or --meters-per-pixel {largest:g} or finer "
            "if the map is drawn that fine"
        )
    return (
        f"cells of {cell:g} m are too coarse for this robot: a cell counts as covered when "
        f"its centre lies within the {what} ({reach:g} m) less half a cell of a drivable "
        f"cell's centre, so cells may be at most 2 × {reach:g} = {largest:g} m; use {fix}"
    )


class MapFacts:
    """What a fixed map determines for one robot and coverage reach, computed once.

    Feasibility (a distance transform), the drivable regions (a labelling) and
    the reachable area of a region (another transform) depend only on the map,
    the robot's radius and the coverage reach; recomputing them at every reset
    took a 12000² map 70 s (issue 9 §5). :func:`map_facts` shares one per map
    among every episode and environment of a process. The arrays are shared:
    a world that changes its map (§4.3.3) replaces them with its own.
    """

    def __init__(
        self, truth_map: GroundTruthMap, radius: float, reach: float, line_of_sight: bool
    ) -> None:
        self.cell = truth_map.cell_size
        self.reach = reach
        self.line_of_sight = line_of_sight
        self.obstacles = truth_map.obstacles
        self.truth = truth_map.obstacles.astype(np.uint8)
        self.feasible = feasible_centres(truth_map.obstacles, self.cell, radius)
        self.labels, count = ndimage.label(self.feasible, structure=EIGHT_CONNECTED)
        if count == 0:
            raise ValueError(
                f"the map has no place where the robot fits: every free cell is closer than its "
                f"radius ({radius} m) plus the grid margin ({collision_margin(self.cell):.2f} m) "
                "to an obstacle"
            )
        sizes = np.bincount(self.labels.ravel())[1:]
        self.largest_region = 1 + int(np.argmax(sizes))
        self._start_cells = np.flatnonzero(self.labels == self.largest_region)
        self._reachable: dict[int, NDArray[np.uint8]] = {}

    def random_start_pose(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """A uniformly drawn cell centre of the largest drivable region, with any heading."""
        index = int(self._start_cells[int(rng.integers(len(self._start_cells)))])
        row, col = divmod(index, self.labels.shape[1])
        heading = float(rng.uniform(-np.pi, np.pi))
        return np.array([(col + 0.5) * self.cell, (row + 0.5) * self.cell, heading])

    def reachable(self, start_cell: tuple[int, int]) -> NDArray[np.uint8]:
        """The reachable area from ``start_cell``'s region, computed once per region."""
        region = int(self.labels[start_cell])
        if region not in self._reachable:
            self._reachable[region] = reachable_cells(
                self.obstacles,
                self.labels == region,
                self.cell,
                self.reach,
                self.line_of_sight,
            )
        return self._reachable[region]

    @property
    def largest_reachable_area(self) -> float:
        """Reachable area (m²) of the largest drivable region, where random starts lie."""
        rows, cols = np.unravel_index(self._start_cells[0], self.labels.shape)
        return float(self.reachable((int(rows), int(cols))).sum()) * self.cell * self.cell


_FACTS: weakref.WeakKeyDictionary[GroundTruthMap, dict[tuple[float, float, bool], MapFacts]] = (
    weakref.WeakKeyDictionary()
)


def map_facts(truth_map: GroundTruthMap, config: EnvConfig) -> MapFacts:
    """The :class:`MapFacts` of ``truth_map`` for ``config``'s robot, cached by the map."""
    reach, line_of_sight = coverage_reach(config)
    key = (config.robot.radius, reach, line_of_sight)
    per_map = _FACTS.setdefault(truth_map, {})
    if key not in per_map:
        per_map[key] = MapFacts(truth_map, *key)
    return per_map[key]


def build_pyramid(
    channels: NDArray[np.uint8], base: int, factor: int, scales: int
) -> tuple[NDArray[np.int32], ...]:
    """Count pyramid of the observation channels: level ``s`` sums blocks of base·factorˢ cells.

    ``channels`` is (rows, cols, 3); each level is (rows', cols', 3) with the
    channels innermost, so one bilinear tap reads one cache line. Cells past
    the map's edge count as obstacle, so a partly outside block reads as
    partly blocked.
    """
    rows, cols, _ = channels.shape
    top = base * factor ** (scales - 1)
    padded_rows = -(-rows // top) * top
    padded_cols = -(-cols // top) * top
    padded = np.zeros((padded_rows, padded_cols, kernels.CHANNELS), dtype=np.int32)
    padded[:, :, kernels.OBSTACLE] = 1
    padded[:rows, :cols] = channels
    current = padded.reshape(padded_rows // base, base, padded_cols // base, base, -1).sum(
        axis=(1, 3), dtype=np.int32
    )
    levels = [current]
    for _ in range(1, scales):
        r, c, _ = current.shape
        current = current.reshape(r // factor, factor, c // factor, factor, -1).sum(
            axis=(1, 3), dtype=np.int32
        )
        levels.append(current)
    return tuple(levels)


def cells_per_pixel_for(config: EnvConfig, shape: tuple[int, int]) -> int:
    """Smallest power of two (or the configured value) whose coarsest scale spans the map.

    The coarsest scale is centred on the robot, so its half side must reach
    the farthest corner from any pose: the map's diagonal.
    """
    obs = config.observation
    diagonal = math.hypot(*shape) * config.cell_size
    span = config.cell_size * obs.size * obs.scale_factor ** (obs.scales - 1) / 2.0
    if obs.cells_per_pixel is not None:
        if obs.cells_per_pixel * span < diagonal:
            raise ValueError(
                f"observation.cells_per_pixel={obs.cells_per_pixel} makes the coarsest scale "
                f"reach {obs.cells_per_pixel * span:.1f} m from the robot, less than the map's "
                f"diagonal of {diagonal:.1f} m"
            )
        return obs.cells_per_pixel
    base = 1
    while base * span < diagonal:
        base *= 2
    return base


@dataclass
class StepOutcome:
    """What one step changed, in metres and cell edges."""

    new_cells: int
    collided: bool
    distance: float
    tv_delta: float


class World:
    """Ground truth plus the robot's knowledge and coverage, advanced one time step at a time."""

    def __init__(
        self,
        config: EnvConfig,
        truth_map: GroundTruthMap,
        start_pose: Sequence[float] | None,
        rng: np.random.Generator,
    ) -> None:
        self.config = config
        self.cell_size = truth_map.cell_size
        facts = map_facts(truth_map, config)
        # Shared with every world on this map: apply_change replaces, never writes, them.
        self.truth = facts.truth
        self.feasible = facts.feasible
        self.speed_factor = np.ascontiguousarray(truth_map.speed_factor, dtype=np.float32)
        self.collision_margin = collision_margin(self.cell_size)
        self.swath_width = config.swath_width
        if start_pose is None:
            self.pose = facts.random_start_pose(rng)
        else:
            self.pose = np.array([float(v) for v in start_pose], dtype=np.float64)
            self._check_start()
        self.start_cell = self.cell_of(self.pose[0], self.pose[1])
        self._set_reachable(facts.reachable(self.start_cell))
        shape = self.truth.shape
        self.covered = np.zeros(shape, dtype=np.uint8)
        self.known_obstacle = np.zeros(shape, dtype=np.uint8)
        self.known_free = np.zeros(shape, dtype=np.uint8)
        self.frontier = np.zeros(shape, dtype=np.uint8)
        obs = config.observation
        self.pixel_cells = cells_per_pixel_for(config, shape)
        self.scale_factor = obs.scale_factor
        self.levels = build_pyramid(
            self._channels(), self.pixel_cells, obs.scale_factor, obs.scales
        )
        self._allocate_buffers()
        self.covered_cells = 0
        self.total_variation = 0.0
        self.path_length = 0.0
        self.collisions = 0
        self.sim_time = 0.0
        self.depths = np.zeros(config.lidar.beams, dtype=np.float64)
        self.advance(0.0, 0.0, 0.0)  # the start pose's sensing and painting
        self.total_variation = kernels.total_variation(self.covered, 0, shape[0], 0, shape[1])

    # --- geometry -----------------------------------------------------------------
    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        return int(math.floor(y / self.cell_size)), int(math.floor(x / self.cell_size))

    @property
    def cell_area(self) -> float:
        return self.cell_size * self.cell_size

    @property
    def reachable_area(self) -> float:
        """Free area (m²) the robot can cover from its start: the denominator of coverage %."""
        return self.reachable_cells * self.cell_area

    @property
    def coverage(self) -> float:
        return self.covered_cells / self.reachable_cells

    def _check_start(self) -> None:
        x, y, _ = self.pose
        rows, cols = self.truth.shape
        width, height = cols * self.cell_size, rows * self.cell_size
        if not (0.0 <= x < width and 0.0 <= y < height):
            raise ValueError(
                f"start pose ({x:.2f}, {y:.2f}) lies outside the {width:.1f}×{height:.1f} m map"
            )
        i, j = self.cell_of(x, y)
        if self.truth[i, j]:
            raise ValueError(f"start pose ({x:.2f}, {y:.2f}) lies inside an obstacle")
        if not self.feasible[i, j]:
            needed = self.config.robot.radius + self.collision_margin
            raise ValueError(
                f"start pose ({x:.2f}, {y:.2f}) is too close to an obstacle: the robot needs "
                f"{needed:.2f} m clearance from its centre"
            )

    def _set_reachable(self, reachable: NDArray[np.uint8]) -> None:
        self.reachable = reachable
        self.reachable_cells = int(reachable.sum())
        if self.reachable_cells == 0:
            raise ValueError(nothing_reachable(self.config, self.cell_size))

    def _channels(self) -> NDArray[np.uint8]:
        return np.stack([self.covered, self.known_obstacle, self.frontier], axis=-1)

    def _allocate_buffers(self) -> None:
        config = self.config
        cell = self.cell_size
        robot, lidar, coverage = config.robot, config.lidar, config.coverage
        max_steps = math.ceil(robot.max_linear_speed * config.episode.dt / (0.5 * cell)) + 2
        self.track = np.zeros((max_steps, 2), dtype=np.float64)
        if coverage.mode == "mowing":
            disc = (2 * robot.tool_radius / cell + 3) ** 2
            log_size = int(max_steps * disc)
            coverage_rays = 0
        else:
            radius = coverage.sensing_range / cell + 3
            log_size = int(4 * radius * radius)
            coverage_rays = math.ceil(2 * math.pi * coverage.sensing_range / (0.7 * cell))
        self.covered_log = np.zeros(log_size, dtype=np.int64)
        self.added_log = np.zeros(lidar.beams, dtype=np.int64)
        beam_cells = int(2 * lidar.max_range / cell) + 2
        self.removed_log = np.zeros(lidar.beams * beam_cells, dtype=np.int64)
        ray_cells = 2 * int(max(lidar.max_range, coverage.sensing_range) / cell) + 4
        self.passed = np.zeros(ray_cells, dtype=np.int64)
        self.sensor = np.array(
            [
                1.0 if coverage.mode == "mowing" else 0.0,
                robot.tool_radius,
                coverage.sensing_range,
                coverage_rays,
                lidar.beams,
                lidar.field_of_view,
                lidar.max_range,
            ],
            dtype=np.float64,
        )
        self.stats = np.zeros(4, dtype=np.float64)

    # --- dynamics ------------------------------------------------------------------
    def advance(self, v: float, w: float, dt: float) -> StepOutcome:
        """Drive with (v, ω) for ``dt`` seconds and sense; returns what changed."""
        kernels.advance(
            self.pose,
            v,
            w,
            dt,
            self.cell_size,
            self.truth,
            self.feasible,
            self.speed_factor,
            self.reachable,
            self.covered,
            self.known_obstacle,
            self.known_free,
            self.frontier,
            self.levels,
            self.pixel_cells,
            self.scale_factor,
            self.sensor,
            self.track,
            self.passed,
            self.covered_log,
            self.added_log,
            self.removed_log,
            self.depths,
            self.stats,
        )
        outcome = StepOutcome(
            new_cells=int(self.stats[0]),
            collided=bool(self.stats[1]),
            distance=float(self.stats[2]),
            tv_delta=float(self.stats[3]),
        )
        self.covered_cells += outcome.new_cells
        self.total_variation += outcome.tv_delta
        self.path_length += outcome.distance
        self.collisions += int(outcome.collided)
        self.sim_time += dt
        return outcome

    def observe_maps(self, out: NDArray[np.uint8]) -> None:
        kernels.sample_egocentric(
            self.levels,
            self.pose,
            self.cell_size,
            self.pixel_cells,
            self.scale_factor,
            self.config.observation.size,
            out,
        )

    # --- changes while running (§4.3.3) ---------------------------------------------
    def apply_change(self, change: ObstacleChange) -> None:
        """Add or remove an obstacle; cells under the robot's own disc are never filled.

        Derived maps (feasibility, reachable area, pyramid, TV) are rebuilt
        from scratch: changes are rare, so exactness beats speed here.
        """
        mask = self._shape_mask(change)
        self.truth = self.truth.copy()  # the unchanged map's arrays are shared
        if change.kind == "add":
            ys, xs = self._cell_centres()
            x, y, _ = self.pose
            keep_clear = (xs - x) ** 2 + (ys - y) ** 2 <= (
                self.config.robot.radius + 2 * self.collision_margin
            ) ** 2
            mask &= ~keep_clear
            self.truth[mask] = 1
            self.covered[mask] = 0
        else:
            mask &= ~edge_ring(mask.shape)  # the map's edge stays a wall
            self.truth[mask] = 0
        obstacles = self.truth.astype(bool)
        self.feasible = feasible_centres(obstacles, self.cell_size, self.config.robot.radius)
        self.start_cell = self.cell_of(self.pose[0], self.pose[1])
        labels, _ = ndimage.label(self.feasible, structure=EIGHT_CONNECTED)
        reach, line_of_sight = coverage_reach(self.config)
        component = labels == labels[self.start_cell]
        self._set_reachable(
            reachable_cells(obstacles, component, self.cell_size, reach, line_of_sight)
        )
        self.covered &= self.reachable
        self.covered_cells = int(self.covered.sum())
        self.frontier = recompute_frontier(self.covered, self.known_obstacle)
        obs = self.config.observation
        self.levels = build_pyramid(
            self._channels(), self.pixel_cells, obs.scale_factor, obs.scales
        )
        rows, cols = self.truth.shape
        self.total_variation = kernels.total_variation(self.covered, 0, rows, 0, cols)

    def _cell_centres(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        rows, cols = self.truth.shape
        ys = ((np.arange(rows)[:, None] + 0.5) * self.cell_size).astype(np.float64)
        xs = ((np.arange(cols)[None, :] + 0.5) * self.cell_size).astype(np.float64)
        return ys, xs

    def _shape_mask(self, change: ObstacleChange) -> NDArray[np.bool_]:
        ys, xs = self._cell_centres()
        if change.shape == "rectangle":
            x0, y0, width, height = change.geometry
            return (xs >= x0) & (xs <= x0 + width) & (ys >= y0) & (ys <= y0 + height)
        cx, cy, radius = change.geometry
        return (xs - cx) ** 2 + (ys - cy) ** 2 <= radius * radius


def recompute_frontier(
    covered: NDArray[np.uint8], known_obstacle: NDArray[np.uint8]
) -> NDArray[np.uint8]:
    """Plain NumPy frontier map: uncovered, not a known obstacle, 4-adjacent to covered."""
    c = covered.astype(bool)
    near = np.zeros_like(c)
    near[1:, :] |= c[:-1, :]
    near[:-1, :] |= c[1:, :]
    near[:, 1:] |= c[:, :-1]
    near[:, :-1] |= c[:, 1:]
    return (near & ~c & (known_obstacle == 0)).astype(np.uint8)
