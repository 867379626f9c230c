"""A run's periodic evaluation on a validation split of maps (``eval_maps``)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import lirl.runs.training_loop as training
from lirl.runs.training_loop import train
from lirl.runs.validation_maps import evaluation_worlds
from lirl.world.config import EnvConfig
from lirl.world.scenarios import scenario_config
from tests.learning_fixtures import tiny_map_run, walled_room


def _maps(folder: Path, sides: tuple[int, ...]) -> Path:
    """Walled square rooms of the given sides (cells) as .npy map files in ``folder``."""
    folder.mkdir()
    for side in sides:
        grid = np.zeros((side, side), dtype=np.uint8)
        grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
        np.save(folder / f"room_{side}.npy", grid)
    return folder


def test_each_validation_map_is_the_runs_world_at_its_own_cap_and_start(tmp_path: Path) -> None:
    world = dataclasses.replace(walled_room(tmp_path), start_pose=(1.0, 1.0, 0.0))
    config = tiny_map_run(world, eval_maps=str(_maps(tmp_path / "split", (40, 60))))
    assert evaluation_worlds(dataclasses.replace(config, eval_maps=None), world) == [world]
    scored = evaluation_worlds(config, world)
    assert [Path(w.map_path or "").name for w in scored] == ["room_40.npy", "room_60.npy"]
    assert all(w.robot == world.robot and w.lidar == world.lidar for w in scored)
    assert all(w.episode.max_time is None and w.start_pose is None for w in scored)
    with pytest.raises(ValueError, match="the run's world must be a map file"):
        evaluation_worlds(config, scenario_config("office"))


def test_a_run_scores_every_validation_map_and_refuses_a_split_it_cannot_read(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    world = walled_room(tmp_path)
    split = _maps(tmp_path / "split", (40, 60))
    scored: list[str] = []
    real = training.run_episode

    def recording(controller: Any, config: EnvConfig, seed: int) -> dict[str, Any]:
        scored.append(Path(config.map_path or "").name)
        return real(controller, config, seed, max_steps=5)

    monkeypatch.setattr(training, "run_episode", recording)
    config = tiny_map_run(world, eval_every=20, eval_episodes=1, eval_maps=str(split))
    train(config, tmp_path / "run")
    assert scored == ["room_40.npy", "room_60.npy"]
    assert (tmp_path / "run" / "checkpoints" / "best").is_dir()
    (split / "room_60.npy").write_bytes(b"not a map")
    with pytest.raises(ValueError, match="room_60.npy"):
        train(config, tmp_path / "other")
    assert not (tmp_path / "other").exists()  # refused before anything was written
    with pytest.raises(ValueError, match="no map files"):
        train(dataclasses.replace(config, eval_maps=str(tmp_path / "none")), tmp_path / "third")
