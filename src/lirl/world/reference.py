"""Plain NumPy/SciPy recomputations of what the kernels maintain incrementally.

They recompute everything from the full maps, as a straightforward
implementation would every step (Jonnarth et al. resize and rotate whole
maps per step): the tests hold the kernels equal to them, and
``lirl bench env`` times :func:`observation` against the kernels.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from lirl.world import kernels
from lirl.world.state import World, recompute_frontier


def total_variation(grid: NDArray[np.generic]) -> float:
    """Isotropic TV (§3.1.3) with zero differences past the last row and column."""
    x = grid.astype(np.float64)
    down = np.zeros_like(x)
    right = np.zeros_like(x)
    down[:-1, :] = x[1:, :] - x[:-1, :]
    right[:, :-1] = x[:, 1:] - x[:, :-1]
    return float(np.sqrt(down**2 + right**2).sum())


def block_means(grid: NDArray[np.generic], block: int, outside: float) -> NDArray[np.float64]:
    """Resize a whole map by averaging ``block``×``block`` cells, padding with ``outside``."""
    rows, cols = grid.shape
    padded_rows = -(-rows // block) * block
    padded_cols = -(-cols // block) * block
    padded = np.full((padded_rows, padded_cols), outside, dtype=np.float64)
    padded[:rows, :cols] = grid
    return padded.reshape(padded_rows // block, block, padded_cols // block, block).mean(
        axis=(1, 3)
    )


def observation(world: World) -> NDArray[np.uint8]:
    """The multi-scale egocentric maps from scratch: resize each full map, then sample it rotated.

    Same geometry as :func:`lirl.world.kernels.sample_egocentric`; pixels
    outside the map read as obstacle. Returns (scales·3, size, size) uint8.
    """
    obs = world.config.observation
    size = obs.size
    x, y, theta = world.pose
    channels = [
        (world.covered, 0.0),
        (world.known_obstacle, 1.0),
        (recompute_frontier(world.covered, world.known_obstacle), 0.0),
    ]
    offsets = np.arange(size) - 0.5 * (size - 1)
    v, u = np.meshgrid(offsets, offsets, indexing="ij")
    out = np.empty((obs.scales * kernels.CHANNELS, size, size), dtype=np.uint8)
    for scale in range(obs.scales):
        block = world.pixel_cells * obs.scale_factor**scale
        pixel = block * world.cell_size
        gx = (x + (u * np.cos(theta) - v * np.sin(theta)) * pixel) / pixel - 0.5
        gy = (y + (u * np.sin(theta) + v * np.cos(theta)) * pixel) / pixel - 0.5
        for ch, (grid, outside) in enumerate(channels):
            level = block_means(grid, block, outside)
            sampled = ndimage.map_coordinates(
                level, [gy, gx], order=1, mode="grid-constant", cval=outside
            )
            out[scale * kernels.CHANNELS + ch] = np.floor(sampled * 255.0 + 0.5).clip(0, 255)
    return out


def arc_distance(
    px: NDArray[np.float64], py: NDArray[np.float64], length: float, curvature: float
) -> NDArray[np.float64]:
    """Distance from points to the arc leaving the origin along +x, by sampling the arc
    densely (no case analysis): what the warp's closed form must agree with."""
    t = np.linspace(0.0, length, 401)  # at most a few millimetres apart
    turn = curvature * t
    if abs(curvature * length) < 1e-9:
        ax, ay = t, np.zeros_like(t)
    else:
        ax, ay = np.sin(turn) / curvature, (1.0 - np.cos(turn)) / curvature
    flat_x, flat_y = px.reshape(-1), py.reshape(-1)
    out = np.empty(flat_x.shape)
    for start in range(0, flat_x.size, 4096):  # a chunk of points at a time: bounded memory
        chunk = slice(start, start + 4096)
        d = np.hypot(flat_x[chunk, None] - ax, flat_y[chunk, None] - ay)
        out[chunk] = d.min(axis=1)
    return out.reshape(px.shape)


def swept_fractions(
    size: int, side: float, sweep: tuple[float, ...], tool_radius: float, samples: int = 24
) -> NDArray[np.float64]:
    """Share of each pixel of a (size, size) egocentric image at t+1 within ``tool_radius``
    of the step's arc, from ``samples``² points per pixel.

    ``sweep`` is (dx, dy, dθ, length, curvature) as the warp paints it: columns run along
    the heading at t+1, rows along its left normal, the robot at the image's centre.
    """
    dx, dy, dtheta, length, curvature = sweep
    half = 0.5 * (size - 1)
    sub = (np.arange(samples) + 0.5) / samples - 0.5
    centres = (np.arange(size) - half) * side
    a = (centres[:, None] + sub[None, :] * side).reshape(-1)  # along the heading
    a_grid, l_grid = np.meshgrid(a, a)  # rows: left normal
    c, s = np.cos(dtheta), np.sin(dtheta)
    px = dx + c * a_grid - s * l_grid
    py = dy + s * a_grid + c * l_grid
    inside = arc_distance(px, py, length, curvature) <= tool_radius
    return inside.reshape(size, samples, size, samples).mean(axis=(1, 3))


def padded_level(
    maps: NDArray[np.uint8], scale: int, margin: int, size: int, factor: int
) -> NDArray[np.float64]:
    """One scale's image as fractions, bordered by ``margin`` pixels of the next coarser
    scale upsampled by repeating each of its pixels ``factor``² times."""
    channels = kernels.CHANNELS
    side = size + 2 * margin
    level = np.empty((maps.shape[0], side, side, channels))
    if margin > 0:
        offset = size * (factor - 1) // 2
        coarse = maps[:, (scale + 1) * channels : (scale + 2) * channels].transpose(0, 2, 3, 1)
        upsampled = np.repeat(np.repeat(coarse, factor, axis=1), factor, axis=2)
        lo = offset - margin
        level[:] = upsampled[:, lo : lo + side, lo : lo + side] / 255.0
    fine = maps[:, scale * channels : (scale + 1) * channels].transpose(0, 2, 3, 1)
    level[:, margin : margin + size, margin : margin + size] = fine / 255.0
    return level
