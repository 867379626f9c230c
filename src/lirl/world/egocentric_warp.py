"""A kinematic prior for the next observation: o_t's maps moved by the robot's own motion.

The maps are egocentric (:func:`lirl.world.kernels.sample_egocentric`), so most of
o_{t+1} is o_t seen from the pose the robot drives to: one step of (v, ω) shifts and
turns the whole image. What is new is only what the tool sweeps (coverage), what the
lidar newly sees, and what enters each window at its edges — and at every scale but the
coarsest that last part is already in the next coarser scale, whose window is the
finer one's grown by the scale factor. This module predicts the moved part from the
action alone (issue 21, "a latent imagination that knows how the robot moves"):

* :func:`predicted_pose_change` — the robot's displacement over one step, in its frame
  at t, by the world's own unicycle integration (:func:`kernels.sweep_motion`) without
  its collision check or terrain speed factors;
* :func:`warp_maps` — each scale resampled at that pose by the world's own kernel
  (``sample_egocentric`` on a level built from the image, padded from the coarser
  scale), then the disc the tool sweeps along the step painted into every scale's
  coverage channel, so that a learned model has to predict only the rest.

Batches over a leading axis are supported: maps (B, scales·3, size, size) with actions (B, 2).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from lirl.world import kernels
from lirl.world.config import IN_MEMORY_MAP, EnvConfig
from lirl.world.scenarios import SCENARIOS
from lirl.world.state import (
    cells_per_pixel_for,
    collision_margin,
    coverage_reach,
    feasible_centres,
)

SUPERSAMPLE = 4
"""Sub-samples per pixel side with which the swept disc's coverage fraction is measured."""

STRAIGHT_TURN = 1e-9
"""A sub-step turning less than this (radians) is integrated as a straight line, as in
:func:`kernels.sweep_motion`."""


def cells_per_pixel(config: EnvConfig) -> int:
    """Grid cells a finest-scale pixel spans a side, as the world picks it for ``config``'s map.

    ``observation.cells_per_pixel`` when set; otherwise it depends on the map's size
    (:func:`lirl.world.state.cells_per_pixel_for`), which a generated scenario fixes
    (every variant has the family's side) and a map file gives. In-memory maps (the
    curriculum's rooms) vary per episode: pass the world's ``pixel_cells`` instead.
    """
    return _cells_per_pixel(config)


@functools.lru_cache(maxsize=16)
def _cells_per_pixel(config: EnvConfig) -> int:
    if config.observation.cells_per_pixel is not None:
        return config.observation.cells_per_pixel
    if config.map_path is not None:
        from lirl.world.env import fixed_map  # loads (and caches) the map file

        truth = fixed_map(config)
        assert truth is not None
        shape: tuple[int, int] = (truth.obstacles.shape[0], truth.obstacles.shape[1])
    elif config.scenario in SCENARIOS:
        metres = SCENARIOS[config.scenario].size if config.map_size is None else config.map_size
        side = round(metres / config.cell_size)
        shape = (side, side)
    else:
        what = "an in-memory map" if config.scenario == IN_MEMORY_MAP else config.scenario
        raise ValueError(
            f"the pixel size of {what} depends on the map: pass cells_per_pixel= "
            "(the world's pixel_cells) or set observation.cells_per_pixel"
        )
    return cells_per_pixel_for(config, shape)


def pixel_sides(config: EnvConfig, cells: int | None = None) -> tuple[float, ...]:
    """Side in metres of a pixel of every scale: cell · cells_per_pixel · factorˢ."""
    obs = config.observation
    base = cells_per_pixel(config) if cells is None else cells
    return tuple(config.cell_size * base * obs.scale_factor**s for s in range(obs.scales))


