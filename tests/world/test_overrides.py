"""--preset, --config, --coverage and --set reach the world; a bad key or value names itself."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lirl  # noqa: F401  (registers the ids)
from lirl.cli import build_parser, main
from lirl.commands.run_options import new_config
from lirl.world.config import TIME_CAP_FACTOR, TIME_CAP_FLOOR, EnvConfig
from lirl.world.overrides import PRESETS, build_env_config, parse_setting, read_config_file
from lirl.world.scenarios import scenario_config

from .conftest import walled_room


def world_of(argv: list[str]) -> EnvConfig:
    """The world ``lirl train ARGV`` would train in, read back from ``env.unwrapped``."""
    from lirl.runs.factory import make_env

    env = make_env(new_config(build_parser().parse_args(["train", *argv])))
    try:
        env.reset(seed=0)
        config = env.unwrapped.config  # type: ignore[attr-defined]
        assert env.unwrapped.world.config == config  # type: ignore[attr-defined]
        return config  # type: ignore[no-any-return]
    finally:
        env.close()


def test_set_config_coverage_and_preset_reach_the_world(room_file: Path, tmp_path: Path) -> None:
    (tmp_path / "run.toml").write_text(
        f'[world]\nmap_path = "{room_file}"\nmeters_per_pixel = 0.1\npreset = "rl-cpp"\n'
        "[world.robot]\nradius = 0.25\ntool_radius = 0.2\n"
        "[world.episode]\nmax_stall_time = 99.0\n"
    )
    config = world_of(
        [
            "--config", str(tmp_path / "run.toml"), "--set", "world.coverage.mode=exploration",
            "--set", "world.lidar.max_range=5.5", "--set", "world.robot.max_angular_speed=0.75",
            "--set", "world.episode.goal_coverage=0.9",
        ]
    )  # fmt: skip
    assert config.robot.radius == 0.25 and config.robot.tool_radius == 0.2  # file over preset
    assert config.robot.max_linear_speed == 0.26  # preset
    assert config.robot.max_angular_speed == 0.75  # --set over preset
    assert config.lidar.max_range == 5.5 and config.lidar.beams == 24
    assert config.coverage.mode == "exploration" and config.coverage.sensing_range == 3.5
    assert config.episode.max_stall_time == 99.0 and config.episode.goal_coverage == 0.9
    assert config.episode.max_time == 25_000.0  # the preset's 50,000 steps of 0.5 s


def test_the_rl_cpp_preset_is_the_robot_of_jonnarth_et_al(room_file: Path) -> None:
    config = world_of(["--map", str(room_file), "--meters-per-pixel", "0.1", "--preset", "rl-cpp"])
    robot, lidar, episode = config.robot, config.lidar, config.episode
    assert (robot.radius, robot.max_linear_speed, robot.max_angular_speed) == (0.15, 0.26, 1.0)
    assert (lidar.beams, lidar.max_range) == (24, 3.5)
    assert math.degrees(lidar.field_of_view) == pytest.approx(345.0)
    assert config.coverage.sensing_range == lidar.max_range
    assert episode.dt == 0.5 and episode.max_time / episode.dt == 50_000
    assert episode.max_stall_time / episode.dt == 5_000
    assert "Jonnarth" in PRESETS["rl-cpp"].source


def test_the_large_preset_magnifies_the_rl_cpp_sensor_and_keeps_the_robot(
    room_file: Path,
) -> None:
    rooms = build_env_config(map_path=room_file, meters_per_pixel=0.0375, preset="rl-cpp")
    for scenario in ("office", "warehouse", "outdoor"):
        large = build_env_config(scenario=scenario, preset="rl-cpp-large")
        default = scenario_config(scenario)
        assert (large.robot, large.episode) == (default.robot, default.episode)
        assert large.coverage == default.coverage
        assert large.cell_size / rooms.cell_size == pytest.approx(10 / 3)
        assert large.lidar.max_range / rooms.lidar.max_range == pytest.approx(10 / 3, rel=1e-3)
        # A policy trained with --preset rl-cpp takes these observations.
        spaces = [gym.make("lirl/Coverage-v0", config=c).observation_space for c in (rooms, large)]
        assert spaces[0] == spaces[1]


def test_train_stores_the_absolute_map_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    np.save(tmp_path / "room.npy", walled_room())
    monkeypatch.chdir(tmp_path)
    run = new_config(
        build_parser().parse_args(["train", "--map", "room.npy", "--meters-per-pixel", "0.1"])
    )
    assert run.env_kwargs["config"]["map_path"] == str(tmp_path / "room.npy")
    assert run.env_kwargs["config"]["episode"]["max_time"] is not None  # resolved, not "auto"


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--set", "robot.radios=0.3"], "key 'robot.radios'; did you mean 'robot.radius'"),
        (["--set", "lidar.beams=many"], "lidar.beams must be an integer, got 'many'"),
        (["--set", "lidar.beams=2.5"], "lidar.beams must be an integer"),
        (["--set", "robot.radius=-1"], "robot.radius must be a positive"),
        (["--set", "coverage.mode=painting"], "coverage.mode must be one of"),
        (["--set", "scenario=moon"], "unknown config key 'scenario'"),
        (["--set", "robot.radius"], "--set expects key=value"),
        (["--preset", "rl-cpp", "--set", "lidar.beams=25"], "lidar.beams (25) must be a multiple"),
    ],
)  # fmt: skip
def test_a_bad_key_or_value_names_itself(
    room_file: Path, capsys: pytest.CaptureFixture[str], argv: list[str], names: str
) -> None:
    base = ["eval", "--agent", "random", "--map", str(room_file), "--meters-per-pixel", "0.1"]
    assert main([*base, "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert names in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("text", "names"),
    [
        ("[robot]\nradius = 'big'\n", "robot.radius must be a number, got 'big'"),
        ("[robot]\nradius = true\n", "robot.radius must be a number"),
        ("[robt]\nradius = 0.2\n", "unknown config section 'robt'; did you mean 'robot'"),
        ("[robot]\nradios = 0.2\n", "unknown config key 'robot.radios'"),
        ("robot = 3\n", "robot must be a table"),
        ("[lidar\nbeams = 3\n", "is not valid TOML"),
        ("[[changes]]\ntime = 1\nkind = 'add'\nradius = 2\n", "'radius' in changes"),
    ],
)  # fmt: skip
def test_a_bad_config_file_names_the_file_and_the_key(
    tmp_path: Path, text: str, names: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ValueError, match="bad.toml") as error:
        read_config_file(path)
    assert names in str(error.value)


def test_a_config_file_lists_obstacle_changes(tmp_path: Path) -> None:
    path = tmp_path / "changes.toml"
    path.write_text("[[changes]]\ntime = 30\nkind = 'add'\nshape = 'disc'\ngeometry = [5, 5, 1]\n")
    config = build_env_config(scenario="office", config_file=path)
    assert len(config.changes) == 1 and config.changes[0].geometry == (5.0, 5.0, 1.0)


def test_yaml_is_refused_with_the_reason(tmp_path: Path) -> None:
    (tmp_path / "world.yaml").write_text("robot:\n  radius: 0.2\n")
    with pytest.raises(ValueError, match="only TOML"):
        read_config_file(tmp_path / "world.yaml")


def test_optional_fields_take_none_and_tuples_take_commas() -> None:
    assert parse_setting("episode.max_time=none") == ("episode.max_time", None)
    assert parse_setting("start_pose=1, 2.5, 0") == ("start_pose", (1.0, 2.5, 0.0))
    assert parse_setting("start_pose=[1, 2.5, 0]") == ("start_pose", (1.0, 2.5, 0.0))
    assert parse_setting("max_map_cells=40000000") == ("max_map_cells", 40_000_000)


def test_a_map_without_its_resolution_is_refused(room_file: Path) -> None:
    with pytest.raises(ValueError, match="--map needs --meters-per-pixel"):
        build_env_config(map_path=room_file)
    assert main(["train", "--map", str(room_file), "--steps", "1"]) == 2


def test_the_map_file_time_cap_scales_with_the_map(tmp_path: Path) -> None:
    """A 40 m room needs hours at the small robot's ideal rate: 60 min would cut it off."""
    np.save(tmp_path / "hall.npy", walled_room(400, 400))
    env = gym.make("lirl/Coverage-v0", config=EnvConfig.from_map_file(tmp_path / "hall.npy", 0.1))
    env.reset(seed=0)
    world, config = env.unwrapped.world, env.unwrapped.config  # type: ignore[attr-defined]
    ideal = world.reachable_area / (config.swath_width * config.robot.max_linear_speed)
    assert config.episode.max_time == pytest.approx(TIME_CAP_FACTOR * ideal)
    assert config.episode.max_time > 10 * TIME_CAP_FLOOR
    env.close()


def test_eval_json_records_the_effective_world(room_file: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    argv = [
        "eval", "--agent", "random", "--map", str(room_file), "--meters-per-pixel", "0.1",
        "--set", "robot.radius=0.3", "--set", "robot.tool_radius=0.3", "--episodes", "1",
        "--max-steps", "3", "--quiet", "--json", str(out),
    ]  # fmt: skip
    assert main(argv) == 0
    env = json.loads(out.read_text())["config"]["env"]
    assert env["robot"]["radius"] == 0.3 and env["map_path"] == str(room_file.resolve())
    assert env["episode"]["max_time"] == TIME_CAP_FLOOR  # the small room's resolved cap
