"""The most an exploring robot can see of a map's reachable area: a ceiling on coverage.

    python benchmarks/visible_bound.py --map ../shared/maps/rl-cpp/train_5_9.png \
        --meters-per-pixel 0.0375 [--preset rl-cpp]

In exploration mode the world counts as reachable every free cell within the sensing
range of the robot's drivable region and in the same free (8-connected) component as its
start (``lirl.world.state.reachable_cells``).  A free component may run through a gap
narrower than the robot into rooms no drivable pose can see; those cells are counted, yet
no controller can cover them.  This casts the coverage sensor's rays (every 0.7 cell of arc
at the sensing range, as the world does) from every cell on the drivable region's boundary
— whatever a pose inside sees outside the region, the boundary cell where its line of
sight leaves the region sees too, and nearer — and prints the share of the reachable
cells any of them sees.
"""

from __future__ import annotations

import argparse
import math

import numba
import numpy as np
from scipy import ndimage

from lirl.world.env import CoverageEnv
from lirl.world.overrides import build_env_config


@numba.njit(cache=True)
def cast_from(
    obstacles: np.ndarray, rows: np.ndarray, cols: np.ndarray, reach: float, rays: int
) -> np.ndarray:
    """[H, W] uint8: the cells some ray from a (rows[k], cols[k]) centre meets before an
    obstacle, within ``reach`` cells (half-cell steps along each ray)."""
    h, w = obstacles.shape
    seen = np.zeros((h, w), dtype=np.uint8)
    for k in range(rows.shape[0]):
        r0, c0 = rows[k] + 0.5, cols[k] + 0.5
        for a in range(rays):
            angle = 2.0 * math.pi * a / rays
            dr, dc = math.sin(angle), math.cos(angle)
            t = 0.0
            while t <= reach:
                r, c = int(math.floor(r0 + dr * t)), int(math.floor(c0 + dc * t))
                if r < 0 or r >= h or c < 0 or c >= w or obstacles[r, c]:
                    break
                seen[r, c] = 1
                t += 0.5
    return seen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--map", required=True)
    parser.add_argument("--meters-per-pixel", type=float, required=True)
    parser.add_argument("--preset")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = build_env_config(
        map_path=args.map,
        meters_per_pixel=args.meters_per_pixel,
        preset=args.preset,
        coverage="exploration",
    )
    env = CoverageEnv(config)
    env.reset(seed=args.seed)
    world = env.world
    labels, _ = ndimage.label(world.feasible.astype(bool), structure=np.ones((3, 3), bool))
    region = labels == labels[world.start_cell]
    boundary = region & ~ndimage.binary_erosion(region, structure=np.ones((3, 3), bool))
    rows, cols = np.nonzero(boundary)
    reach = config.coverage.sensing_range / world.cell_size
    seen = cast_from(
        world.truth.astype(np.uint8),
        rows.astype(np.int64),
        cols.astype(np.int64),
        reach,
        int(math.ceil(2.0 * math.pi * reach / 0.7)),
    )
    reachable = world.reachable.astype(bool)
    visible = reachable & (region | (seen > 0))
    area = world.cell_size**2
    robot = args.preset or "default robot"
    print(
        f"{args.map} ({robot}): reachable {reachable.sum() * area:.1f} m², "
        f"visible from a drivable pose {visible.sum() * area:.1f} m²: "
        f"coverage can reach at most {100 * visible.sum() / reachable.sum():.1f} %"
    )


if __name__ == "__main__":
    main()
