"""The three scenario families of the paper (§4.1, Fig. 3) and their presets.

Each generator draws a map from a seeded ``numpy`` generator, so the
canonical maps (Map1–Map3) are fixed by ``CANONICAL_SEEDS`` and training
variants come from any other seed. The presets pick a robot and sensor a
user of that setting would believe in; docs/environment.md gives reasons.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from lirl.world.config import (
    MAX_MAP_CELLS,
    CoverageConfig,
    EnvConfig,
    EpisodeConfig,
    LidarConfig,
    RobotConfig,
)
from lirl.world.grid import GroundTruthMap, check_map_size, uniform_terrain

CANONICAL_SEEDS = {"office": 1, "warehouse": 2, "outdoor": 3}


class Canvas:
    """Draws axis-aligned or rotated rectangles and discs, in metres, onto an obstacle grid."""

    def __init__(self, width: float, height: float, cell: float) -> None:
        self.cell = cell
        self.grid = np.zeros((round(height / cell), round(width / cell)), dtype=np.bool_)
        rows, cols = self.grid.shape
        self._ys = (np.arange(rows) + 0.5) * cell
        self._xs = (np.arange(cols) + 0.5) * cell

    def box(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """Fill the cells whose centres lie in [x0, x1] × [y0, y1]."""
        c = self.cell
        r0, r1 = max(int(math.floor(y0 / c)), 0), int(math.ceil(y1 / c))
        c0, c1 = max(int(math.floor(x0 / c)), 0), int(math.ceil(x1 / c))
        self.grid[r0:r1, c0:c1] = True

    def rotated_box(self, cx: float, cy: float, width: float, height: float, angle: float) -> None:
        reach = 0.5 * math.hypot(width, height)
        rows, cols = self._window(cx, cy, reach)
        dx = self._xs[cols][None, :] - cx
        dy = self._ys[rows][:, None] - cy
        along = dx * math.cos(angle) + dy * math.sin(angle)
        across = -dx * math.sin(angle) + dy * math.cos(angle)
        inside = (np.abs(along) <= 0.5 * width) & (np.abs(across) <= 0.5 * height)
        self.grid[rows, cols] |= inside

    def disc(self, cx: float, cy: float, radius: float) -> None:
        rows, cols = self._window(cx, cy, radius)
        dx = self._xs[cols][None, :] - cx
        dy = self._ys[rows][:, None] - cy
        self.grid[rows, cols] |= dx * dx + dy * dy <= radius * radius

    def border(self, thickness: float) -> None:
        width = self.grid.shape[1] * self.cell
        height = self.grid.shape[0] * self.cell
        self.box(0, 0, width, thickness)
        self.box(0, height - thickness, width, height)
        self.box(0, 0, thickness, height)
        self.box(width - thickness, 0, width, height)

    def _window(self, cx: float, cy: float, reach: float) -> tuple[slice, slice]:
        c = self.cell
        rows, cols = self.grid.shape
        r0 = min(max(int((cy - reach) / c) - 1, 0), rows)
        r1 = min(max(int((cy + reach) / c) + 2, 0), rows)
        c0 = min(max(int((cx - reach) / c) - 1, 0), cols)
        c1 = min(max(int((cx + reach) / c) + 2, 0), cols)
        return slice(r0, r1), slice(c0, c1)


WALL = 0.2
DOOR = 2.0


def _wall_with_doors(
    canvas: Canvas,
    horizontal: bool,
    at: float,
    start: float,
    end: float,
    doors: list[float],
) -> None:
    """A wall from ``start`` to ``end`` at ``at`` with door openings centred on ``doors``."""
    cuts = sorted(doors)
    edges = [start]
    for centre in cuts:
        edges += [centre - DOOR / 2, centre + DOOR / 2]
    edges.append(end)
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        if b <= a:
            continue
        if horizontal:
            canvas.box(a, at - WALL / 2, b, at + WALL / 2)
        else:
            canvas.box(at - WALL / 2, a, at + WALL / 2, b)


def _furnish(
    canvas: Canvas, rng: np.random.Generator, x0: float, y0: float, x1: float, y1: float
) -> None:
    """Desk and cabinet islands kept 1.6 m from walls and each other, so rooms stay passable."""
    placed: list[tuple[float, float, float, float]] = []
    for _ in range(int(rng.integers(2, 7))):
        w, h = rng.uniform(1.0, 2.4), rng.uniform(0.6, 1.4)
        if rng.random() < 0.5:
            w, h = h, w
        for _attempt in range(10):
            cx = rng.uniform(x0 + 1.6 + w / 2, max(x0 + 1.6 + w / 2, x1 - 1.6 - w / 2))
            cy = rng.uniform(y0 + 1.6 + h / 2, max(y0 + 1.6 + h / 2, y1 - 1.6 - h / 2))
            box = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
            if box[2] > x1 - 1.6 or box[3] > y1 - 1.6:
                break
            if all(
                box[0] > b[2] + 1.6
                or box[2] < b[0] - 1.6
                or box[1] > b[3] + 1.6
                or box[3] < b[1] - 1.6
                for b in placed
            ):
                canvas.box(*box)
                placed.append(box)
                break


def _split(
    rng: np.random.Generator, start: float, end: float, low: float, high: float
) -> list[float]:
    """Cut [start, end] into pieces of length in about [low, high]; returns the cut positions."""
    cuts = []
    position = start
    while end - position > high:
        position += rng.uniform(low, high)
        if end - position < low:
            break
        cuts.append(position)
    return cuts


def generate_office(rng: np.random.Generator, cell: float, size: float) -> GroundTruthMap:
    """Map1-like office (50×50 m): a cross of corridors, rooms off them with doors, furniture."""
    canvas = Canvas(size, size, cell)
    canvas.border(WALL)
    corridor = 3.0
    cx = rng.uniform(0.4 * size, 0.55 * size)
    cy = rng.uniform(0.4 * size, 0.55 * size)
    quadrants = [
        (0.0, 0.0, cx, cy, cy),  # bottom-left faces the corridor at its top edge
        (cx + corridor, 0.0, size, cy, cy),
        (0.0, cy + corridor, cx, size, cy + corridor),
        (cx + corridor, cy + corridor, size, size, cy + corridor),
    ]
    for x0, y0, x1, y1, corridor_edge in quadrants:
        cuts = _split(rng, x0, x1, 6.0, 12.0)
        open_plan = rng.random() < 0.3
        room_edges = [x0, *([] if open_plan else cuts), x1]
        doors = []
        for a, b in zip(room_edges[:-1], room_edges[1:], strict=True):
            doors.append(rng.uniform(a + 1.5, b - 1.5))
            _furnish(canvas, rng, a, y0, b, y1)
        if open_plan:
            doors.append(rng.uniform(x0 + 1.5, x1 - 1.5))
        _wall_with_doors(canvas, True, corridor_edge, x0, x1, doors)
        for cut in room_edges[1:-1]:
            # Some neighbouring rooms share a door of their own.
            inner = [rng.uniform(y0 + 1.5, y1 - 1.5)] if rng.random() < 0.4 else []
            _wall_with_doors(canvas, False, cut, y0, y1, inner)
        # Walls along the vertical corridor, with one door into each side's corner room.
        edge = x1 if x0 == 0.0 else x0
        _wall_with_doors(canvas, False, edge, y0, y1, [rng.uniform(y0 + 1.5, y1 - 1.5)])
    return GroundTruthMap(canvas.grid, cell, uniform_terrain(canvas.grid.shape))


def generate_warehouse(rng: np.random.Generator, cell: float, size: float) -> GroundTruthMap:
    """Map2-like warehouse (100×100 m): irregular rack rows, pallets, pillars in open space."""
    canvas = Canvas(size, size, cell)
    canvas.border(0.4)
    rack_depth = 1.2
    y = rng.uniform(8.0, 14.0)
    while y < size - 14.0:
        x = rng.uniform(6.0, 16.0)
        while x < size - 10.0:
            length = rng.uniform(8.0, 22.0)
            end = min(x + length, size - 6.0)
            if end - x > 3.0:
                if rng.random() < 0.15:
                    angle = rng.uniform(-0.25, 0.25)
                    canvas.rotated_box((x + end) / 2, y, end - x, rack_depth, angle)
                else:
                    canvas.box(x, y - rack_depth / 2, end, y + rack_depth / 2)
            x = end + rng.uniform(3.0, 8.0)
        y += rack_depth + rng.uniform(3.0, 5.0)
        if rng.random() < 0.25:
            y += rng.uniform(6.0, 12.0)  # a cross-dock lane
    for _ in range(int(rng.integers(15, 35))):
        px, py = rng.uniform(3.0, size - 3.0, size=2)
        canvas.rotated_box(px, py, 1.2, 1.0, rng.uniform(0, math.pi))
    spacing = 12.0
    for px in np.arange(spacing, size, spacing):
        for py in np.arange(spacing, size, spacing):
            if rng.random() < 0.6:
                canvas.box(px - 0.3, py - 0.3, px + 0.3, py + 0.3)
    return GroundTruthMap(canvas.grid, cell, uniform_terrain(canvas.grid.shape))


TERRAIN_SPEEDS = {"grass": 1.0, "gravel": 0.8, "sand": 0.6, "mud": 0.4}
"""Speed factors of the outdoor terrain classes: they scale the robot's v_max."""


