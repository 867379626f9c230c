"""Ground-truth occupancy maps: loading map files and resampling them to the world's cells.

A map is a boolean grid, ``True`` where there is an obstacle, indexed
``[row, col]``; row ``i`` spans ``y ∈ [i·cell, (i+1)·cell)`` and column ``j``
spans ``x ∈ [j·cell, (j+1)·cell)``. Terrain (outdoor scenario) is a float
grid of speed factors in (0, 1].

The outermost ring of cells is always wall: the map's edge is then an
obstacle like any drawn one, which the lidar hits, the robot learns and
every planner avoids (issue 9: 33 of the 47 rl-cpp maps have no drawn
border, and planners drove into an edge they could not sense). rl-cpp
treats its maps' outer ring the same way.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from PIL import Image, UnidentifiedImageError

from lirl.world.config import MAX_MAP_CELLS

FREE_LEVEL = 192
"""Pixels at or above this grey level are free. rl-cpp maps use 255 free, 0 obstacle and 128
for an obstacle that starts unknown; every obstacle starts unknown here, so 128 is an obstacle.
16-bit images use the same fraction of their range (192·257 of 65535)."""

SIXTEEN_BIT_MODES = ("I;16", "I;16L", "I;16B", "I;16N")
EIGHT_BIT_MODES = ("1", "L", "LA", "La", "P", "PA", "RGB", "RGBA", "RGBa", "RGBX", "CMYK", "YCbCr")


@dataclass(frozen=True, eq=False)
class GroundTruthMap:
    """The true world: obstacles, terrain speed factors and the cell size in metres.

    Construction walls in the outermost ring of cells (a copy, if any of it was free).
    Compared by identity, so that what a fixed map determines can be cached by the map
    (:func:`lirl.world.state.map_facts`); the arrays must not be changed afterwards.
    """

    obstacles: NDArray[np.bool_]
    cell_size: float
    speed_factor: NDArray[np.float32]

    def __post_init__(self) -> None:
        if self.obstacles.ndim != 2 or min(self.obstacles.shape) < 4:
            raise ValueError(
                f"a map must be a 2D grid of at least 4×4 cells, got {self.obstacles.shape}"
            )
        if self.speed_factor.shape != self.obstacles.shape:
            raise ValueError("terrain speed factors must have the map's shape")
        object.__setattr__(self, "obstacles", with_edge_wall(self.obstacles))
        if self.obstacles.all():
            raise ValueError(
                "the map has no free space: every cell is an obstacle "
                "(the outermost ring of cells is always wall)"
            )

    @property
    def shape(self) -> tuple[int, int]:
        rows, cols = self.obstacles.shape
        return int(rows), int(cols)


def edge_ring(shape: tuple[int, ...]) -> NDArray[np.bool_]:
    """The outermost ring of cells of a grid of ``shape``."""
    ring = np.ones(shape, dtype=np.bool_)
    ring[1:-1, 1:-1] = False
    return ring


def with_edge_wall(obstacles: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``obstacles`` with its outermost ring of cells set; the same array if it already was."""
    ring = edge_ring(obstacles.shape)
    if obstacles[ring].all():
        return obstacles
    return np.asarray(obstacles, dtype=np.bool_) | ring


COARSER_CELLS = "use a coarser cell_size"
COARSER_FILE = (
    "save the map at fewer pixels with a meters_per_pixel as much larger (a coarser cell_size "
    "does not shrink the file)"
)


def check_map_size(
    what: str, shape: tuple[int, ...], max_cells: int, otherwise: str = COARSER_CELLS
) -> None:
    """Refuse a map of more than ``max_cells`` cells before anything of its size is allocated;
    ``otherwise`` is the remedy besides a higher limit."""
    cells = math.prod(shape)
    if cells > max_cells:
        size = "×".join(str(n) for n in shape)
        raise ValueError(
            f"{what} is {size} = {cells:,} cells, above the limit of {max_cells:,} "
            f"(max_map_cells); raise it with --set max_map_cells={cells} (lirl train and run "
            f"files: world.max_map_cells; Python: EnvConfig(max_map_cells=...)) if the machine "
            f"has the memory, or {otherwise}"
        )


def uniform_terrain(shape: tuple[int, int]) -> NDArray[np.float32]:
    return np.ones(shape, dtype=np.float32)