def _speeds(action: ArrayLike, config: EnvConfig) -> tuple[NDArray[np.float64], ...]:
    """(v, ω) of an action (or a batch (..., 2)), clipped to [-1, 1] as the env does."""
    a = np.asarray(action, dtype=np.float64)
    if a.shape[-1:] != (2,):
        raise ValueError(f"actions must end in 2 components (v, ω), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("actions must be finite")
    a = np.clip(a, -1.0, 1.0)
    robot = config.robot
    return a[..., 0] * robot.max_linear_speed, a[..., 1] * robot.max_angular_speed


def predicted_pose_change(action: ArrayLike, config: EnvConfig) -> tuple[Any, Any, Any]:
    """(dx, dy, dθ) of one step in the robot's frame at t: dx along the heading, dy to its left.

    The env scales the clipped action by (v_max, ω_max) and :func:`kernels.sweep_motion`
    integrates the unicycle over ``episode.dt`` in exact arcs of at most half a cell,
    which compose to one arc of radius v/ω (a straight line when a sub-step turns by
    less than :data:`STRAIGHT_TURN`). No collisions and no terrain slow-down: on open
    uniform ground this is where the world puts the robot. Floats for one action,
    arrays of shape (B,) for a batch (B, 2).
    """
    v, w = _speeds(action, config)
    dt = config.episode.dt
    steps = np.maximum(1.0, np.ceil(np.abs(v) * dt / (0.5 * config.cell_size)))
    straight = np.abs(w * dt / steps) < STRAIGHT_TURN
    turn = w * dt
    radius = v / np.where(straight, 1.0, w)
    dx = np.where(straight, v * dt, radius * np.sin(turn))
    dy = np.where(straight, 0.0, radius * (1.0 - np.cos(turn)))
    if np.ndim(v) == 0:
        return float(dx), float(dy), float(turn)
    return dx, dy, turn


def contact_pose_change(
    maps: NDArray[np.uint8], action: ArrayLike, config: EnvConfig, *, cells: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """(dx, dy, dθ) per sample (B, 3) where the world would move the robot if the obstacles
    it knows were all there are, and whether they stop it (B,).

    The finest scale's obstacle channel (pixels at least half obstacle) is the map, on a
    crop around the robot that one step cannot leave; on it the world's own feasibility
    (:func:`lirl.world.state.feasible_centres`: the disc clear of every obstacle pixel)
    and motion (:func:`kernels.sweep_motion`: sub-steps, a stop at the last feasible one,
    the turn in full). Obstacles the lidar has not seen, and terrain, are unknown to it;
    on free ground it is :func:`predicted_pose_change`. ``maps`` and ``action`` are a
    batch (B, scales·3, size, size) and (B, 2); ``cells`` as for :func:`warp_maps`.
    """
    maps = np.asarray(maps)
    actions = np.asarray(action, dtype=np.float64).reshape(-1, 2)
    if maps.ndim != 4 or maps.shape[0] != actions.shape[0]:
        raise ValueError(f"maps (B, C, H, W) and actions (B, 2) must match, got {maps.shape}")
    side = pixel_sides(config, cells)[0]
    robot, dt = config.robot, config.episode.dt
    v, w = _speeds(actions, config)
    size = maps.shape[-1]
    reach = robot.max_linear_speed * dt + robot.radius + collision_margin(side) + side
    lo = max(0, size // 2 - (int(math.ceil(reach / side)) + 1))
    crop = maps[:, kernels.OBSTACLE, lo : size - lo, lo : size - lo] >= 128
    start = (0.5 * (size - 1) - lo + 0.5) * side  # the robot's centre in the crop's metres
    terrain = np.ones(crop.shape[1:], dtype=np.float32)
    track = np.empty((int(math.ceil(robot.max_linear_speed * dt / (0.5 * side))) + 2, 2))
    change = np.empty((actions.shape[0], 3))
    collided = np.zeros(actions.shape[0], dtype=bool)
    for b in range(actions.shape[0]):
        feasible = feasible_centres(crop[b], side, robot.radius)
        pose = np.array([start, start, 0.0])
        _, collided[b], _ = kernels.sweep_motion(
            pose, float(v[b]), float(w[b]), dt, feasible, terrain, side, track
        )
        change[b] = (pose[0] - start, pose[1] - start, pose[2])
    return change, collided


def _sweep(
    action: ArrayLike, config: EnvConfig, pose_change: NDArray[np.float64] | None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Signed path length and curvature of the tool's arc over the step, per sample.

    From the action alone the arc is the whole v·dt. Given the pose the robot really
    reached, the arc keeps the action's curvature but ends at that pose's distance
    (a collision stops the robot on its arc: :func:`kernels.sweep_motion`).
    """
    v, w = _speeds(action, config)
    v, w = np.atleast_1d(v), np.atleast_1d(w)
    moving = v != 0.0
    curvature = np.where(moving, w / np.where(moving, v, 1.0), 0.0)
    length = v * config.episode.dt
    if pose_change is not None:
        chord = np.hypot(pose_change[:, 0], pose_change[:, 1])
        half_turn = 0.5 * curvature * chord
        bent = np.abs(half_turn) > 1e-12
        arc = np.where(
            bent,
            2.0 * np.arcsin(np.clip(half_turn, -1.0, 1.0)) / np.where(bent, curvature, 1.0),
            chord,
        )
        length = np.sign(v) * arc
    return length, curvature


@njit(cache=True)
def _distance_to_arc(px: float, py: float, length: float, curvature: float) -> float:
    """Distance from a point to the arc leaving the origin along +x (signed length, curvature).

    A point whose direction from the arc's centre lies within the arc's angular span is
    |distance to centre − radius| from it; any other is nearest to one of the arc's ends.
    """
    turn = curvature * length
    if abs(turn) < STRAIGHT_TURN:  # the segment from (0, 0) to (length, 0)
        along = min(max(px, min(length, 0.0)), max(length, 0.0))
        return math.hypot(px - along, py)
    radius = 1.0 / curvature  # signed: centre at (0, radius)
    phi = math.atan2(py - radius, px)
    start = -math.copysign(0.5 * math.pi, radius)
    span = (phi - start if turn >= 0.0 else start - phi) % (2.0 * math.pi)
    if span <= abs(turn):
        return abs(math.hypot(px, py - radius) - abs(radius))
    end_x, end_y = radius * math.sin(turn), radius * (1.0 - math.cos(turn))
    return min(math.hypot(px, py), math.hypot(px - end_x, py - end_y))


@njit(cache=True)
def _swept_distance(a: float, lft: float, sweep: np.ndarray) -> float:
    """Distance from the point at ego coordinates (a, l) at t+1 to the tool's arc;
    ``sweep`` is (dx, dy, cos dθ, sin dθ, length, curvature)."""
    c, s = sweep[2], sweep[3]
    px = sweep[0] + c * a - s * lft  # the same point in the robot's frame at t
    py = sweep[1] + s * a + c * lft
    return _distance_to_arc(px, py, sweep[4], sweep[5])


@njit(cache=True)
def _covered_fraction(
    a: float, lft: float, side: float, sweep: np.ndarray, reach: float, tool: float, sub: int
) -> float:
    """The fraction of the pixel centred at (a, l) that the tool's disc sweeps.

    The distance to the arc is 1-Lipschitz, so a pixel whose centre lies more than half
    its diagonal inside or outside the swept region is all or nothing; a pixel the
    region's edge crosses is measured by ``sub``² points or more over the part of it the
    sweep can reach (no farther apart than a quarter of the tool radius), so a tool much
    smaller than a coarse pixel still gets its share of it.
    """
    distance = _swept_distance(a, lft, sweep)
    slack = side * math.sqrt(0.5)
    if distance + slack <= tool:
        return 1.0
    if abs(distance - tool) >= slack:
        return 0.0
    a0, a1 = max(a - 0.5 * side, -reach), min(a + 0.5 * side, reach)
    l0, l1 = max(lft - 0.5 * side, -reach), min(lft + 0.5 * side, reach)
    if a1 <= a0 or l1 <= l0:
        return 0.0
    n = max(sub, math.ceil(4.0 * max(a1 - a0, l1 - l0) / tool))
    inside = 0
    for u in range(n):
        point_l = l0 + (u + 0.5) / n * (l1 - l0)
        for v in range(n):
            if _swept_distance(a0 + (v + 0.5) / n * (a1 - a0), point_l, sweep) <= tool:
                inside += 1
    return inside / (n * n) * (a1 - a0) * (l1 - l0) / (side * side)


ARC_POINTS = 8
"""Chords of the tool's arc whose ends bound the region it sweeps (:func:`_swept_box`)."""


@njit(cache=True)
def _swept_box(sweep: np.ndarray, tool: float) -> tuple[float, float, float, float]:
    """(a_min, a_max, l_min, l_max) in the frame at t+1 of a box holding everything within
    ``tool`` of the arc: the box of :data:`ARC_POINTS` + 1 points along it, grown by the
    tool radius and by how far a chord between them strays from the arc (κ·chord²/8)."""
    dx, dy, c, s, length, curvature = sweep
    a_min, a_max, l_min, l_max = math.inf, -math.inf, math.inf, -math.inf
    for k in range(ARC_POINTS + 1):
        along = length * k / ARC_POINTS
        turn = curvature * along
        if abs(turn) < STRAIGHT_TURN:
            px, py = along, 0.0
        else:
            px, py = math.sin(turn) / curvature, (1.0 - math.cos(turn)) / curvature
        a = c * (px - dx) + s * (py - dy)  # the arc's point in the frame at t+1
        lft = -s * (px - dx) + c * (py - dy)
        a_min, a_max = min(a_min, a), max(a_max, a)
        l_min, l_max = min(l_min, lft), max(l_max, lft)
    chord = abs(length) / ARC_POINTS
    grow = tool + abs(curvature) * chord * chord / 8.0 + 1e-9
    return a_min - grow, a_max + grow, l_min - grow, l_max + grow


@njit(cache=True)
def _pixels_meeting(
    low: float, high: float, side: float, half: float, lo: int, hi: int
) -> tuple[int, int]:
    """The range of pixel indices in ``lo:hi`` whose side (centre (k − half)·side) meets
    [low, high]."""
    first = max(lo, int(math.ceil(low / side + half - 0.5)))
    last = min(hi, int(math.floor(high / side + half + 0.5)) + 1)
    return first, max(first, last)


@njit(cache=True)
def _paint_kernel(
    coverage: np.ndarray,
    lo: int,
    hi: int,
    side: float,
    sweeps: np.ndarray,
    reaches: np.ndarray,
    tool: float,
    sub: int,
) -> None:
    """Raise ``coverage`` (B, size, size) to each pixel's swept fraction, rows ``lo:hi`` and
    columns ``lo:hi`` (columns run along the heading (a), rows along its left normal (l)).
    A pixel already wholly covered is skipped: no fraction raises it."""
    half = 0.5 * (coverage.shape[-1] - 1)
    for b in range(coverage.shape[0]):
        a_min, a_max, l_min, l_max = _swept_box(sweeps[b], tool)
        # The pixels whose square meets the box; every other one is swept by nothing.
        i0, i1 = _pixels_meeting(l_min, l_max, side, half, lo, hi)
        j0, j1 = _pixels_meeting(a_min, a_max, side, half, lo, hi)
        for i in range(i0, i1):
            lft = (i - half) * side
            for j in range(j0, j1):
                if coverage[b, i, j] == 255:
                    continue
                fraction = _covered_fraction(
                    (j - half) * side, lft, side, sweeps[b], reaches[b], tool, sub
                )
                painted = math.floor(fraction * 255.0 + 0.5)
                if painted > coverage[b, i, j]:
                    coverage[b, i, j] = painted


def _level(
    maps: NDArray[np.uint8], scale: int, margin: int, size: int, factor: int
) -> NDArray[np.float32]:
    """Count level (B, size + 2·margin, size + 2·margin, 3) of one scale, as fractions.

    The scale's image sits in the middle; the border of ``margin`` pixels comes from the
    next coarser scale upsampled by the factor (each coarse pixel repeated), in which the
    finer window is the central 1/factor (both centred on the robot, sides grown by the
    factor). The coarsest scale has no border: past it lies only the outside of the map,
    which the kernel reads as obstacle.
    """
    side = size + 2 * margin
    offset = size * (factor - 1) // 2
    if margin > 0 and ((scale + 2) * kernels.CHANNELS > maps.shape[1] or margin > offset):
        raise ValueError(f"scale {scale} has no coarser scale to fill a {margin}-pixel border")
    level = np.empty((maps.shape[0], side, side, kernels.CHANNELS), dtype=np.float32)
    # Row (and column) k of the border is row (offset − margin + k) // factor of the
    # coarser image upsampled by the factor (half a fine pixel short when size·(factor−1)
    # is odd); the coarsest scale has no border (margin 0).
    coarse_index = (np.arange(side) + offset - margin) // factor
    _fill_level(maps, scale * kernels.CHANNELS, margin, coarse_index, level)
    return level


@njit(cache=True)
def _fill_level(
    maps: np.ndarray, first_channel: int, margin: int, coarse_index: np.ndarray, level: np.ndarray
) -> None:
    """``level`` (B, side, side, 3): the channels from ``first_channel`` on in the middle,
    the next scale's around them (its row and column ``coarse_index[k]`` at the level's
    row or column k), as fractions of 255."""
    channels = level.shape[3]
    size = maps.shape[2]
    to_fraction = np.float32(1.0 / 255.0)
    for b in range(level.shape[0]):
        for i in range(level.shape[1]):
            for j in range(level.shape[2]):
                fi, fj = i - margin, j - margin
                inside = 0 <= fi < size and 0 <= fj < size
                for ch in range(channels):
                    if inside:
                        value = maps[b, first_channel + ch, fi, fj]
                    else:
                        coarse = first_channel + channels + ch
                        value = maps[b, coarse, coarse_index[i], coarse_index[j]]
                    level[b, i, j, ch] = value * to_fraction


def _paint_sweep(
    out: NDArray[np.uint8],
    scale: int,
    side: float,
    sweeps: NDArray[np.float64],
    reaches: NDArray[np.float64],
    tool_radius: float,
    supersample: int,
) -> None:
    """Raise every pixel's coverage at ``scale`` to the fraction of it the tool's disc
    sweeps on the arc (:func:`_covered_fraction`); coverage is never lowered.

    ``sweeps`` is (B, 6): (dx, dy, cos dθ, sin dθ, length, curvature); ``reaches`` (B,)
    bounds each sweep's distance from the robot at t+1. Only the window around the robot
    that any sample's sweep can reach is visited.
    """
    size = out.shape[-1]
    half = 0.5 * (size - 1)
    extent = int(math.ceil(float(np.max(reaches)) / side)) + 1
    lo, hi = max(0, int(math.floor(half - extent))), min(size, int(math.ceil(half + extent)) + 1)
    coverage = out[:, scale * kernels.CHANNELS + kernels.COVERAGE]
    _paint_kernel(coverage, lo, hi, side, sweeps, reaches, tool_radius, supersample)


def warp_maps(
    maps: NDArray[np.uint8],
    action: ArrayLike,
    config: EnvConfig,
    *,
    pose_change: ArrayLike | None = None,
    cells: int | None = None,
    paint: bool = True,
    supersample: int = SUPERSAMPLE,
    swept_area: NDArray[np.float64] | None = None,
) -> NDArray[np.uint8]:
    """o_t's maps moved into the frame of the next pose, with the tool's sweep painted in.

    ``maps`` is one observation's (scales·3, size, size) uint8 or a batch with a leading
    axis, ``action`` the matching (2,) or (B, 2). Every scale is resampled bilinearly by
    :func:`kernels.sample_egocentric` at the predicted next pose
    (:func:`predicted_pose_change`; ``pose_change`` (dx, dy, dθ) per sample overrides it,
    e.g. the true one from the env's ``info["pose"]``), from a level of the image's
    fractions padded with the next coarser scale so that pixels moving in at the window's
    edge come from it. Then the disc the tool sweeps along the step is painted into
    every scale's coverage channel (``paint=False`` leaves the resampled maps only): each
    pixel at least the fraction of it the disc covers. In the exploration mode, which
    covers what the sensor sees from the pose it reaches, that is the sensing disc around
    the next pose instead (occlusion is not modelled: nothing here knows the walls the
    lidar has not seen). Obstacles and frontiers are moved only. ``cells`` is the world's
    ``pixel_cells`` where the config alone does not fix it (:func:`cells_per_pixel`).
    ``swept_area`` (B,), if given, receives each sample's area in m² that the painting
    newly covers (:func:`_newly_covered`): what the world's R_area counts
    (:meth:`EnvConfig.area_reward` turns it into reward).
    """
    obs = config.observation
    size, factor, scales = obs.size, obs.scale_factor, obs.scales
    maps = np.asarray(maps)
    single = maps.ndim == 3
    batch = maps[None] if single else maps
    expected = (scales * kernels.CHANNELS, size, size)
    if batch.ndim != 4 or batch.shape[1:] != expected:
        raise ValueError(f"maps must be {expected} or (B, *{expected}), got {maps.shape}")
    if batch.dtype != np.uint8:
        raise ValueError(f"maps must be uint8 in [0, 255] like the env's, got {batch.dtype}")
    batch = np.ascontiguousarray(batch)
    actions = np.asarray(action, dtype=np.float64).reshape(-1, 2)
    if actions.shape[0] != batch.shape[0]:
        raise ValueError(f"{batch.shape[0]} maps need as many actions, got {actions.shape[0]}")
    if pose_change is None:
        change = np.stack(predicted_pose_change(actions, config), axis=-1)
        given = None
    else:
        change = np.asarray(pose_change, dtype=np.float64).reshape(-1, 3)
        if change.shape[0] != batch.shape[0]:
            raise ValueError(f"{batch.shape[0]} maps need as many pose changes")
        given = change
    sides = pixel_sides(config, cells)
    if batch.shape[0] == 0:
        return batch.copy()
    half = 0.5 * (size - 1)
    reach = float(np.max(np.hypot(change[:, 0], change[:, 1])))
    out = np.empty_like(batch)
    for scale, side in enumerate(sides):
        last = scale == scales - 1
        # A rotated window's corners reach half·(√2 − 1) past it; bilinear taps one more.
        needed = int(math.ceil(reach / side + half * (math.sqrt(2.0) - 1.0))) + 2
        margin = 0 if last else min(needed, size * (factor - 1) // 2)
        level = _level(batch, scale, margin, size, factor)
        centre = (half + margin + 0.5) * side  # the robot at t, in the level's metres
        channels = slice(scale * kernels.CHANNELS, (scale + 1) * kernels.CHANNELS)
        for b in range(batch.shape[0]):
            pose = np.array([centre + change[b, 0], centre + change[b, 1], change[b, 2]])
            kernels.sample_egocentric((level[b],), pose, side, 1, 1, size, out[b, channels])
    if paint:
        unpainted = out[:, COVERAGE_CHANNELS].copy() if swept_area is not None else None
        sweeps, reaches, tool = _painted_regions(actions, change, given, config)
        for scale, side in enumerate(sides):
            _paint_sweep(out, scale, side, sweeps, reaches, tool, supersample)
        if unpainted is not None:
            assert swept_area is not None
            swept_area[:] = _newly_covered(unpainted, out[:, COVERAGE_CHANNELS], sides, factor)
    elif swept_area is not None:
        swept_area[:] = 0.0
    return out[0] if single else out


COVERAGE_CHANNELS = slice(kernels.COVERAGE, None, kernels.CHANNELS)
"""Every scale's coverage channel of a batch of maps (B, scales·3, size, size)."""


def _newly_covered(
    before: NDArray[np.uint8], after: NDArray[np.uint8], sides: tuple[float, ...], factor: int
) -> NDArray[np.float64]:
    """m² each sample's coverage (B, scales, size, size) rose by, read from the finest
    scale that holds each place: the finest window whole, then of every coarser scale the
    ring outside the finer window (its central size/factor pixels), so that a disc larger
    than the finest window (exploration's sensing disc) is counted whole, at the coarser
    resolution where it lies."""
    size = before.shape[-1]
    inner = size // factor
    lo = (size - inner) // 2
    rise = after.astype(np.int32) - before  # painting only raises
    total = np.zeros(rise.shape[0])
    for scale, side in enumerate(sides):
        pixels = rise[:, scale].sum(axis=(1, 2))
        if scale > 0:  # the finer window's part was counted at the finer scale
            pixels = pixels - rise[:, scale, lo : lo + inner, lo : lo + inner].sum(axis=(1, 2))
        total += pixels * (side * side / 255.0)
    return total


def _painted_regions(
    actions: NDArray[np.float64],
    change: NDArray[np.float64],
    given: NDArray[np.float64] | None,
    config: EnvConfig,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """What :func:`_paint_sweep` paints per sample: the arcs (B, 6), their reach from the
    robot at t+1 (B,) and the disc's radius.

    Mowing covers the tool's disc along the whole arc; exploration covers the sensing
    disc around the pose reached (:func:`lirl.world.state.coverage_reach`), an arc of
    no length at t+1's own origin.
    """
    radius, at_end_only = coverage_reach(config)
    count = actions.shape[0]
    if at_end_only:
        sweeps = np.tile(np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), (count, 1))
        return sweeps, np.full(count, radius), radius
    length, curvature = _sweep(actions, config, given)
    turn = change[:, 2]
    sweeps = np.column_stack([change[:, :2], np.cos(turn), np.sin(turn), length, curvature])
    # Every point of the arc lies within its length of its end, the robot at t+1.
    reaches = np.maximum(np.abs(length), np.hypot(change[:, 0], change[:, 1])) + radius
    return sweeps, reaches, radius
