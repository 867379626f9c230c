"""Training on a curriculum advances its stages, saves the stage and resumes it."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import pytest

from lirl.cli import main
from lirl.learners.config import EncoderConfig, SACConfig
from lirl.runs.checkpoint import latest_checkpoint, load_checkpoint
from lirl.runs.config import RunConfig, config_from_dict
from lirl.runs.config_file import read_curriculum
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import train
from lirl.world.curriculum import CurriculumConfig, Stage
from lirl.world.rooms import RoomSpec

# A goal this low ends every episode within a few steps, so each one is a success.
EASY = RoomSpec(16.0, 18.0)
CURRICULUM = CurriculumConfig(
    (
        Stage("first", goal_coverage=0.02, rooms=EASY),
        Stage("second", goal_coverage=0.03, rooms=EASY),
        Stage("third", goal_coverage=0.04, rooms=EASY),
    ),
    window=2,
    promote_at=1.0,
)


def _config(**overrides: object) -> RunConfig:
    base = RunConfig(
        agent="sac",
        env_id="lirl/Office-v0",
        total_steps=60,
        n_envs=2,
        buffer_capacity=200,
        learning_starts=30,  # no update before step 30: this checks the worlds, not learning
        checkpoint_every=30,
        eval_episodes=0,
        progress=False,
        encoder=EncoderConfig(conv_channels=12, conv_layers=1, lidar_hidden=16, feature_dim=16),
        sac=SACConfig(batch_size=8, hidden=(16,)),
        curriculum=CURRICULUM,
    )
    return replace(base, **overrides)  # type: ignore[arg-type]


def test_stages_advance_and_the_stage_is_saved_and_resumed(tmp_path: Path) -> None:
    run = train(_config(total_steps=30), tmp_path)
    assert run.state.curriculum is not None
    reached = run.state.curriculum.stage
    assert reached >= 1
    with (tmp_path / "episodes.csv").open() as f:
        stages = [int(row["stage"]) for row in csv.DictReader(f)]
    assert stages[0] == 0 and stages == sorted(stages) and stages[-1] <= reached
    saved, _ = load_checkpoint(latest_checkpoint(tmp_path))
    assert saved["run"]["curriculum"]["stage"] == reached
    assert config_from_dict(saved["config"]).curriculum == CURRICULUM
    resumed = build_run(_config(total_steps=60), tmp_path, resume=True)
    assert resumed.state.curriculum is not None
    assert resumed.state.curriculum.stage == reached
    resumed.release()  # the built run holds the directory until it is trained or let go
    train(_config(total_steps=60), tmp_path, resume=True)


def test_cli_default_curriculum_and_a_bad_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "c.toml"
    bad.write_text('[[stages]]\nname = "x"\nrooms = {min_side = 2.0}\n')
    code = main(
        ["train", "--set", "curriculum=" + str(bad), "--steps", "10", "--out", str(tmp_path / "r")]
    )
    assert code == 2
    assert "min_side" in capsys.readouterr().err


def test_map_paths_of_a_curriculum_file_are_relative_to_the_file(tmp_path: Path) -> None:
    folder = tmp_path / "curricula"
    folder.mkdir()
    (folder / "maps.toml").write_text(
        '[[stages]]\nname = "files"\nmaps = ["../maps/a.png", "/abs/b.png"]\n'
        "meters_per_pixel = 0.05\n"
    )
    loaded = read_curriculum(str(folder / "maps.toml"), RunConfig(), Path.cwd())
    assert loaded is not None
    assert loaded.stages[0].maps == (str(tmp_path / "maps" / "a.png"), "/abs/b.png")


CURRICULA = sorted((Path(__file__).parents[2] / "benchmarks" / "curricula").glob("*.toml"))
HELD_OUT = {"train_1_4", "train_2_7", "train_2_8", "train_3_6"}
VALIDATION = {"train_1_3", "train_2_6", "train_3_5"}  # rl_cpp_maps_split.toml's split


def test_the_curriculum_files_are_found() -> None:
    assert {path.name for path in CURRICULA} >= {"rl_cpp_rooms.toml", "rl_cpp_levels.toml"}


@pytest.mark.parametrize("path", CURRICULA, ids=lambda path: path.name)
def test_every_curriculum_file_reads_and_names_no_held_out_map(path: Path) -> None:
    loaded = read_curriculum(str(path), RunConfig(), Path.cwd())
    assert loaded is not None
    maps = [Path(m) for stage in loaded.stages for m in stage.maps]
    names = {m.stem for m in maps}
    assert not names & HELD_OUT
    assert not any(name.startswith("train_4_") for name in names)
    if path.name in ("rl_cpp_maps_split.toml", "rl_cpp_levels.toml"):
        assert not names & VALIDATION
    if maps and maps[0].parent.is_dir():  # the shared maps, where this checkout has them
        assert all(m.is_file() for m in maps)


class _Recorder:
    """Stands in for the run log, the episodes CSV and the vector env: keeps what it is told."""

    def __init__(self) -> None:
        self.stages: list[int] = []

    def call(self, name: str, stage: int) -> None:
        assert name == "set_stage"
        self.stages.append(stage)

    def scalars(self, *_: object) -> None: ...
    def episode(self, *_: object) -> None: ...
    def row(self, *_: object) -> None: ...


def test_the_loop_counts_the_finished_episodes_goal_and_stage_not_terminated() -> None:
    from types import SimpleNamespace

    import numpy as np

    from lirl.runs.training_loop import _Episodes
    from lirl.world.curriculum import NO_MAP, CurriculumProgress

    progress = CurriculumProgress(CURRICULUM)
    state = SimpleNamespace(curriculum=progress, episodes=0, step=0, elapsed=lambda: 0.0)
    run = SimpleNamespace(state=state, config=SimpleNamespace(n_envs=2))
    recorder = _Recorder()
    episodes = _Episodes(run, recorder, recorder, recorder)  # type: ignore[arg-type]

    def finish(goal: list[bool], stage: list[int]) -> None:
        final = {
            "coverage": np.array([0.5, 0.5]),
            "curriculum_goal_reached": np.array(goal),
            "curriculum_stage": np.array(stage),
            "curriculum_map": np.array([NO_MAP] * 2),
        }
        episodes.add(np.zeros(2), np.array([True, True]), {"final_info": final})  # fmt: skip

    finish([False, False], [0, 0])  # ended by collisions (terminated), short of the goal
    assert progress.stage == 0
    finish([True, True], [0, 0])  # the window of 2 at the goal: promoted
    assert progress.stage == 1 and recorder.stages == [0, 1]
    finish([True, True], [0, 0])  # begun on the stage before: not evidence about this one
    assert progress.stage == 1 and not progress.recent
