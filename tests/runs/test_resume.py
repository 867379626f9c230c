"""A resumed run is the run that was interrupted: same transitions, same logs, no repeats.

The fake coverage env resets to the same observation whatever its seed, so a
run resumed at an episode boundary can be compared with an uninterrupted one
transition for transition; a run resumed mid-episode cannot (its envs restart),
and there the claim is that nothing stored before the checkpoint changes.
"""

from __future__ import annotations

import pickle
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.runs.checkpoint import list_checkpoints, load_checkpoint, save_checkpoint
from lirl.runs.errors import ResumeConflictError, RunDirError
from lirl.runs.policy_controller import load_agent
from lirl.runs.run_build import build_run
from lirl.runs.run_log import EpisodeCsv
from lirl.runs.training_loop import train
from lirl.world.scenarios import scenario_config
from tests.runs.test_training import tiny


def _scalars(tb: Path, tag: str) -> list[tuple[int, float]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(tb))
    events.Reload()
    return [(e.step, e.value) for e in events.Scalars(tag)]


def _rows_without_seconds(run: Path) -> list[list[str]]:
    rows = [line.split(",") for line in (run / "episodes.csv").read_text().splitlines()]
    assert rows[0][-1] == "seconds" and all(float(row[-1]) >= 0 for row in rows[1:])
    return [row[:-1] for row in rows]


def test_a_run_killed_after_a_checkpoint_resumes_to_the_uninterrupted_record(
    tmp_path: Path,
) -> None:
    # 20-step episodes, 2 envs: step 80 is an episode boundary of both envs.
    config = tiny("sac", total_steps=160, checkpoint_every=80, eval_every=1000, log_every=10)
    whole = train(config, tmp_path / "whole")
    # The same run, killed just before its step-160 checkpoint: its logs hold rows
    # and events past step 80, the checkpoint it resumes from.
    shutil.copytree(tmp_path / "whole", tmp_path / "killed")
    shutil.rmtree(list_checkpoints(tmp_path / "killed")[-1])
    resumed = train(config, tmp_path / "killed", resume=True)

    assert whole.buffer is not None and resumed.buffer is not None
    for key, value in whole.buffer.state_arrays().items():
        assert np.array_equal(value, resumed.buffer.state_arrays()[key]), key
    for a, b in zip(
        whole.agent.online.parameters(), resumed.agent.online.parameters(), strict=True
    ):
        assert torch.equal(a, b)
    whole_rows, resumed_rows = (_rows_without_seconds(tmp_path / r) for r in ("whole", "killed"))
    assert resumed_rows == whole_rows  # wall-clock alone differs between the two
    steps = [s for s, _ in _scalars(tmp_path / "killed" / "tb", "train/loss/critic")]
    assert steps and len(steps) == len(set(steps)), "TensorBoard shows a step twice"
    for tag in ("episode/return", "train/loss/critic"):
        assert _scalars(tmp_path / "killed" / "tb", tag) == _scalars(tmp_path / "whole" / "tb", tag)


def test_resume_mid_episode_ends_the_pending_transition_as_a_truncation(tmp_path: Path) -> None:
    config = tiny("sac", total_steps=100, checkpoint_every=100)  # 50 steps per env: mid-episode
    train(config, tmp_path)
    _, saved = load_checkpoint(list_checkpoints(tmp_path)[-1])
    assert saved is not None
    resumed = train(replace(config, total_steps=140), tmp_path, resume=True)
    assert resumed.buffer is not None
    after = resumed.buffer.state_arrays()
    for e, head in enumerate(saved["head"]):
        last = head - 1  # the transition stored last before the checkpoint
        assert saved["valid"][e, last] and not saved["terminated"][e, last]
        for key in ("obs/maps", "obs/lidar", "action", "reward", "terminated", "valid"):
            # Everything stored before the checkpoint, o_{t+1} of the last one included.
            assert np.array_equal(after[key][e, : head + 1], saved[key][e, : head + 1]), key
        assert not after["valid"][e, head], "o_{t+1} must not start a transition"
        assert after["valid"][e, head + 1], "the reset observation starts the next one"


def test_resume_keeps_the_saved_settings_and_refuses_to_change_what_the_run_learns(
    tmp_path: Path,
) -> None:
    config = tiny("sac", total_steps=60)
    train(config, tmp_path)
    with pytest.raises(ResumeConflictError) as error:
        build_run(replace(config, agent="ddpg", n_envs=4), tmp_path, resume=True)
    assert set(error.value.conflicts) == {"agent", "n_envs"}
    crossed = pickle.loads(pickle.dumps(error.value))  # as a Ray trial reports it
    assert (crossed.conflicts, str(crossed)) == (error.value.conflicts, str(error.value))
    run = build_run(replace(config, total_steps=90, torch_threads=2), tmp_path, resume=True)
    assert run.changes == {"total_steps": (60, 90), "torch_threads": (1, 2)}
    assert run.config == replace(config, total_steps=90, torch_threads=2)


def test_a_coverage_config_read_back_from_config_json_differs_in_nothing() -> None:
    """The env's tuples come back from JSON as lists; a resume must not call that a change."""
    import json

    from lirl.runs.config import config_differences, config_from_dict, config_to_dict

    world = scenario_config("office").to_dict()
    config = replace(tiny("sac"), env_id="lirl/Coverage-v0", env_kwargs={"config": world})
    reread = config_from_dict(json.loads(json.dumps(config_to_dict(config))))
    assert reread.env_kwargs == config.env_kwargs  # rebuilt as a world: [] is () again
    assert config_differences(config, reread) == {}


