"""The kinematic prior of the next observation (lirl.world.egocentric_warp, issue 21).

Every check against the env drives the office preset (map 1) with uniform random
actions and keeps the steps on which the world moved the robot freely: no collision,
and no cell the tool's disc passes over outside the reachable area (a wall's side,
where the env paints nothing).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from lirl.world import egocentric_warp as ew
from lirl.world import reference
from lirl.world.config import IN_MEMORY_MAP, EnvConfig, RobotConfig
from lirl.world.env import CoverageEnv
from lirl.world.grid import GroundTruthMap, uniform_terrain
from lirl.world.kernels import CHANNELS, COVERAGE, OBSTACLE
from lirl.world.scenarios import scenario_config

STEPS = 300
# Measured on these 300 steps (seed 0, 221 of them free): mean |warp − env| of the coverage
# channel per scale in 0–255 units is 4.86 / 1.66 / 0.31 / 0.04 (worst step 14.2 / 2.9 /
# 0.57 / 0.10), with 88.9 / 93.2 / 98.8 / 99.9 % of pixels within 8 units; two thirds of the
# finest scale's error is at its edges, where pixels come in from the 4× coarser scale.
# The bounds leave some headroom.
MEAN_ABS = (6.0, 2.5, 0.6, 0.1)
SHARE_WITHIN = (0.85, 0.90, 0.97, 0.99)  # of pixels within 8 units (3 %)
WITHIN = 8


@pytest.fixture(scope="module")
def office() -> EnvConfig:
    return scenario_config("office", map_seed=1)


def pose_in_frame(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """(dx, dy, dθ) of ``after`` in the robot's frame at ``before``."""
    d = after[:2] - before[:2]
    c, s = math.cos(before[2]), math.sin(before[2])
    turn = math.remainder(after[2] - before[2], 2 * math.pi)
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], turn])


def moved_freely(env: CoverageEnv, before: np.ndarray, action: np.ndarray) -> bool:
    """True if every cell within the tool radius of the step's arc is reachable."""
    world, config = env.world, env.config
    cell, radius = config.cell_size, config.robot.tool_radius
    c, s = math.cos(before[2]), math.sin(before[2])
    rows, cols = world.reachable.shape
    for u in np.linspace(1e-6, 1.0, 11):  # along the arc: the same step, shorter
        episode = dataclasses.replace(config.episode, dt=u * config.episode.dt)
        dx, dy, _ = ew.predicted_pose_change(action, dataclasses.replace(config, episode=episode))
        x, y = before[0] + c * dx - s * dy, before[1] + s * dx + c * dy
        r0, r1 = int((y - radius) / cell) - 1, int((y + radius) / cell) + 2
        c0, c1 = int((x - radius) / cell) - 1, int((x + radius) / cell) + 2
        if r0 < 0 or c0 < 0 or r1 > rows or c1 > cols:
            return False
        ys = (np.arange(r0, r1)[:, None] + 0.5) * cell - y
        xs = (np.arange(c0, c1)[None, :] + 0.5) * cell - x
        near = xs * xs + ys * ys <= radius * radius
        if not world.reachable[r0:r1, c0:c1][near].all():
            return False
    return True


@pytest.fixture(scope="module")
def transitions(office: EnvConfig) -> list[dict[str, np.ndarray]]:
    """Free steps of random office driving: maps before and after, action, true pose change."""
    env = CoverageEnv(office)
    obs, info = env.reset(seed=0)
    rng = np.random.default_rng(0)
    kept = []
    for _ in range(STEPS):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        before = np.array(info["pose"])
        nxt, _, terminated, truncated, info = env.step(action)
        if not info["collided"] and moved_freely(env, before, action):
            kept.append(
                {
                    "maps": obs["maps"],
                    "next": nxt["maps"],
                    "action": action,
                    "change": pose_in_frame(before, np.array(info["pose"])),
                    "new_area": info["new_area"],
                }
            )
        if terminated or truncated:
            nxt, info = env.reset()
        obs = nxt
    return kept


def test_cells_per_pixel_is_the_worlds(office: EnvConfig) -> None:
    env = CoverageEnv(office)
    env.reset(seed=0)
    assert ew.cells_per_pixel(office) == env.world.pixel_cells
    sides = ew.pixel_sides(office)
    assert sides == pytest.approx([0.1 * 4**s for s in range(4)])


