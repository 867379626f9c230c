"""Nothing lost, nothing misleading (issue 18): what a failure, a kill or a bad command
leaves in a run directory.

- ``--overwrite`` keeps the old run whole until the new run's first checkpoint;
- a corrupt newest checkpoint is set aside on resume and never costs the good one;
- a start that wrote no checkpoint does not block the corrected command;
- a resume to a target the run has reached is refused before anything is written;
- ``learning_starts`` beyond ``total_steps`` is refused.
"""

from __future__ import annotations

import hashlib
import warnings
from dataclasses import replace
from pathlib import Path

import pytest
import torch

from lirl.runs import training_loop
from lirl.runs.checkpoint import (
    checkpoint_dir,
    list_checkpoints,
    load_checkpoint,
    remove_stale_partials,
    save_checkpoint,
    set_aside_corrupt,
)
from lirl.runs.config import DaggerConfig, check_trains
from lirl.runs.errors import RunDirError
from lirl.runs.run_build import build_run
from lirl.runs.run_dir import asides, saved_config
from lirl.runs.run_state import payload
from lirl.runs.training_loop import train
from tests.runs.test_training import tiny

# 2 envs, 20-step episodes: checkpoints at 40 and 80.
CONFIG = tiny("sac", total_steps=80, checkpoint_every=40, eval_every=1000, log_every=20)


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    torch.set_num_threads(1)


