"""The curriculum: rooms are passable walled boxes; stages advance by the rule, resume exactly."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from scipy import ndimage

from lirl.world.config import EnvConfig
from lirl.world.curriculum import (
    NO_MAP,
    CurriculumConfig,
    CurriculumEnv,
    CurriculumProgress,
    Stage,
    default_curriculum,
)
from lirl.world.env import CoverageEnv
from lirl.world.rooms import RoomSpec, generate_room
from lirl.world.scenarios import scenario_config

OFFICE = scenario_config("office")


@pytest.mark.parametrize("seed", range(8))
def test_a_room_is_walled_sized_by_the_robot_and_its_free_space_is_one_region(seed: int) -> None:
    spec = RoomSpec(16.0, 40.0, max_obstacles=6, partition_probability=0.5)
    room = generate_room(np.random.default_rng(seed), 0.1, 0.6, spec)
    grid = room.obstacles
    assert grid[0, :].all() and grid[-1, :].all() and grid[:, 0].all() and grid[:, -1].all()
    rows, cols = grid.shape
    assert rows * 0.1 >= 16 * 0.6 and cols * 0.1 <= 40 * 0.6 + 2 * 0.3 + 0.2
    # The door and the obstacle clearances keep every free cell wide enough for the robot
    # connected: eroding by the robot radius leaves a single region.
    drivable = ndimage.distance_transform_edt(~grid) * 0.1 > 0.6 + 0.15
    _, regions = ndimage.label(drivable)
    assert regions == 1


def test_room_spec_and_stage_errors_name_the_problem() -> None:
    with pytest.raises(ValueError, match="min_side"):
        RoomSpec(4.0, 10.0)
    with pytest.raises(ValueError, match="exactly one of rooms, scenario or maps"):
        Stage("both", rooms=RoomSpec(), scenario="office")
    with pytest.raises(ValueError, match="scenario must be one of"):
        Stage("typo", scenario="offfice")
    with pytest.raises(ValueError, match="unknown keys"):
        CurriculumConfig.from_dict({"stages": [], "windw": 3})
    with pytest.raises(ValueError, match="curriculum.promote must be one of"):
        CurriculumConfig((Stage("a", rooms=RoomSpec()),), promote="every-map")


def test_config_round_trips_through_a_dict(tmp_path: Path) -> None:
    _room_file(tmp_path / "train_1.npy")
    config = default_curriculum(OFFICE)
    assert CurriculumConfig.from_dict(config.to_dict()) == config
    goals = [stage.goal_coverage for stage in config.stages]
    assert goals[-4:] == [0.9, 0.95, 0.97, 0.99]


def _progress(
    window: int = 4, promote_at: float = 0.75, promote: str = "rate"
) -> CurriculumProgress:
    stages = (
        Stage("a", rooms=RoomSpec()),
        Stage("b", maps=("m0.png", "m1.png", "m2.png"), meters_per_pixel=0.05),
        Stage("c", scenario="office"),
    )
    config = CurriculumConfig(stages, window=window, promote_at=promote_at, promote=promote)
    return CurriculumProgress(config)


def _record(progress: CurriculumProgress, outcome: bool, map_index: int = NO_MAP) -> bool:
    return progress.record(outcome, progress.stage, map_index)


def test_promotion_needs_a_full_window_at_the_rate_and_stops_at_the_last_stage() -> None:
    progress = _progress()
    assert [_record(progress, True) for _ in range(3)] == [False, False, False]
    assert _record(progress, False)  # 3 of 4 = 0.75
    assert progress.stage == 1 and not progress.recent
    for outcome in (True, False, True, False, True, False):
        assert not _record(progress, outcome)  # never 3 of the last 4
    assert [_record(progress, True) for _ in range(2)] == [False, True]  # T F T T
    assert progress.stage == 2
    assert not any(_record(progress, True) for _ in range(10))
    assert progress.stage == 2


def test_episodes_begun_on_an_earlier_stage_do_not_count_toward_the_current_one() -> None:
    progress = _progress()
    for _ in range(4):
        _record(progress, True)
    assert progress.stage == 1
    # Other envs finish the episodes they began on stage 0, all at the goal.
    assert not any(progress.record(True, 0, NO_MAP) for _ in range(10))
    assert progress.stage == 1 and not progress.recent


def test_every_map_promotes_once_each_map_of_the_stage_reached_its_goal() -> None:
    progress = _progress(promote="every_map")
    for _ in range(4):
        _record(progress, True)  # a stage of random rooms keeps the rate rule
    assert progress.stage == 1
    for index in (0, 0, 2, 2, 0):
        assert not _record(progress, True, index)  # every one a success, map 1 never
    assert not _record(progress, False, 1)
    assert _record(progress, True, 1)
    assert progress.stage == 2 and not progress.completed


def test_progress_resumes_exactly() -> None:
    outcomes = [(True, NO_MAP)] * 4 + [(True, 0), (False, 1), (True, 2), (True, 1), (True, 0)]
    whole = _progress(promote="every_map")
    stages_whole = [(_record(whole, *o), whole.stage) for o in outcomes]
    first = _progress(promote="every_map")
    stages_split = [(_record(first, *o), first.stage) for o in outcomes[:6]]
    second = _progress(promote="every_map")
    second.load_state_dict(first.state_dict())
    stages_split += [(_record(second, *o), second.stage) for o in outcomes[6:]]
    assert stages_split == stages_whole
    assert stages_whole[-2] == (True, 2)
    second.load_state_dict({"stage": 1, "recent": [True]})  # saved before `promote`
    assert second.stage == 1 and not second.completed
    with pytest.raises(ValueError, match="stage 7"):
        second.load_state_dict({"stage": 7, "recent": []})


def _room_file(path: Path) -> None:
    grid = np.zeros((40, 60), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    grid[15:25, 25:35] = 1
    np.save(path, grid)


def test_env_draws_each_episode_from_the_current_stage(tmp_path: Path) -> None:
    _room_file(tmp_path / "room.npy")
    base = EnvConfig.from_map_file(tmp_path / "room.npy", 0.05)
    stages = (
        Stage("rooms", goal_coverage=0.8, rooms=RoomSpec(16.0, 24.0)),
        Stage(
            "files", goal_coverage=0.85, maps=(str(tmp_path / "room.npy"),), meters_per_pixel=0.05
        ),
    )
    env = CurriculumEnv(base, CurriculumConfig(stages))
    assert env.observation_space == CoverageEnv(base).observation_space
    obs, info = env.reset(seed=0)
    assert info["curriculum_stage"] == 0 and info["curriculum_map"] == NO_MAP
    assert env.env.config.scenario == "in-memory"
    assert env.env.config.episode.goal_coverage == 0.8
    assert env.observation_space.contains(obs)
    env.set_stage(1)
    info = env.step(np.zeros(2, dtype=np.float32))[4]
    assert info["curriculum_stage"] == 0  # the running episode keeps its world and its label
    assert env.env.config.scenario == "in-memory"
    info = env.reset(seed=1)[1]
    assert info["curriculum_stage"] == 1 and info["curriculum_map"] == 0
    assert env.env.config.map_path == str(tmp_path / "room.npy")
    assert env.env.config.episode.goal_coverage == 0.85
    with pytest.raises(ValueError, match="curriculum stage must be in"):
        env.set_stage(2)


def test_curriculum_env_follows_the_gymnasium_contract() -> None:
    stages = (Stage("rooms", rooms=RoomSpec(16.0, 24.0)),)
    check_env(CurriculumEnv(OFFICE, CurriculumConfig(stages)), skip_render_check=True)


def test_a_scenario_stage_keeps_the_base_grid_and_sensor() -> None:
    base = scenario_config("warehouse", cell_size=0.125)
    env = CurriculumEnv(base, CurriculumConfig((Stage("variants", scenario="warehouse"),)))
    env.reset(seed=0)
    drawn = env.env.config
    assert drawn.cell_size == 0.125 and drawn.lidar == base.lidar and drawn.map_seed is None


def _drive_ahead(env: CurriculumEnv, seed: int) -> tuple[bool, dict[str, Any]]:
    """Full speed ahead until the episode ends; whether it terminated, and its last info."""
    env.reset(seed=seed)
    for _ in range(2000):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if terminated or truncated:
            return terminated, info
    raise AssertionError("the episode did not end")


def test_a_collision_that_ends_the_episode_has_not_reached_the_goal(tmp_path: Path) -> None:
    _room_file(tmp_path / "room.npy")
    base = EnvConfig.from_map_file(tmp_path / "room.npy", 0.05)
    ending = dataclasses.replace(
        base, episode=dataclasses.replace(base.episode, end_on_collision=True)
    )
    files = {"maps": (str(tmp_path / "room.npy"),), "meters_per_pixel": 0.05}
    far = CurriculumEnv(ending, CurriculumConfig((Stage("far", goal_coverage=0.99, **files),)))
    terminated, info = _drive_ahead(far, seed=0)
    assert terminated and info["collided"] and not info["curriculum_goal_reached"]
    near = CurriculumEnv(base, CurriculumConfig((Stage("near", goal_coverage=0.02, **files),)))
    terminated, info = _drive_ahead(near, seed=0)
    assert terminated and info["curriculum_goal_reached"]


def test_in_turn_draws_every_map_of_a_stage_once_in_as_many_episodes(tmp_path: Path) -> None:
    maps = []
    for i in range(3):
        _room_file(tmp_path / f"room{i}.npy")
        maps.append(str(tmp_path / f"room{i}.npy"))
    base = EnvConfig.from_map_file(tmp_path / "room0.npy", 0.05)
    stage = Stage("files", maps=tuple(maps), meters_per_pixel=0.05)
    env = CurriculumEnv(base, CurriculumConfig((stage,), draw="in_turn"))
    drawn = [env.reset(seed=None if i else 0)[1]["curriculum_map"] for i in range(7)]
    assert sorted(drawn[:3]) == [0, 1, 2] and drawn[3:6] == drawn[:3] and drawn[6] == drawn[0]
    assert drawn[1] == (drawn[0] + 1) % 3
    with pytest.raises(ValueError, match="curriculum.draw must be one of"):
        CurriculumConfig((stage,), draw="in-turn")
