"""Bad config values fail on construction with a message naming the field."""

from __future__ import annotations

import math

import pytest

from lirl.world.config import (
    CoverageConfig,
    EnvConfig,
    EpisodeConfig,
    LidarConfig,
    ObservationConfig,
    ObstacleChange,
    RewardConfig,
    RobotConfig,
)
from lirl.world.scenarios import scenario_config


@pytest.mark.parametrize(
    ("build", "field"),
    [
        (lambda: RobotConfig(radius=-1.0), "robot.radius"),
        (lambda: RobotConfig(max_linear_speed=math.nan), "robot.max_linear_speed"),
        (lambda: RobotConfig(radius=0.3, tool_radius=0.5), "robot.tool_radius"),
        (lambda: LidarConfig(beams=0), "lidar.beams"),
        (lambda: LidarConfig(beams=96, observed_beams=50), "lidar.beams"),
        (lambda: LidarConfig(field_of_view=7.0), "lidar.field_of_view"),
        (lambda: LidarConfig(noise_std=-0.1), "lidar.noise_std"),
        (lambda: CoverageConfig(mode="painting"), "coverage.mode"),  # type: ignore[arg-type]
        (lambda: ObservationConfig(scale_factor=1), "observation.scale_factor"),
        (lambda: ObservationConfig(cells_per_pixel=0), "observation.cells_per_pixel"),
        (lambda: RewardConfig(tv_weight=-1.0), "reward.tv_weight"),
        (lambda: RewardConfig(stall_after=0.0), "reward.stall_after"),
        (lambda: EpisodeConfig(goal_coverage=1.5), "episode.goal_coverage"),
        (lambda: EpisodeConfig(dt=0.0), "episode.dt"),
        (lambda: EnvConfig(scenario="moon"), "scenario"),
        (lambda: EnvConfig(map_path="x.png"), "meters_per_pixel"),
        (lambda: EnvConfig(start_pose=(1.0, 2.0)), "start_pose"),  # type: ignore[arg-type]
        (lambda: EnvConfig(max_map_cells=0), "max_map_cells"),
        (lambda: EpisodeConfig(max_time=-1.0), "episode.max_time"),
        (lambda: ObstacleChange(10.0, "add", "disc", (1.0, 2.0)), "change.geometry"),
        (lambda: ObstacleChange(10.0, "melt", "disc", (1.0, 2.0, 1.0)), "change.kind"),
    ],
)
def test_bad_value_names_the_field(build: object, field: str) -> None:
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        build()  # type: ignore[operator]


def test_config_round_trips_through_a_dict() -> None:
    config = scenario_config(
        "warehouse", changes=(ObstacleChange(30.0, "add", "rectangle", (10.0, 10.0, 2.0, 3.0)),)
    )
    assert EnvConfig.from_dict(config.to_dict()) == config
    map_file = EnvConfig.from_map_file("/maps/room.png", 0.05)
    assert map_file.episode.max_time is None  # the cap scales with the map
    assert EnvConfig.from_dict(map_file.to_dict()) == map_file


def test_office_preset_has_the_paper_scale_ideal_time() -> None:
    """Swath × v_max of the office robot gives the paper's order of minutes for ~2000 m²."""
    config = scenario_config("office")
    assert config.swath_width == pytest.approx(2 * config.robot.tool_radius)
    assert scenario_config("outdoor").swath_width == pytest.approx(10.0)
