"""``lirl train`` on a run directory: --overwrite, --resume keeping and reporting settings,
and falling back past refused checkpoints with one-line warnings."""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import main


def _copy(run: Path, to: Path) -> Path:
    shutil.copytree(run, to)
    return to


def _steps(run: Path) -> list[str]:
    return sorted(p.name for p in (run / "checkpoints").iterdir())


def test_resume_without_steps_keeps_the_saved_total(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    shutil.rmtree(run / "checkpoints" / "step_0000000200")  # killed after step 100
    assert main(["train", "--resume", str(run)]) == 0
    assert "to step 200 on" in capsys.readouterr().out  # not RunConfig's 100000


def test_resume_reports_the_settings_it_changes(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    assert main(["train", "--resume", str(run), "--steps", "220", "--threads", "2"]) == 0
    err = capsys.readouterr().err
    assert "--steps 200 -> 220" in err and "--threads 1 -> 2" in err
    assert json.loads((run / "config.json").read_text())["total_steps"] == 220


def test_max_seconds_stops_one_call_and_a_resume_without_it_runs_to_the_end(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    shutil.rmtree(run / "checkpoints" / "step_0000000200")
    argv = ["train", "--resume", str(run), "--steps", "100000"]
    assert main([*argv, "--max-seconds", "0.5"]) == 0
    out = capsys.readouterr().out
    stopped = int(out.split("to step ")[1].split()[0])
    assert 100 < stopped < 100000
    assert json.loads((run / "config.json").read_text())["max_seconds"] == 0.5
    assert main(["train", "--resume", str(run), "--steps", str(stopped + 50)]) == 0
    assert f"to step {stopped + 50} on" in capsys.readouterr().out
    assert json.loads((run / "config.json").read_text())["max_seconds"] is None


def test_overwrite_replaces_the_run_with_no_old_checkpoint_left(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    argv = ["train", "--agent", "ddpg", "--scenario", "Pendulum-v1", "--steps", "100"]
    argv += ["--set", "learning_starts=50", "--set", "checkpoint_every=50", "--no-progress"]
    assert main([*argv, "--out", str(run), "--overwrite"]) == 0
    printed = Path(capsys.readouterr().out.strip().rsplit("checkpoint ", 1)[1])
    assert printed.is_dir()
    assert _steps(run) == ["step_0000000050", "step_0000000100"]
    assert json.loads((run / "config.json").read_text())["agent"] == "ddpg"


def _truncate(checkpoint: Path) -> None:
    with (checkpoint / "state.pt").open("r+b") as f:
        f.truncate(100)


def test_resume_falls_back_past_a_refused_checkpoint_with_a_one_line_warning(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    _truncate(run / "checkpoints" / "step_0000000200")
    assert main(["train", "--resume", str(run)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [err[0]] and err[0].startswith("lirl: warning: skipping refused checkpoint")
    assert "step_0000000200" in err[0] and "truncated" in err[0]


def test_every_checkpoint_refused_is_exit_code_2_after_one_warning_each(
    pendulum_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    for checkpoint in (run / "checkpoints").iterdir():
        _truncate(checkpoint)
    assert main(["train", "--resume", str(run)]) == 2
    *warnings, error = capsys.readouterr().err.splitlines()
    assert all(w.startswith("lirl: warning: skipping refused checkpoint") for w in warnings)
    assert ["step_0000000200" in warnings[0], "step_0000000100" in warnings[1]] == [True, True]
    assert error == f"lirl train: error: {run}: every checkpoint was refused"


def test_a_full_disk_stops_the_run_with_one_line_and_leaves_no_partial(
    pendulum_run: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    run = _copy(pendulum_run, tmp_path / "run")
    shutil.rmtree(run / "checkpoints" / "step_0000000200")

    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez", full_disk)
    assert main(["train", "--resume", str(run)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no space left on device" in err
    assert str(run / "checkpoints" / "step_0000000200") in err
    assert _steps(run) == ["step_0000000100"]  # the earlier checkpoint, and no partial


def test_training_without_a_terminal_prints_plain_progress_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """rich draws no bar off a terminal (a log file, CI): it stayed at "0/400" until the end."""
    argv = ["train", "--scenario", "Pendulum-v1", "--steps", "200", "--set", "learning_starts=100"]
    assert main([*argv, "--out", str(tmp_path / "run")]) == 0
    err = capsys.readouterr().err.splitlines()
    progress = [line for line in err if line.startswith("train ")]
    assert progress[0].startswith("train 0/200 (0.0 %)")
    assert progress[-1].startswith("train 200/200 (100.0 %)")


def test_plain_progress_lines_come_at_a_steady_interval(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from lirl.evaluation import progress
    from lirl.runs.run_log import RunLog

    now = [0.0]
    monkeypatch.setattr(progress.time, "monotonic", lambda: now[0])
    out = io.StringIO()
    with RunLog(None, 400, 0, True, stream=out, terminal=False, plain_every_s=30.0) as log:
        for step, seconds in ((100, 10.0), (200, 31.0), (300, 45.0), (350, 62.0), (400, 70.0)):
            now[0] = seconds
            log.tick(step)
    lines = out.getvalue().splitlines()
    shown = ["0/400", "200/400", "350/400", "400/400"]  # at 0 s, 31 s, 62 s and at the end
    assert [line.split()[1] for line in lines] == shown
    assert "steps/s" in lines[1] and "elapsed 0:00:31, about 0:00:31 left" in lines[1]
