"""Lidar depths and the total-variation reward against hand-computed values."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage

from lirl.world import kernels, reference
from lirl.world.config import EnvConfig, ObservationConfig, RewardConfig
from lirl.world.env import CoverageEnv

from .conftest import CELL, small_config, walled_room


@pytest.mark.parametrize(
    ("angle", "expected"),
    [
        (0.0, 7.9 - 2.05),  # east wall's inner face at x = 79·0.1
        (math.pi, 2.05 - 0.1),  # west wall's inner face at x = 0.1
        (math.pi / 2, 5.9 - 3.05),  # south (row 59) inner face at y = 5.9
        (-math.pi / 2, 3.05 - 0.1),
    ],
)
def test_ray_distance_equals_distance_to_the_wall(angle: float, expected: float) -> None:
    grid = walled_room()
    passed = np.zeros(256, dtype=np.int64)
    distance, row, col, _ = kernels.cast_ray(grid, 2.05, 3.05, angle, 20.0, CELL, passed)
    assert distance == pytest.approx(expected, abs=1e-9)
    assert grid[row, col] == 1


def test_oblique_ray_meets_the_wall_where_geometry_says() -> None:
    grid = walled_room()
    passed = np.zeros(256, dtype=np.int64)
    angle = math.radians(30.0)
    distance, _, _, _ = kernels.cast_ray(grid, 2.05, 3.05, angle, 20.0, CELL, passed)
    # The ray hits the east face x = 7.9 unless the south face y = 5.9 comes first.
    to_east = (7.9 - 2.05) / math.cos(angle)
    to_south = (5.9 - 3.05) / math.sin(angle)
    assert distance == pytest.approx(min(to_east, to_south), abs=1e-9)


def test_ray_beyond_range_reports_the_range() -> None:
    passed = np.zeros(256, dtype=np.int64)
    distance, row, _, _ = kernels.cast_ray(walled_room(), 2.05, 3.05, 0.0, 1.5, CELL, passed)
    assert distance == 1.5 and row == -1


def test_observed_lidar_is_normalized_depth(room_file: Path) -> None:
    config = small_config(room_file)
    env = CoverageEnv(config)
    obs, _ = env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    stride = config.lidar.beams // config.lidar.observed_beams
    assert obs["lidar"][0] == pytest.approx(min(7.9 - 2.05, 4.0) / 4.0, abs=1e-6)
    np.testing.assert_allclose(obs["lidar"], env.world.depths[::stride] / 4.0, atol=1e-6)


def test_known_obstacles_are_only_what_the_lidar_hit(room_file: Path) -> None:
    env = CoverageEnv(small_config(room_file))
    env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    world = env.world
    assert world.known_obstacle.sum() > 0
    assert np.all(world.truth[world.known_obstacle == 1] == 1)
    assert world.known_obstacle.sum() < world.truth.sum()  # not the whole map at once
    assert np.all(world.truth[world.known_free == 1] == 0)


def test_tv_of_a_single_covered_cell() -> None:
    grid = np.zeros((5, 5), dtype=np.uint8)
    grid[2, 2] = 1
    # Terms at (2,2): sqrt(1+1); at (1,2) and (2,1): 1 each.
    assert kernels.total_variation(grid, 0, 5, 0, 5) == pytest.approx(2 + math.sqrt(2))
    assert reference.total_variation(grid) == pytest.approx(2 + math.sqrt(2))


def test_tv_kernel_equals_the_formula_on_random_patterns() -> None:
    rng = np.random.default_rng(0)
    for _ in range(10):
        grid = (rng.random((17, 23)) < 0.4).astype(np.uint8)
        assert kernels.total_variation(grid, 0, 17, 0, 23) == pytest.approx(
            reference.total_variation(grid)
        )


def test_tv_of_a_covered_band_is_its_boundary_length() -> None:
    grid = np.zeros((20, 20), dtype=np.uint8)
    grid[5:9, :] = 1  # a band across the map: two straight edges of 20 cells
    assert kernels.total_variation(grid, 0, 20, 0, 20) == pytest.approx(40.0)


def test_reward_terms_follow_the_paper(room_file: Path) -> None:
    """R_area = λ A_new / (2 r v Δt); R_TV = −λ_TV ΔTV / (2 v Δt); driving straight ahead."""
    reward = RewardConfig(area_weight=1.0, tv_weight=0.5, collision_penalty=3.0)
    config = small_config(room_file, reward=reward)
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    world = env.world
    tv_before = reference.total_variation(world.covered)
    covered_before = int(world.covered.sum())
    _, total, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    new_area = (int(world.covered.sum()) - covered_before) * CELL * CELL
    tv_delta = (reference.total_variation(world.covered) - tv_before) * CELL
    v, dt, r = config.robot.max_linear_speed, config.episode.dt, config.robot.tool_radius
    assert info["new_area"] == pytest.approx(new_area)
    assert info["reward_area"] == pytest.approx(new_area / (2 * r * v * dt))
    assert info["reward_tv"] == pytest.approx(-0.5 * tv_delta / (2 * v * dt))
    assert 0.5 < info["reward_area"] <= 1.2  # a straight step covers about one swath × v Δt
    assert total == pytest.approx(info["reward_area"] + info["reward_tv"])
    assert abs(info["reward_tv"]) < info["reward_area"]


def test_collision_costs_the_penalty(room_file: Path) -> None:
    config = small_config(room_file, reward=RewardConfig(collision_penalty=3.0))
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (7.45, 3.05, 0.0)})  # facing the east wall
    _, total, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert info["collided"] and info["collisions"] == 1
    assert info["reward_collision"] == -3.0
    assert total == pytest.approx(
        info["reward_area"] + info["reward_tv"] + info["reward_collision"]
    )


@pytest.mark.parametrize("rows", [30, 60])
def test_a_penalty_share_costs_the_same_share_of_any_rooms_area_reward(
    rows: int, tmp_path: Path
) -> None:
    path = tmp_path / "room.npy"
    np.save(path, walled_room(rows=rows, cols=80))
    config = small_config(path, reward=RewardConfig(collision_penalty_share=0.01))
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (7.45, 1.55, 0.0)})  # facing the east wall
    _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert info["collided"]
    everything = config.area_reward(env.world.reachable_area)  # R_area of covering it all
    assert info["reward_collision"] == pytest.approx(-0.01 * everything)
    assert everything > (100 if rows == 60 else 40)  # the larger room costs more per collision


def test_the_stall_penalty_starts_after_stall_after_seconds_without_new_coverage(
    room_file: Path,
) -> None:
    config = small_config(room_file, reward=RewardConfig(stall_penalty=0.25, stall_after=1.0))
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    still, ahead = np.zeros(2, dtype=np.float32), np.array([1.0, 0.0], dtype=np.float32)
    stall = [env.step(still)[4]["reward_stall"] for _ in range(3)]  # 0.5, 1.0, 1.5 s
    assert stall == [0.0, -0.25, -0.25]
    _, total, _, _, info = env.step(ahead)  # new ground: no penalty on the step that finds it
    assert info["new_area"] > 0 and info["reward_stall"] == 0.0
    assert total == pytest.approx(info["reward_area"] + info["reward_tv"])
    assert env.step(still)[4]["reward_stall"] == 0.0  # the clock restarted at the new ground


def test_the_stall_clock_counts_the_time_without_new_coverage_and_restarts_at_new_ground(
    room_file: Path,
) -> None:
    from gymnasium.utils.env_checker import check_env

    config = small_config(room_file, observation=ObservationConfig(size=16, stall_clock=2.0))
    env = CoverageEnv(config)
    assert "stall_clock" not in CoverageEnv(small_config(room_file)).observation_space.spaces
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    still, ahead = np.zeros(2, dtype=np.float32), np.array([1.0, 0.0], dtype=np.float32)
    clock = [float(obs["stall_clock"][0])]
    clock += [float(env.step(still)[0]["stall_clock"][0]) for _ in range(5)]  # 0.5 s a step
    assert clock == [0.0, 0.25, 0.5, 0.75, 1.0, 1.0]  # over 2 s, capped at 1
    obs, _, _, _, info = env.step(ahead)
    assert info["new_area"] > 0 and obs["stall_clock"][0] == 0.0
    assert obs["stall_clock"].dtype == np.float32 and obs["stall_clock"].shape == (1,)


def test_the_stall_clock_is_seconds_not_a_switch() -> None:
    with pytest.raises(ValueError, match="stall_clock is a number of seconds"):
        ObservationConfig(stall_clock=True)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="observation.stall_clock must be a positive"):
        ObservationConfig(stall_clock=0.0)


def test_a_world_that_ends_on_collision_terminates_there(room_file: Path) -> None:
    from dataclasses import replace

    base = small_config(room_file)
    config = replace(base, episode=replace(base.episode, end_on_collision=True))
    env = CoverageEnv(config)
    env.reset(seed=0, options={"start_pose": (2.05, 3.05, 0.0)})
    _, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not info["collided"] and not terminated
    env.reset(seed=0, options={"start_pose": (7.45, 3.05, 0.0)})
    _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert info["collided"] and terminated and not truncated


def test_terrain_scales_the_speed() -> None:
    """Outdoor terrain classes scale v_max: on a 0.4 factor the robot covers 0.4 of the way."""
    feasible = np.ones((100, 100), dtype=np.uint8)
    track = np.zeros((64, 2))
    for factor in (1.0, 0.4):
        speed = np.full((100, 100), factor, dtype=np.float32)
        pose = np.array([2.0, 5.0, 0.0])
        _, collided, length = kernels.sweep_motion(
            pose, 2.0, 0.0, 0.5, feasible, speed, CELL, track
        )
        assert not collided
        assert length == pytest.approx(factor * 1.0)
        assert pose[0] == pytest.approx(2.0 + factor * 1.0)


def test_motion_follows_the_unicycle_arc() -> None:
    """v = 1, ω = π/2 for 1 s from the origin heading +x ends on the circle of radius 2/π."""
    feasible = np.ones((100, 100), dtype=np.uint8)
    speed = np.ones((100, 100), dtype=np.float32)
    track = np.zeros((64, 2))
    pose = np.array([3.0, 3.0, 0.0])
    kernels.sweep_motion(pose, 1.0, math.pi / 2, 1.0, feasible, speed, CELL, track)
    radius = 2 / math.pi
    assert pose[0] == pytest.approx(3.0 + radius)
    assert pose[1] == pytest.approx(3.0 + radius)
    assert pose[2] == pytest.approx(math.pi / 2)


def test_a_wall_stops_the_robot_but_not_its_turn() -> None:
    """Pushing into a wall while turning: no translation, the whole ω·dt of rotation, so a
    policy that drives forward and turns frees itself (a frozen heading trapped it)."""
    feasible = np.ones((100, 100), dtype=np.uint8)
    feasible[:, 60:] = 0  # a wall 3.0 m to the right of the origin's column
    speed = np.ones((100, 100), dtype=np.float32)
    track = np.zeros((64, 2))
    pose = np.array([60 * CELL - 0.01, 3.0, 0.0])  # against the wall, facing it
    start = pose.copy()
    _, collided, length = kernels.sweep_motion(pose, 1.0, 1.0, 0.5, feasible, speed, CELL, track)
    assert collided and length == 0.0
    assert pose[:2] == pytest.approx(start[:2])
    assert pose[2] == pytest.approx(0.5)  # ω·dt, as if the wall were not there


def test_tv_term_is_smaller_than_the_area_term_on_average(room_config: EnvConfig) -> None:
    """§3.1.3: λ_TV is chosen so that |R_TV| < |R_area| on average."""
    env = CoverageEnv(room_config)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    area, tv = [], []
    for _ in range(300):
        _, _, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        area.append(info["reward_area"])
        tv.append(abs(info["reward_tv"]))
    assert np.mean(tv) < np.mean(area)


@pytest.mark.parametrize(
    ("pose", "wall_ahead"),
    [
        ((6.9, 3.0, 0.0), "east"),
        ((1.1, 3.0, math.pi), "west"),
        ((4.0, 4.9, math.pi / 2), "south"),
        ((4.0, 1.1, -math.pi / 2), "north"),
    ],
)
def test_maps_are_egocentric_with_the_heading_along_the_columns(
    room_file: Path, pose: tuple[float, float, float], wall_ahead: str
) -> None:
    """Whatever the heading, the wall in front shows up on the right of the finest map."""
    env = CoverageEnv(small_config(room_file))
    obs, _ = env.reset(seed=0, options={"start_pose": pose})
    obstacles = obs["maps"][1].astype(int)  # scale 0, known-obstacle channel
    size = obstacles.shape[1]
    ahead, behind = obstacles[:, size // 2 + 4 :], obstacles[:, : size // 2 - 4]
    assert ahead.sum() > 0, wall_ahead
    assert behind.sum() == 0, wall_ahead
    # The wall runs across the heading: it fills many rows of one column band.
    assert (ahead.max(axis=1) > 0).sum() > size // 2


def test_exploration_counts_what_a_drivable_pose_sees_not_a_pocket_behind_a_slit() -> None:
    """A one-cell slit (narrower than the robot) into a pocket: only the fan seen through it
    counts; the free cells off every sight line are not coverable, so not counted."""
    from lirl.world.state import EIGHT_CONNECTED, feasible_centres, reachable_cells

    cell, radius = 0.05, 0.15
    obstacles = np.zeros((60, 90), dtype=bool)
    obstacles[0, :] = obstacles[-1, :] = obstacles[:, 0] = obstacles[:, -1] = True
    obstacles[:, 45:47] = True  # the wall between the room (left) and the pocket (right)
    obstacles[30, 45:47] = False  # its slit, one cell wide
    feasible = feasible_centres(obstacles, cell, radius).astype(bool)
    labels, _ = ndimage.label(feasible, structure=EIGHT_CONNECTED)
    room = labels == labels[30, 20]
    assert not room[:, 45:].any()  # the robot cannot pass the slit
    seen = reachable_cells(obstacles, room, cell, 10.0, line_of_sight=True).astype(bool)
    pocket = ~obstacles[:, 47:-1]
    counted = seen[:, 47:-1] & pocket
    assert counted[30, :].all()  # straight through the slit: seen all the way
    assert not counted[2, -3] and not counted[-3, -3]  # the far corners: off every sight line
    assert 0.05 < counted.sum() / pocket.sum() < 0.6
    mowing = reachable_cells(obstacles, room, cell, radius, line_of_sight=False)
    assert not mowing[:, 47:].any()
