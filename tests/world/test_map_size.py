"""A scenario family draws smaller maps of its own kind (map_size), and refuses too small a one."""

from __future__ import annotations

import pytest

from lirl.world.config import EpisodeConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import SCENARIOS, scenario_config


@pytest.mark.parametrize(
    ("name", "size"), [("office", 14.0), ("warehouse", 20.0), ("outdoor", 45.0)]
)
def test_a_smaller_map_has_the_asked_side_and_a_cap_scaled_to_it(name: str, size: float) -> None:
    small = scenario_config(name, map_seed=1, map_size=size, episode=EpisodeConfig(max_time=None))
    env = CoverageEnv(small)
    env.reset(seed=0)
    cell = small.cell_size
    assert env.world.truth.shape == (round(size / cell), round(size / cell))
    full = CoverageEnv(scenario_config(name, episode=EpisodeConfig(max_time=None)))
    full.reset(seed=0)
    assert env.world.reachable_area < full.world.reachable_area
    assert env.config.episode.max_time < full.config.episode.max_time  # type: ignore[operator]


def test_a_map_below_the_generators_minimum_is_refused_by_name() -> None:
    minimum = SCENARIOS["outdoor"].min_size
    with pytest.raises(
        ValueError, match=f"too small for the outdoor generator: give at least {minimum}"
    ):
        CoverageEnv(scenario_config("outdoor", map_seed=1, map_size=minimum - 5))
    with pytest.raises(ValueError, match="map_size must be a positive"):
        scenario_config("office", map_size=-3.0)
