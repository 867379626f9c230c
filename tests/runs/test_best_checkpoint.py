"""checkpoints/best holds the policy of the best periodic evaluation, survives a resume,
and loads wherever a checkpoint does."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

import lirl.runs.training_loop as training
from lirl.runs.checkpoint import list_checkpoints, load_checkpoint
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.training_loop import train
from tests.learning_fixtures import tiny_map_run, walled_room


def _scripted(monkeypatch: pytest.MonkeyPatch, scores: list[float]) -> list[int]:
    """Evaluations that score ``scores`` in turn; returns the steps they ran at."""
    steps: list[int] = []

    def evaluate(run: training.Run, log: object) -> dict[str, float]:
        steps.append(run.state.step)
        return {"coverage": scores[len(steps) - 1]}

    monkeypatch.setattr(training, "_evaluate", evaluate)
    return steps


def _best_step(run_dir: Path) -> int:
    return int(
        load_checkpoint(run_dir / "checkpoints" / "best", with_buffer=False)[0]["run"]["step"]
    )


def test_the_best_evaluation_is_kept_not_the_newest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    world = walled_room(tmp_path)
    steps = _scripted(monkeypatch, [0.2, 0.5, 0.3, 0.4])
    config = tiny_map_run(
        world, total_steps=40, eval_every=10, checkpoint_every=10, eval_episodes=1
    )
    train(config, tmp_path / "run")
    assert steps == [10, 20, 30, 40]
    assert _best_step(tmp_path / "run") == 20
    assert all(p.name.startswith("step_") for p in list_checkpoints(tmp_path / "run"))
    load_policy_controller(tmp_path / "run" / "checkpoints" / "best")  # acts like any checkpoint


def test_a_resume_from_before_the_best_does_not_lower_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    world = walled_room(tmp_path)
    run_dir = tmp_path / "run"
    config = tiny_map_run(
        world, total_steps=20, eval_every=10, checkpoint_every=10, eval_episodes=1
    )
    _scripted(monkeypatch, [0.2, 0.9])
    train(config, run_dir)
    # The run is killed after its best at step 20 was written but before checkpoint 20.
    shutil.rmtree(run_dir / "checkpoints" / "step_0000000020")
    _scripted(monkeypatch, [0.5, 0.6])
    train(
        tiny_map_run(world, total_steps=30, eval_every=10, checkpoint_every=10, eval_episodes=1),
        run_dir,
        resume=True,
    )
    assert _best_step(run_dir) == 20  # 0.9 still stands against the resumed run's 0.5 and 0.6


def test_eval_records_the_checkpoint_it_loaded_not_the_run_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import json

    from lirl.cli import main

    world = walled_room(tmp_path)
    _scripted(monkeypatch, [0.5, 0.2])
    config = tiny_map_run(
        world, total_steps=20, eval_every=10, checkpoint_every=10, eval_episodes=1
    )
    train(config, tmp_path / "run")
    args = ["eval", "--map", str(world.map_path), "--meters-per-pixel", "0.075", "--episodes"]
    args += ["1", "--max-steps", "3", "--quiet", "--json", str(tmp_path / "eval.json")]
    checkpoints = tmp_path / "run" / "checkpoints"
    for agent, loaded, step in (
        (tmp_path / "run", checkpoints / "step_0000000020", 20),
        (checkpoints / "best", checkpoints / "best", 10),
    ):
        assert main(["eval", "--agent", str(agent), *args[1:]]) == 0
        saved = json.loads((tmp_path / "eval.json").read_text())["config"]
        assert saved["agent"] == str(agent)
        assert (saved["checkpoint"], saved["checkpoint_step"]) == (str(loaded), step)
