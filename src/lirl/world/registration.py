"""Gymnasium ids for the built-in scenarios, for map files and for any configured world.

``import lirl`` registers the ids; the world itself (numba kernels, SciPy) is imported
only when an env is made, which is why the imports below sit inside the functions.
"""

from __future__ import annotations

from typing import Any

import gymnasium

ENV_IDS = {
    "lirl/Office-v0": "office",
    "lirl/Warehouse-v0": "warehouse",
    "lirl/Outdoor-v0": "outdoor",
}


def make_scenario_env(scenario: str, render_mode: str | None = None, **overrides: Any) -> Any:
    from lirl.world.env import CoverageEnv
    from lirl.world.scenarios import scenario_config

    return CoverageEnv(scenario_config(scenario, **overrides), render_mode=render_mode)


def make_map_file_env(
    map_path: str, meters_per_pixel: float, render_mode: str | None = None, **overrides: Any
) -> Any:
    from lirl.world.config import EnvConfig
    from lirl.world.env import CoverageEnv

    config = EnvConfig.from_map_file(map_path, meters_per_pixel, **overrides)
    return CoverageEnv(config, render_mode=render_mode)


def make_configured_env(config: dict[str, Any] | Any, render_mode: str | None = None) -> Any:
    """Any world, from an :class:`EnvConfig` or its ``to_dict()`` (what ``lirl train`` saves)."""
    from lirl.world.config import EnvConfig
    from lirl.world.env import CoverageEnv

    if isinstance(config, dict):
        config = EnvConfig.from_dict(config)
    return CoverageEnv(config, render_mode=render_mode)


def register_envs() -> None:
    """Register every id once; importing :mod:`lirl` calls this."""
    for env_id, scenario in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point="lirl.world.registration:make_scenario_env",
                kwargs={"scenario": scenario},
            )
    if "lirl/MapFile-v0" not in gymnasium.registry:
        gymnasium.register(
            id="lirl/MapFile-v0", entry_point="lirl.world.registration:make_map_file_env"
        )
    if "lirl/Coverage-v0" not in gymnasium.registry:
        gymnasium.register(
            id="lirl/Coverage-v0", entry_point="lirl.world.registration:make_configured_env"
        )