def _smooth_field(
    rng: np.random.Generator, shape: tuple[int, int], blur: float
) -> NDArray[np.float64]:
    field = ndimage.gaussian_filter(rng.standard_normal(shape), blur, mode="wrap")
    return (field - field.mean()) / (field.std() + 1e-12)


def generate_outdoor(rng: np.random.Generator, cell: float, size: float) -> GroundTruthMap:
    """Map3-like outdoor area (200×200 m): ponds, rocks, trees, ruins and terrain classes."""
    canvas = Canvas(size, size, cell)
    canvas.border(0.5)
    shape = canvas.grid.shape
    ponds = _smooth_field(rng, shape, blur=60.0 / cell / 4) > 2.0
    canvas.grid |= ponds
    for _ in range(int(rng.integers(150, 300))):
        cx, cy = rng.uniform(2.0, size - 2.0, size=2)
        canvas.disc(cx, cy, rng.uniform(0.3, 0.9))
    for _ in range(int(rng.integers(30, 60))):
        cx, cy = rng.uniform(3.0, size - 3.0, size=2)
        canvas.rotated_box(
            cx, cy, rng.uniform(1.0, 4.0), rng.uniform(1.0, 3.0), rng.uniform(0, math.pi)
        )
    for _ in range(int(rng.integers(3, 7))):
        # Ruined buildings: three walls of a rectangle, one side open.
        cx, cy = rng.uniform(20.0, size - 20.0, size=2)
        w, h = rng.uniform(8.0, 16.0, size=2)
        x0, y0, x1, y1 = cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2
        sides = [
            (x0, y0, x1, y0 + 0.4),
            (x0, y1 - 0.4, x1, y1),
            (x0, y0, x0 + 0.4, y1),
            (x1 - 0.4, y0, x1, y1),
        ]
        for index, side in enumerate(sides):
            if index != int(rng.integers(0, 4)):
                canvas.box(*side)
    terrain = _smooth_field(rng, shape, blur=25.0 / cell / 4)
    speeds = np.full(shape, TERRAIN_SPEEDS["grass"], dtype=np.float32)
    speeds[terrain > 0.6] = TERRAIN_SPEEDS["gravel"]
    speeds[terrain > 1.1] = TERRAIN_SPEEDS["sand"]
    speeds[terrain < -1.2] = TERRAIN_SPEEDS["mud"]
    return GroundTruthMap(canvas.grid, cell, speeds)


