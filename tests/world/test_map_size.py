"""A scenario family draws smaller maps of its own kind (map_size), and refuses too small a one."""

from __future__ import annotations

import pytest

from lirl.world.config import EpisodeConfig
from lirl.world.env import CoverageEnv, fixed_map
from lirl.world.scenarios import SCENARIOS, scenario_config
from lirl.world.state import map_facts


@pytest.mark.parametrize(
    ("name", "size"), [("office", 14.0), ("warehouse", 20.0), ("outdoor", 60.0)]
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


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_at_its_minimum_a_generator_still_draws_one_connected_floor(name: str) -> None:
    """Not a pocket: the robot's region holds most of the free floor (the outdoor generator
    at 45 m walled three quarters of it off behind its compound and trees)."""
    size = SCENARIOS[name].min_size
    for seed in range(4):
        config = scenario_config(name, map_seed=seed, map_size=size)
        truth_map = fixed_map(config)
        assert truth_map is not None
        free = float((truth_map.obstacles == 0).sum()) * config.cell_size**2
        share = map_facts(truth_map, config).largest_reachable_area / free
        assert share > 0.6, (name, seed, share)