def read_map_file(path: str | Path, max_cells: int = MAX_MAP_CELLS) -> NDArray[np.bool_]:
    """Read a PNG (255 free, 0 obstacle) or ``.npy`` (nonzero = obstacle) map as a boolean grid.

    The size is checked against ``max_cells`` from the file's header, before
    its pixels are decoded.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"map file {str(path)!r} does not exist")
    if path.suffix.lower() == ".npy":
        return _read_npy(path, max_cells)
    try:
        with warnings.catch_warnings():
            # Pillow warns above 89 M pixels; the max_cells check below is the limit that counts.
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image = Image.open(path)
    except Image.DecompressionBombError as error:
        raise ValueError(
            f"map file {str(path)!r} is too large for Pillow to decode safely ({error}); "
            "save a map this large as .npy"
        ) from error
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as error:
        raise ValueError(f"map file {str(path)!r} is not a readable image: {error}") from error
    with image:
        check_map_size(
            f"map file {str(path)!r}", (image.height, image.width), max_cells, COARSER_FILE
        )
        try:
            image.load()
        except (OSError, SyntaxError, ValueError) as error:
            raise ValueError(f"map file {str(path)!r} is not a readable image: {error}") from error
        return _free_threshold(path, image)


def _read_npy(path: Path, max_cells: int) -> NDArray[np.bool_]:
    try:
        # Memory-mapped: the header gives the shape without reading the cells.
        array = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, OSError, EOFError) as error:
        raise ValueError(f"map file {str(path)!r} is not a readable .npy array: {error}") from error
    if array.ndim != 2 or not (np.issubdtype(array.dtype, np.number) or array.dtype == np.bool_):
        raise ValueError(
            f"map file {str(path)!r} must hold a 2D numeric array, "
            f"got shape {array.shape} and dtype {array.dtype}"
        )
    check_map_size(f"map file {str(path)!r}", array.shape, max_cells, COARSER_FILE)
    if np.issubdtype(array.dtype, np.floating) and not np.isfinite(array).all():
        # NaN != 0 would read as an obstacle and hide a broken export behind "no free space".
        raise ValueError(
            f"map file {str(path)!r} holds NaN or infinite values; "
            "a .npy map marks obstacles nonzero and free cells 0"
        )
    return np.asarray(array != 0)


def _free_threshold(path: Path, image: Image.Image) -> NDArray[np.bool_]:
    """Obstacles where a pixel is darker than FREE_LEVEL in the image's own value range.

    ``convert("L")`` would clip 16-bit values at 255, so a 16-bit map with
    obstacles at grey 10000 of 65535 would read as all free.
    """
    if image.mode in SIXTEEN_BIT_MODES:
        return np.asarray(np.asarray(image) < FREE_LEVEL * 257)
    if image.mode in EIGHT_BIT_MODES:
        return np.asarray(np.asarray(image.convert("L")) < FREE_LEVEL)
    raise ValueError(
        f"map file {str(path)!r} has pixel mode {image.mode!r}, which maps are not read in: "
        "use 8-bit grey, colour or palette, or 16-bit grey"
    )


def resampled_shape(
    shape: tuple[int, ...], source_cell: float, target_cell: float
) -> tuple[int, int]:
    """Rows and columns of a grid of ``shape`` at ``source_cell`` resampled to ``target_cell``."""
    if math.isclose(source_cell, target_cell, rel_tol=1e-9):
        return int(shape[0]), int(shape[1])
    rows, cols = (max(1, math.ceil(n * source_cell / target_cell - 1e-9)) for n in shape)
    return rows, cols


def resample_obstacles(
    obstacles: NDArray[np.bool_], source_cell: float, target_cell: float
) -> NDArray[np.bool_]:
    """Resample to ``target_cell``; a target cell is an obstacle if any source pixel in it is.

    The conservative rule keeps thin walls closed when coarsening.
    """
    if math.isclose(source_cell, target_cell, rel_tol=1e-9):
        return obstacles
    rows, cols = obstacles.shape
    out_rows, out_cols = resampled_shape(obstacles.shape, source_cell, target_cell)
    if target_cell < source_cell:
        # Upsampling: every target cell takes the pixel its centre falls in.
        centre_rows = ((np.arange(out_rows) + 0.5) * target_cell / source_cell).astype(np.int64)
        centre_cols = ((np.arange(out_cols) + 0.5) * target_cell / source_cell).astype(np.int64)
        return obstacles[
            np.ix_(np.minimum(centre_rows, rows - 1), np.minimum(centre_cols, cols - 1))
        ]
    row_of = np.minimum(
        (np.arange(rows) * source_cell / target_cell).astype(np.int64), out_rows - 1
    )
    col_of = np.minimum(
        (np.arange(cols) * source_cell / target_cell).astype(np.int64), out_cols - 1
    )
    result = np.zeros((out_rows, out_cols), dtype=np.bool_)
    hit_rows, hit_cols = np.nonzero(obstacles)
    result[row_of[hit_rows], col_of[hit_cols]] = True
    return result


def load_map(
    path: str | Path, meters_per_pixel: float, cell_size: float, max_cells: int = MAX_MAP_CELLS
) -> GroundTruthMap:
    """Load a map file at ``meters_per_pixel`` and resample it to ``cell_size``.

    Both the file's pixels and the world's cells must stay within ``max_cells``.
    """
    if not (math.isfinite(meters_per_pixel) and meters_per_pixel > 0):
        raise ValueError(f"meters_per_pixel must be positive, got {meters_per_pixel!r}")
    pixels = read_map_file(path, max_cells)
    shape = resampled_shape(pixels.shape, meters_per_pixel, cell_size)
    check_map_size(f"map file {str(path)!r} at cell_size {cell_size} m", shape, max_cells)
    obstacles = resample_obstacles(pixels, meters_per_pixel, cell_size)
    try:
        return GroundTruthMap(obstacles, cell_size, uniform_terrain(obstacles.shape))
    except ValueError as error:
        raise ValueError(f"map file {str(path)!r}: {error}") from error