def snapshot(run_dir: Path) -> dict[str, str]:
    """Every file under ``run_dir`` but the lock → SHA-256 of its bytes."""
    return {
        str(p.relative_to(run_dir)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(run_dir.rglob("*"))
        if p.is_file() and p.name != ".lock"
    }


def _failing_envs(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first env reset of the next run fails (after its config, CSV and TensorBoard)."""

    def fail(config: object) -> None:
        raise RuntimeError("the simulator would not start")

    monkeypatch.setattr(training_loop, "make_vector_env", fail)


# 1. --overwrite


def test_an_overwrite_that_fails_before_its_first_checkpoint_leaves_the_old_run_whole(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    train(CONFIG, tmp_path)
    before = snapshot(tmp_path)
    _failing_envs(monkeypatch)
    with pytest.raises(RuntimeError, match="would not start"):
        train(tiny("ddpg", total_steps=40), tmp_path, overwrite=True)
    assert snapshot(tmp_path) == before
    assert asides(tmp_path) == []
    monkeypatch.undo()
    resumed = train(replace(CONFIG, total_steps=120), tmp_path, resume=True)
    assert resumed.config.agent == "sac" and resumed.state.step == 120


def _killed_after_build(config: object, run_dir: Path, overwrite: bool) -> None:
    """What a SIGKILL right after the build leaves: the lock dropped, nothing restored."""
    run = build_run(config, run_dir, overwrite=overwrite)  # type: ignore[arg-type]
    assert run.lock is not None
    run.lock.close()


def test_a_killed_overwrite_is_undone_by_the_next_command(tmp_path: Path) -> None:
    train(CONFIG, tmp_path)
    before = snapshot(tmp_path)
    _killed_after_build(tiny("ddpg", total_steps=40), tmp_path, overwrite=True)
    assert len(asides(tmp_path)) == 1  # the old run, whole, in .replaced-<stamp>
    assert not list_checkpoints(tmp_path)
    with pytest.warns(UserWarning, match="interrupted --overwrite"):
        run = build_run(replace(CONFIG, total_steps=120), tmp_path, resume=True)
    run.release()
    assert asides(tmp_path) == []
    assert run.config.agent == "sac" and run.state.step == 80
    after = snapshot(tmp_path)
    assert {k: v for k, v in after.items() if k != "config.json"} == {
        k: v for k, v in before.items() if k != "config.json"
    }  # the resume rewrote config.json (its new total); nothing else changed


def test_a_killed_overwrite_is_undone_by_a_new_start_which_then_refuses(tmp_path: Path) -> None:
    train(CONFIG, tmp_path)
    _killed_after_build(tiny("ddpg", total_steps=40), tmp_path, overwrite=True)
    with pytest.warns(UserWarning, match="interrupted --overwrite"), pytest.raises(RunDirError):
        train(tiny("ddpg", total_steps=40), tmp_path)  # the old run is back, and a run
    assert [step_name.name for step_name in list_checkpoints(tmp_path)] == [
        "step_0000000040",
        "step_0000000080",
    ]


def test_a_resume_command_reads_the_settings_of_the_run_a_killed_overwrite_set_aside(
    tmp_path: Path,
) -> None:
    train(CONFIG, tmp_path)
    _killed_after_build(tiny("ddpg", total_steps=40), tmp_path, overwrite=True)
    assert '"agent": "ddpg"' in (tmp_path / "config.json").read_text()  # the new run's
    with pytest.warns(UserWarning, match="interrupted --overwrite"):
        assert saved_config(tmp_path).agent == "sac"  # what `lirl train --resume` reads first
    assert asides(tmp_path) == []


def test_the_old_run_goes_once_the_new_run_has_a_checkpoint_even_if_killed_then(
    tmp_path: Path,
) -> None:
    train(CONFIG, tmp_path)
    new = build_run(tiny("ddpg", total_steps=40), tmp_path, overwrite=True)
    assert new.buffer is not None and new.lock is not None
    # The new run's first checkpoint, then a kill before the old run was deleted.
    save_checkpoint(tmp_path, 0, payload(new), new.buffer.state_arrays())
    new.lock.close()
    assert len(asides(tmp_path)) == 1
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = build_run(tiny("ddpg", total_steps=40), tmp_path, resume=True)
    run.release()
    assert not [w for w in caught if "overwrite" in str(w.message)]  # nothing was restored
    assert asides(tmp_path) == [] and run.config.agent == "ddpg"


def test_an_overwrite_deletes_the_old_run_at_its_first_checkpoint(tmp_path: Path) -> None:
    train(CONFIG, tmp_path)
    seen: list[int] = []

    def look(run: object) -> None:
        seen.append(len(asides(tmp_path)))

    run = train(tiny("ddpg", total_steps=40), tmp_path, overwrite=True, on_built=look)
    assert seen == [1]  # set aside while the new run trained
    assert asides(tmp_path) == []
    assert list_checkpoints(tmp_path) == [run.last_checkpoint]


# 2. A corrupt newest checkpoint


def test_a_corrupt_newest_checkpoint_is_set_aside_and_never_costs_the_good_one(
    tmp_path: Path,
) -> None:
    train(CONFIG, tmp_path)  # step_40 (good), step_80
    newest = checkpoint_dir(tmp_path, 80)
    with (newest / "state.pt").open("r+b") as f:
        f.truncate(100)
    # Resumed from 40, the run saves 60 (then 70): retention keeps two.
    resumed = replace(CONFIG, total_steps=70, checkpoint_every=20)
    with pytest.warns(UserWarning, match=r"step_0000000080: .*truncated.*set aside as .*corrupt"):
        run = train(resumed, tmp_path, resume=True)
    assert run.state.step == 70
    assert [p.name for p in list_checkpoints(tmp_path)] == ["step_0000000060", "step_0000000070"]
    assert (tmp_path / "checkpoints" / "step_0000000080.corrupt").is_dir()  # kept for a look
    run = build_run(replace(CONFIG, total_steps=200), tmp_path, resume=True)
    run.release()
    assert run.state.step == 70


def test_retention_keeps_the_good_checkpoint_a_resume_fell_back_to(tmp_path: Path) -> None:
    train(CONFIG, tmp_path)
    with (checkpoint_dir(tmp_path, 80) / "buffer.npz").open("r+b") as f:
        f.truncate(10)
    with pytest.warns(UserWarning, match="step_0000000080"):
        run = train(replace(CONFIG, total_steps=60, checkpoint_every=20), tmp_path, resume=True)
    assert run.state.step == 60
    steps = [load_checkpoint(p)[0]["run"]["step"] for p in list_checkpoints(tmp_path)]
    assert steps == [40, 60]  # the good 40 is kept beside 60; the corrupt 80 counts for nothing


def test_corrupt_checkpoints_are_set_aside_under_free_names(tmp_path: Path) -> None:
    first = save_checkpoint(tmp_path, 5, {"s": 5})
    assert set_aside_corrupt(first).name == "step_0000000005.corrupt"
    second = save_checkpoint(tmp_path, 5, {"s": 5})
    assert set_aside_corrupt(second).name == "step_0000000005.corrupt-2"
    assert list_checkpoints(tmp_path) == []


def test_a_checkpoint_superseded_by_a_killed_writer_comes_back(tmp_path: Path) -> None:
    dead = 2**22 + 12345  # beyond the default pid_max: no such process
    kept = save_checkpoint(tmp_path, 7, {"s": 7})
    superseded = kept.parent / f".{kept.name}.superseded-{dead}"
    kept.rename(superseded)  # killed between its two renames
    deleting = kept.parent / f".step_0000000003.deleting-{dead}"
    deleting.mkdir()  # killed mid-retention
    assert remove_stale_partials(tmp_path) == [deleting]
    assert list_checkpoints(tmp_path) == [kept] and load_checkpoint(kept)[0] == {"s": 7}


# 3. A start that wrote no checkpoint


def test_a_failed_start_does_not_block_the_corrected_command(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _failing_envs(monkeypatch)
    with pytest.raises(RuntimeError):
        train(CONFIG, tmp_path)
    assert (tmp_path / "config.json").is_file() and not list_checkpoints(tmp_path)
    monkeypatch.undo()
    run = train(CONFIG, tmp_path)
    assert run.state.step == 80
    rows = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(rows) == 1 + 4  # the header, then 2 episodes per env: none left over
    assert asides(tmp_path) == []


def test_a_killed_start_does_not_block_a_new_one(tmp_path: Path) -> None:
    (tmp_path / "tb").mkdir()
    (tmp_path / "config.json").write_text("{}")
    (tmp_path / "episodes.csv").write_text("step,episode\n")
    partial = tmp_path / "checkpoints" / f".step_0000000040.partial-{2**22 + 1}"
    partial.mkdir(parents=True)
    (tmp_path / ".lock").write_text("1\n")
    assert train(CONFIG, tmp_path).state.step == 80


@pytest.mark.parametrize("other", ["notes.txt", "checkpoints/best", "checkpoints/step_5.corrupt"])
def test_a_directory_with_more_than_a_failed_start_is_still_refused(
    tmp_path: Path, other: str
) -> None:
    (tmp_path / "config.json").write_text("{}")
    (tmp_path / other).parent.mkdir(parents=True, exist_ok=True)
    if other.startswith("checkpoints"):
        (tmp_path / other).mkdir()
    else:
        (tmp_path / other).write_text("x")
    before = snapshot(tmp_path)
    with pytest.raises(RunDirError, match="already holds a run"):
        train(CONFIG, tmp_path)
    assert snapshot(tmp_path) == before


# 4. A resume with nothing to train


@pytest.mark.parametrize("target", [70, 80])
def test_a_resume_to_a_reached_target_is_refused_before_anything_is_written(
    tmp_path: Path, target: int
) -> None:
    train(CONFIG, tmp_path)
    before = snapshot(tmp_path)
    with pytest.raises(RunDirError, match=rf"at step 80 and the target is {target} steps"):
        train(replace(CONFIG, total_steps=target), tmp_path, resume=True)
    assert snapshot(tmp_path) == before
    assert sorted(p.name for p in (tmp_path / "tb").iterdir()) == sorted(
        k.removeprefix("tb/") for k in before if k.startswith("tb/")
    )


# 5. learning_starts beyond total_steps


def test_learning_starts_beyond_total_steps_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"learning_starts \(200\).*total_steps \(80\)"):
        train(replace(CONFIG, learning_starts=200), tmp_path / "run")
    assert not (tmp_path / "run").exists()
    check_trains(replace(CONFIG, learning_starts=80))  # one update round, at the last step
    check_trains(tiny("ppo", total_steps=40, learning_starts=200))  # ppo has no warm-up
    check_trains(replace(CONFIG, learning_starts=10**6, warm_start=DaggerConfig()))
