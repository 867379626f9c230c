"""The worlds a run's periodic evaluation scores: its own, or a validation split of maps.

``checkpoints/best`` is the policy that scored best in the periodic evaluations. By
default they score the run's own world; a run that trains on a corpus of maps (a rooms
curriculum) chooses better on maps of the same kind it does not train on, and must never
choose on the held-out maps it is reported on (issue 20 §2). ``eval_maps`` names that
split: a folder or glob of map files, each scored with the run's world (robot, sensor,
resolution, coverage) at its own time cap, as ``lirl eval --maps`` scores a corpus.
"""

from __future__ import annotations

import dataclasses

from lirl.evaluation.corpus import map_files
from lirl.runs.config import RunConfig
from lirl.runs.factory import make_env
from lirl.world.config import EnvConfig
from lirl.world.env import CoverageEnv, fixed_map


def evaluation_worlds(config: RunConfig, world: EnvConfig) -> list[EnvConfig]:
    """The worlds the periodic evaluation of a run on ``world`` scores, in order."""
    if config.eval_maps is None:
        return [world]
    if world.map_path is None or world.meters_per_pixel is None:
        raise ValueError(
            "eval_maps scores map files in the run's world at its resolution: the run's "
            "world must be a map file (world.map with world.meters_per_pixel)"
        )
    episode = dataclasses.replace(world.episode, max_time=None)  # each map's own cap
    return [  # and its own random start: a start pose of the training map means nothing there
        dataclasses.replace(world, map_path=str(path), episode=episode, start_pose=None)
        for path in map_files(config.eval_maps)
    ]


def check_evaluation_worlds(config: RunConfig) -> None:
    """Refuse, before a run starts, ``eval_maps`` that name no map, a map that does not
    load, or a world that cannot score them: not hours later, at the first evaluation."""
    if config.eval_maps is None:
        return
    env = make_env(config)
    try:
        world = env.unwrapped
        if not isinstance(world, CoverageEnv):
            raise ValueError(f"eval_maps scores coverage worlds; this run is on {config.env_id}")
        for scored in evaluation_worlds(config, world.config):
            fixed_map(scored)  # loads (and caches) the map file, or says what is wrong with it
    finally:
        env.close()