def test_predicted_pose_change_is_where_the_world_moves_the_robot(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    assert len(transitions) > 150
    for step in transitions:
        predicted = ew.predicted_pose_change(step["action"], office)
        np.testing.assert_allclose(predicted, step["change"], atol=1e-9)
    batch = np.stack([step["action"] for step in transitions])
    dx, dy, turn = ew.predicted_pose_change(batch, office)
    np.testing.assert_allclose(
        np.stack([dx, dy, turn], axis=1), [s["change"] for s in transitions], atol=1e-9
    )


def test_warped_coverage_matches_the_next_observation_within_interpolation_error(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    maps = np.stack([step["maps"] for step in transitions])
    actions = np.stack([step["action"] for step in transitions])
    real = np.stack([step["next"] for step in transitions]).astype(np.int16)
    warped = ew.warp_maps(maps, actions, office).astype(np.int16)
    for scale in range(office.observation.scales):
        channel = scale * CHANNELS + COVERAGE
        error = np.abs(warped[:, channel] - real[:, channel])
        unmoved = np.abs(maps[:, channel].astype(np.int16) - real[:, channel])
        assert error.mean() < MEAN_ABS[scale], (scale, error.mean())
        assert (error <= WITHIN).mean() > SHARE_WITHIN[scale], (scale, (error <= WITHIN).mean())
        # Far closer than the frame left where it was (4.9 against 41, 1.7 against 18 and
        # 0.31 against 0.96); the coarsest scale's 6.4 m pixels barely change in a step.
        if scale < office.observation.scales - 1:
            assert error.mean() < 0.5 * unmoved.mean(), (scale, error.mean(), unmoved.mean())


def test_the_swept_area_is_what_the_painting_adds_and_about_the_area_the_env_covers(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    maps = np.stack([step["maps"] for step in transitions])
    actions = np.stack([step["action"] for step in transitions])
    area = np.empty(len(transitions))
    painted = ew.warp_maps(maps, actions, office, swept_area=area)
    moved = ew.warp_maps(maps, actions, office, paint=False)
    rise = painted[:, COVERAGE].astype(np.float64) - moved[:, COVERAGE]
    side = ew.pixel_sides(office)[0]
    np.testing.assert_allclose(area, rise.sum(axis=(1, 2)) * side * side / 255.0)
    real = np.array([step["new_area"] for step in transitions])
    # Measured (221 free steps): mean |swept − env| 0.0052 m² against a mean new area of
    # 0.078 m², correlation 0.999; the env paints whole cells, the warp pixels' fractions.
    assert np.abs(area - real).mean() < 0.2 * real.mean(), (np.abs(area - real).mean(), real.mean())
    assert np.corrcoef(area, real)[0, 1] > 0.9
    none = np.full(len(transitions), np.nan)
    ew.warp_maps(maps, actions, office, paint=False, swept_area=none)
    assert (none == 0.0).all()


@pytest.fixture(scope="module")
def every_step(office: EnvConfig) -> dict[str, np.ndarray]:
    """300 steps of random office driving, collisions kept: maps, actions, true pose
    changes, whether the world stopped the robot, and the env's pixel_cells."""
    env = CoverageEnv(office)
    obs, info = env.reset(seed=2)
    rng = np.random.default_rng(2)
    rows: dict[str, list[np.ndarray]] = {"maps": [], "action": [], "change": [], "hit": []}
    for _ in range(STEPS):
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        before = np.array(info["pose"])
        nxt, _, terminated, truncated, info = env.step(action)
        rows["maps"].append(obs["maps"])
        rows["action"].append(action)
        rows["change"].append(pose_in_frame(before, np.array(info["pose"])))
        rows["hit"].append(np.array(info["collided"]))
        obs = nxt
        if terminated or truncated:
            obs, info = env.reset()
    return {k: np.stack(v) for k, v in rows.items()}


def test_the_known_obstacles_stop_the_robot_where_the_world_does(
    office: EnvConfig, every_step: dict[str, np.ndarray]
) -> None:
    maps, actions, true, hit = (every_step[k] for k in ("maps", "action", "change", "hit"))
    change, stopped = ew.contact_pose_change(maps, actions, office)
    free = np.stack(ew.predicted_pose_change(actions, office), axis=1)
    # Measured (seed 2, 300 steps): the world stopped the robot on 26, the known obstacles
    # on 24 of those and on 15 others (a wall the resampled window blurs into the margin;
    # there the predicted stop lies 0.011 m from the true pose on average); on the 26, the
    # predicted pose is 0.042 m from the true one, the collision-blind one 0.56 m.
    assert hit.sum() > 20
    assert (stopped & hit).sum() >= 0.85 * hit.sum()
    assert (stopped & ~hit).sum() <= 0.75 * hit.sum()
    np.testing.assert_allclose(change[~stopped], free[~stopped], atol=1e-9)
    error = np.abs(change - true)[:, :2].sum(axis=1)
    blind = np.abs(free - true)[:, :2].sum(axis=1)
    assert error[hit].mean() < 0.2 * blind[hit].mean(), (error[hit].mean(), blind[hit].mean())
    np.testing.assert_allclose(change[:, 2], true[:, 2], atol=1e-9)  # a wall never stops a turn


def open_field_explorer() -> tuple[CoverageEnv, EnvConfig]:
    """The outdoor robot (exploration: it covers what it sees within 5 m) on an empty
    40 m field, started in its middle, so that nothing hides any cell from the sensor."""
    outdoor = scenario_config("outdoor")
    field = GroundTruthMap(np.zeros((160, 160), dtype=bool), 0.25, uniform_terrain((160, 160)))
    config = dataclasses.replace(outdoor, scenario=IN_MEMORY_MAP, start_pose=(20.0, 20.0, 0.3))
    return CoverageEnv(config, ground_truth=field), config


def test_in_the_exploration_mode_the_warp_paints_the_sensing_disc_at_the_next_pose() -> None:
    env, config = open_field_explorer()
    obs, info = env.reset(seed=0)
    rng = np.random.default_rng(1)
    errors, unpainted_errors, swept, real_area = [], [], [], []
    for _ in range(12):  # at most 12 × 1.5 m from the middle: the disc stays on the field
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        nxt, _, _, _, info = env.step(action)
        real = nxt["maps"][COVERAGE].astype(np.int16)
        cells, area = env.world.pixel_cells, np.empty(1)
        warped = ew.warp_maps(obs["maps"], action, config, cells=cells, swept_area=area)
        moved = ew.warp_maps(obs["maps"], action, config, cells=cells, paint=False)
        errors.append(np.abs(warped[COVERAGE].astype(np.int16) - real).mean())
        unpainted_errors.append(np.abs(moved[COVERAGE].astype(np.int16) - real).mean())
        swept.append(area[0])
        real_area.append(info["new_area"])
        obs = nxt
    # Measured: mean |warp − env| 1.67 units of 255 at the finest scale (0.25 m pixels),
    # 6.64 unpainted, and 6.64 too with the tool's 0.5 m disc painted, as before the
    # sensing disc: the sensor had covered it already.
    assert np.mean(errors) < 0.4 * np.mean(unpainted_errors), (errors, unpainted_errors)
    # The 5 m disc is wider than the finest window (8 m): its area is read from every scale.
    # Measured: correlation 0.98 with the env's new area, mean error 0.89 m² on a mean 2.91
    # (the coarse scales' blur paints a little where the env adds nothing).
    swept_area, new_area = np.array(swept), np.array(real_area)
    assert np.corrcoef(swept_area, new_area)[0, 1] > 0.9
    assert np.abs(swept_area - new_area).mean() < 0.4 * new_area.mean()


def test_warp_to_the_true_pose_equals_the_warp_from_actions_on_free_steps(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    maps = np.stack([step["maps"] for step in transitions[:40]])
    actions = np.stack([step["action"] for step in transitions[:40]])
    changes = np.stack([step["change"] for step in transitions[:40]])
    from_actions = ew.warp_maps(maps, actions, office).astype(np.int16)
    from_poses = ew.warp_maps(maps, actions, office, pose_change=changes).astype(np.int16)
    assert np.abs(from_actions - from_poses).max() <= 1


def test_zero_action_leaves_the_maps_unchanged_apart_from_the_disc_under_the_robot(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    size = office.observation.size
    half = 0.5 * (size - 1)
    rows, cols = np.mgrid[0:size, 0:size]
    for step in transitions[:20]:
        maps = step["maps"]
        warped = ew.warp_maps(maps, np.zeros(2), office)
        np.testing.assert_array_equal(ew.warp_maps(maps, np.zeros(2), office, paint=False), maps)
        for scale, side in enumerate(ew.pixel_sides(office)):
            channels = slice(scale * CHANNELS, (scale + 1) * CHANNELS)
            before, after = maps[channels], warped[channels]
            np.testing.assert_array_equal(after[1:], before[1:])  # obstacles, frontiers
            distance = np.hypot(rows - half, cols - half) * side
            far = distance > office.robot.tool_radius + side * math.sqrt(0.5)
            np.testing.assert_array_equal(after[COVERAGE][far], before[COVERAGE][far])
            assert (after[COVERAGE] >= before[COVERAGE]).all()


def test_resampling_at_the_same_pose_is_the_identity_on_any_image(office: EnvConfig) -> None:
    rng = np.random.default_rng(1)
    maps = rng.integers(0, 256, (3, 12, 32, 32), dtype=np.uint8)
    np.testing.assert_array_equal(ew.warp_maps(maps, np.zeros((3, 2)), office, paint=False), maps)


def test_a_quarter_turn_rotates_every_scale_by_rot90(office: EnvConfig) -> None:
    # ω_max·dt = π/2: a full left turn of one step is exactly a quarter turn.
    robot = RobotConfig(radius=0.6, tool_radius=0.6, max_angular_speed=math.pi)
    config = dataclasses.replace(office, robot=robot)
    assert ew.predicted_pose_change([0.0, 1.0], config) == pytest.approx((0, 0, math.pi / 2))
    rng = np.random.default_rng(2)
    maps = rng.integers(0, 256, (12, 32, 32), dtype=np.uint8)
    turned = ew.warp_maps(maps, [0.0, 1.0], config, paint=False)
    np.testing.assert_array_equal(turned, np.rot90(maps, 1, axes=(1, 2)))
    back = ew.warp_maps(maps, [0.0, -1.0], config, paint=False)
    np.testing.assert_array_equal(back, np.rot90(maps, -1, axes=(1, 2)))
    # The disc painted under a turning robot is the one painted under a still robot.
    painted = ew.warp_maps(maps, [0.0, 1.0], config).astype(np.int16)
    still = np.rot90(ew.warp_maps(maps, [0.0, 0.0], config), 1, axes=(1, 2))
    assert np.abs(painted - still).max() <= 1


def test_a_pure_rotation_matches_the_envs_turned_observation(office: EnvConfig) -> None:
    env = CoverageEnv(office)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(3)
    errors = {COVERAGE: [], OBSTACLE: []}
    for _ in range(30):
        action = np.array([0.0, rng.uniform(-1, 1)], dtype=np.float32)
        nxt, *_ = env.step(action)
        warped = ew.warp_maps(obs["maps"], action, office).astype(np.int16)
        for scale in range(office.observation.scales):
            for ch in errors:
                k = scale * CHANNELS + ch
                errors[ch].append(np.abs(warped[k] - nxt["maps"][k]).mean())
        obs = nxt
    # Measured over the 4 scales and 30 turns: mean |warp − env| 0.65 (coverage) and 1.5
    # (obstacles, to which the turned lidar's new beams add cells).
    assert np.mean(errors[COVERAGE]) < 1.0
    assert np.mean(errors[OBSTACLE]) < 2.5


def test_pixels_entering_the_fine_window_come_from_the_coarser_scale(office: EnvConfig) -> None:
    maps = np.zeros((12, 32, 32), dtype=np.uint8)
    maps[COVERAGE] = 40  # finest scale
    maps[CHANNELS + COVERAGE] = 200  # the next coarser one, around it
    ahead = ew.warp_maps(maps, [1.0, 0.0], office, paint=False)  # 1 m = 10 fine pixels forward
    coverage = ahead[COVERAGE].astype(np.int16)
    assert (coverage[:, :21] == 40).all()
    assert (coverage[:, 22:] == 200).all()
    assert (ahead[OBSTACLE] == 0).all()


def test_the_warp_never_lowers_coverage_at_the_robot_and_keeps_shape_and_dtype(
    office: EnvConfig, transitions: list[dict[str, np.ndarray]]
) -> None:
    rng = np.random.default_rng(4)
    maps = np.concatenate(
        [
            np.stack([step["maps"] for step in transitions[:32]]),
            rng.integers(0, 256, (32, 12, 32, 32), dtype=np.uint8),
        ]
    )
    actions = rng.uniform(-1, 1, (64, 2))
    warped = ew.warp_maps(maps, actions, office)
    assert warped.dtype == np.uint8 and warped.shape == maps.shape
    single = ew.warp_maps(maps[5], actions[5], office)
    assert single.dtype == np.uint8 and single.shape == maps[5].shape
    np.testing.assert_array_equal(single, warped[5])
    moved = ew.warp_maps(maps, actions, office, paint=False)
    sides = ew.pixel_sides(office)
    radius = office.robot.tool_radius
    for scale, side in enumerate(sides):
        k = scale * CHANNELS + COVERAGE
        assert (warped[:, k] >= moved[:, k]).all()
        # The four pixels around the robot at t+1: at least the tool's quarter disc in each.
        share = min(1.0, math.pi * radius * radius / 4 / (side * side)) if radius < side else 1.0
        centre = warped[:, k, 15:17, 15:17]
        assert (centre >= math.floor(0.95 * share * 255)).all(), (scale, centre.min())
    assert (warped[:, COVERAGE, 15:17, 15:17] == 255).all()


@pytest.mark.parametrize(
    "sweep",
    [
        (1.0, 0.0, 0.0, 1.0, 0.0),  # straight ahead
        (-0.6, 0.0, 0.0, -0.6, 0.0),  # reversing
        (0.55, 0.3, 1.0, 1.2, 0.8),  # a left arc
        (0.2, -0.1, -1.0, 0.4, -2.5),  # a tight right arc
        (0.0, 0.0, 0.9, 0.0, 0.0),  # turning on the spot
    ],
)
@pytest.mark.parametrize("side", [0.1, 0.4, 1.6])
def test_the_painted_sweep_is_each_pixels_swept_share(
    sweep: tuple[float, ...], side: float
) -> None:
    """The kernel's closed-form distance and edge supersampling against dense sampling of
    every pixel, from a fine pixel (a sixth of the tool radius) to a coarse one (2.7×)."""
    size, tool = 16, 0.6
    dx, dy, turn, length, curvature = sweep
    sweeps = np.array([[dx, dy, math.cos(turn), math.sin(turn), length, curvature]])
    reaches = np.array([max(abs(length), math.hypot(dx, dy)) + tool])
    out = np.zeros((1, CHANNELS, size, size), dtype=np.uint8)
    ew._paint_sweep(out, 0, side, sweeps, reaches, tool, ew.SUPERSAMPLE)
    painted = out[0, COVERAGE].astype(np.float64) / 255.0
    expected = reference.swept_fractions(size, side, sweep, tool)
    error = np.abs(painted - expected)
    # The kernel measures a pixel the region's edge crosses by 16 or more points, the
    # reference by 576: a tenth of a pixel apart at most, a few per cent of the swept area.
    assert error.max() < 0.12
    assert error.mean() < 0.01
    assert painted.sum() == pytest.approx(expected.sum(), rel=0.05)


def test_the_level_kernel_is_the_upsampled_coarser_scale_around_the_image() -> None:
    rng = np.random.default_rng(0)
    maps = rng.integers(0, 256, (3, 4 * CHANNELS, 32, 32), dtype=np.uint8)
    for scale, margin in ((0, 0), (0, 10), (1, 48), (2, 5), (3, 0)):
        got = ew._level(maps, scale, margin, 32, 4)
        want = reference.padded_level(maps, scale, margin, 32, 4)
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, atol=1e-6)
    with pytest.raises(ValueError, match="no coarser scale"):
        ew._level(maps, 3, 4, 32, 4)


def test_painting_only_near_the_sweep_skips_no_pixel_the_sweep_reaches() -> None:
    """The kernel visits the pixels meeting the sweep's box and not wholly covered; every
    pixel's fraction, measured one by one, must give the same image."""
    rng = np.random.default_rng(7)
    size, tool = 24, 0.5
    half = 0.5 * (size - 1)
    for side in (0.1, 0.4, 1.6):
        count = 40
        turn = rng.uniform(-1.5, 1.5, count)
        length = rng.uniform(-1.5, 1.5, count)
        curvature = np.where(rng.random(count) < 0.2, 0.0, turn / np.where(length, length, 1))
        change = np.stack(
            [rng.uniform(-1, 1, count), rng.uniform(-1, 1, count), rng.uniform(-1, 1, count)], 1
        )
        sweeps = np.column_stack(
            [change[:, :2], np.cos(change[:, 2]), np.sin(change[:, 2]), length, curvature]
        )
        reaches = np.maximum(np.abs(length), np.hypot(change[:, 0], change[:, 1])) + tool
        out = np.zeros((count, CHANNELS, size, size), dtype=np.uint8)
        out[:, COVERAGE] = rng.integers(0, 256, (count, size, size)) * (
            rng.random((count, 1, 1)) < 0.5
        )
        expected = out[:, COVERAGE].copy()
        for b in range(count):
            for i in range(size):
                for j in range(size):
                    fraction = ew._covered_fraction(
                        (j - half) * side, (i - half) * side, side, sweeps[b], reaches[b], tool, 4
                    )
                    expected[b, i, j] = max(expected[b, i, j], math.floor(fraction * 255 + 0.5))
        ew._paint_sweep(out, 0, side, sweeps, reaches, tool, 4)
        np.testing.assert_array_equal(out[:, COVERAGE], expected)