def test_a_world_saved_before_a_setting_existed_resumes_with_its_default() -> None:
    from lirl.runs.config import config_differences, config_from_dict, config_to_dict

    world = scenario_config("office").to_dict()
    config = replace(tiny("sac"), env_id="lirl/Coverage-v0", env_kwargs={"config": world})
    saved = config_to_dict(config)
    del saved["env_kwargs"]["config"]["episode"]["end_on_collision"]
    assert config_differences(config_from_dict(saved), config) == {}


def test_a_new_run_refuses_a_directory_holding_one_and_overwrite_replaces_it(
    tmp_path: Path,
) -> None:
    train(tiny("sac", total_steps=120, checkpoint_every=60), tmp_path)
    with pytest.raises(RunDirError, match="--resume .* --overwrite"):
        train(tiny("ddpg", total_steps=60), tmp_path)
    assert len(list_checkpoints(tmp_path)) == 2  # the refused start touched nothing
    run = train(tiny("ddpg", total_steps=60), tmp_path, overwrite=True)
    assert run.last_checkpoint is not None and run.last_checkpoint.is_dir()
    assert list_checkpoints(tmp_path) == [run.last_checkpoint]  # no old checkpoint mixed in
    assert load_agent(tmp_path)[1].agent == "ddpg"


def _corrupt_newest(run_dir: Path, how: str) -> None:
    """Re-save the newest checkpoint with bad contents and a manifest that matches them."""
    newest = list_checkpoints(run_dir)[-1]
    state, arrays = load_checkpoint(newest)
    assert arrays is not None
    if how == "blocked pickle":
        state["run"]["extra"] = _Unpicklable()
    elif how == "object array":
        arrays["reward"] = arrays["reward"].astype(object)
    elif how == "wrong-shape array":
        arrays["action"] = np.zeros((2, 5, 7), dtype=np.float32)
    elif how == "wrong structure":
        state["agent"] = {"actor": state["agent"]["actor"]}
    save_checkpoint(run_dir, state["run"]["step"], state, arrays, keep=10)


class _Unpicklable:
    """Any class: the weights-only loader refuses to import it."""


@pytest.mark.parametrize(
    ("how", "why"),
    [
        ("blocked pickle", "safe loader"),
        ("object array", "buffer.npz"),
        ("wrong-shape array", "action"),
        ("wrong structure", "missing 'online'"),
    ],
)
def test_a_newest_checkpoint_with_refused_contents_falls_back_to_the_previous(
    tmp_path: Path, how: str, why: str
) -> None:
    config = tiny("sac", total_steps=120, checkpoint_every=60)
    train(config, tmp_path)
    _corrupt_newest(tmp_path, how)
    with pytest.warns(UserWarning, match=rf"skipping refused checkpoint step_0000000120: .*{why}"):
        run = build_run(config, tmp_path, resume=True)
    assert run.state.step == 60
    if how in ("blocked pickle", "wrong structure"):  # eval and render load no replay
        with pytest.warns(UserWarning, match="step_0000000120"):
            load_agent(tmp_path)


def test_episodes_csv_has_its_header_before_the_first_episode(tmp_path: Path) -> None:
    path = tmp_path / "episodes.csv"
    path.touch()  # an empty file left by a run killed at once
    with EpisodeCsv(path):
        assert path.read_text().splitlines() == [",".join(EpisodeCsv.HEADER)]  # flushed


def test_a_resumed_run_keeps_training_seconds_and_pads_an_older_four_column_csv(
    tmp_path: Path,
) -> None:
    config = tiny("sac", total_steps=80, checkpoint_every=40)
    first = train(config, tmp_path).state.elapsed()
    path = tmp_path / "episodes.csv"
    old = [row.split(",")[:4] for row in path.read_text().splitlines()]
    path.write_text("\n".join(",".join(row) for row in old) + "\n")  # as runs before the columns
    resumed = train(replace(config, total_steps=120), tmp_path, resume=True)
    rows = [row.split(",") for row in path.read_text().splitlines()]
    assert rows[0] == list(EpisodeCsv.HEADER)
    early = [row for row in rows[1:] if int(row[0]) <= 80]  # the checkpoint resumed from
    late = [row for row in rows[1:] if int(row[0]) > 80]
    assert early and all(row[4:] == ["", ""] for row in early)
    seconds = [float(row[5]) for row in late]
    assert late and seconds == sorted(seconds)
    half_digit = 0.05  # the CSV rounds seconds to one decimal
    assert seconds[0] >= first - half_digit  # the first call's seconds carried over
    assert resumed.state.elapsed() >= seconds[-1] - half_digit


def test_a_run_directory_is_trained_by_one_process_at_a_time(tmp_path: Path) -> None:
    config = tiny("sac", total_steps=40, checkpoint_every=40)
    train(config, tmp_path)
    before = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    holder = build_run(replace(config, total_steps=80), tmp_path, resume=True)
    with pytest.raises(RunDirError, match=r"being trained by another process \(pid \d+\)"):
        train(replace(config, total_steps=80), tmp_path, resume=True)
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == before
    holder.release()
    assert train(replace(config, total_steps=80), tmp_path, resume=True).state.step == 80
