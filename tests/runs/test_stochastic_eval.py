"""`lirl eval --stochastic`: a learned agent samples as in training, repeatably per seed."""

from __future__ import annotations

from pathlib import Path

import pytest

from lirl.cli import main
from lirl.evaluation.harness import run_episode
from lirl.runs.agent_lookup import make_controller
from lirl.runs.training_loop import train
from tests.learning_fixtures import tiny_map_run, walled_room


def test_a_stochastic_episode_repeats_per_seed_and_differs_from_the_mean_policy(
    tmp_path: Path,
) -> None:
    world = walled_room(tmp_path)
    run = tmp_path / "run"
    train(tiny_map_run(world, total_steps=10), run)

    def path_length(seed: int, stochastic: bool) -> float:
        episode = run_episode(
            make_controller(str(run), seed, stochastic), world, seed, max_steps=40
        )
        return float(episode["path_length_m"])

    sampled = path_length(0, stochastic=True)
    assert path_length(0, stochastic=True) == sampled
    assert path_length(0, stochastic=False) != sampled


def test_stochastic_is_refused_for_a_planner(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = walled_room(tmp_path)
    args = ["eval", "--agent", "spiral-stc", "--map", str(world.map_path)]
    assert main([*args, "--meters-per-pixel", "0.075", "--stochastic", "--quiet"]) == 2
    assert "--stochastic is for learned agents, not planner 'spiral-stc'" in capsys.readouterr().err