@dataclass(frozen=True)
class Scenario:
    generate: Callable[[np.random.Generator, float, float], GroundTruthMap]
    config: EnvConfig
    size: float  # metres a side
    min_size: float  # the smallest side its generator draws a sensible map on


def _presets() -> dict[str, Scenario]:
    office = EnvConfig(
        scenario="office",
        map_seed=CANONICAL_SEEDS["office"],
        cell_size=0.1,
        robot=RobotConfig(radius=0.6, tool_radius=0.6, max_linear_speed=2.0, max_angular_speed=2.0),
        lidar=LidarConfig(beams=96, observed_beams=32, max_range=10.0),
        coverage=CoverageConfig(mode="mowing"),
        episode=EpisodeConfig(dt=0.5, max_time=3600.0, max_stall_time=300.0),
    )
    warehouse = EnvConfig(
        scenario="warehouse",
        map_seed=CANONICAL_SEEDS["warehouse"],
        cell_size=0.2,
        robot=RobotConfig(
            radius=0.75, tool_radius=0.75, max_linear_speed=2.5, max_angular_speed=1.5
        ),
        lidar=LidarConfig(beams=96, observed_beams=32, max_range=20.0),
        coverage=CoverageConfig(mode="mowing"),
        episode=EpisodeConfig(dt=0.5, max_time=7200.0, max_stall_time=300.0),
    )
    outdoor = EnvConfig(
        scenario="outdoor",
        map_seed=CANONICAL_SEEDS["outdoor"],
        cell_size=0.25,
        robot=RobotConfig(radius=0.5, tool_radius=0.5, max_linear_speed=3.0, max_angular_speed=1.5),
        lidar=LidarConfig(beams=96, observed_beams=32, max_range=20.0),
        coverage=CoverageConfig(mode="exploration", sensing_range=5.0),
        episode=EpisodeConfig(dt=0.5, max_time=7200.0, max_stall_time=300.0),
    )
    return {
        "office": Scenario(generate_office, office, 50.0, 14.0),
        "warehouse": Scenario(generate_warehouse, warehouse, 100.0, 20.0),
        "outdoor": Scenario(generate_outdoor, outdoor, 200.0, 60.0),
    }


SCENARIOS: dict[str, Scenario] = _presets()


def preset(name: str) -> EnvConfig:
    if name not in SCENARIOS:
        raise ValueError(f"unknown scenario {name!r}; choose one of {sorted(SCENARIOS)}")
    return SCENARIOS[name].config


def generate(
    name: str,
    seed: int,
    cell: float,
    max_cells: int = MAX_MAP_CELLS,
    size: float | None = None,
) -> GroundTruthMap:
    """The map of scenario ``name`` drawn with ``seed`` at ``cell`` metres per cell, ``size``
    metres a side (default: the family's own)."""
    scenario = SCENARIOS[name]
    metres = scenario.size if size is None else size
    if metres < scenario.min_size:
        raise ValueError(
            f"map_size {metres} m is too small for the {name} generator: give at least "
            f"{scenario.min_size} m"
        )
    side = round(metres / cell)
    check_map_size(f"the {name} map at cell_size {cell} m", (side, side), max_cells)
    return scenario.generate(np.random.default_rng(seed), cell, metres)


def scenario_config(name: str, **overrides: Any) -> EnvConfig:
    """The preset of a built-in scenario (see docs/environment.md), with overrides."""
    return dataclasses.replace(preset(name), **overrides)
