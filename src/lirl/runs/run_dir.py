"""A run directory, and whether a new run, an overwrite or a resume may use it.

Layout (docs/runs.md)::

    config.json        the settings of the latest start or resume
    checkpoints/       step_<N>/ (state.pt, buffer.npz, manifest.json), newest kept
    episodes.csv       one row per finished training episode
    tb/                TensorBoard events
    .lock              held by the process training the run (its pid inside)

One process trains a run at a time: a second ``lirl train`` on the same directory
(a resume started twice) is refused while the first holds the lock. A new run
refuses a directory that holds any of the files above (two runs mixed in one
directory cannot be told apart afterwards) unless asked to overwrite, which
removes them all first. A resume keeps the saved settings: it may change only
how the run is executed and recorded (:data:`RESUMABLE`), never what it learns.
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
from pathlib import Path
from typing import IO, Any

from lirl.runs.checkpoint import load_checkpoint, restore_newest
from lirl.runs.config import (
    RunConfig,
    config_differences,
    config_from_dict,
    config_to_dict,
    with_changes,
)
from lirl.runs.errors import ResumeConflictError, RunDirError

CONFIG = "config.json"
LOCK = ".lock"
RUN_FILES = (CONFIG, "checkpoints", "episodes.csv", "tb")

# How a run is executed and recorded, not what it learns: a resume may change these.
RESUMABLE = frozenset(
    {
        "total_steps",
        "torch_threads",
        "device",
        "max_seconds",
        "compile",
        "vectorization",
        "eval_every",
        "eval_episodes",
        "checkpoint_every",
        "keep_checkpoints",
        "log_every",
        "progress",
    }
)


def run_contents(run_dir: Path) -> list[str]:
    """Which of a run's files ``run_dir`` holds (empty: it is free for a new run)."""
    return [name for name in RUN_FILES if (Path(run_dir) / name).exists()]


def claim_run_dir(run_dir: Path) -> IO[str]:
    """Hold ``run_dir`` for this process until the returned file is closed.

    Two loops writing one run's checkpoints and CSV would interleave them beyond
    repair, so a second claim is refused. An ``flock`` (not a marker file) is what the
    kernel drops when the holder ends, killed or not: no stale lock outlives a run.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    handle = open(run_dir / LOCK, "a+")  # noqa: SIM115 - held open for the run's lifetime
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "unknown"
        handle.close()
        raise RunDirError(
            f"{run_dir} is being trained by another process (pid {holder}); "
            "wait for it to finish or stop it before starting or resuming this run"
        ) from None
    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    return handle


def check_new_run(run_dir: Path, overwrite: bool) -> None:
    """Refuse to start a run over another one unless ``overwrite``."""
    held = run_contents(run_dir)
    if held and not overwrite:
        raise RunDirError(
            f"{run_dir} already holds a run ({', '.join(held)}); continue it with "
            f"--resume {run_dir}, or replace it with --overwrite"
        )


def clear_run(run_dir: Path) -> None:
    """Remove every file of the run in ``run_dir`` (other files there are left alone)."""
    for name in RUN_FILES:
        path = Path(run_dir) / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()


def write_config(run_dir: Path, config: RunConfig) -> None:
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    (Path(run_dir) / CONFIG).write_text(json.dumps(config_to_dict(config), indent=1))


def saved_config(run_dir: Path) -> RunConfig:
    """The settings a resume of ``run_dir`` starts from: config.json, else the newest checkpoint's.

    config.json is only a starting point: the resume itself compares against
    the checkpoint it loads, so an edited config.json cannot change a run.
    """
    run_dir = Path(run_dir)
    path = run_dir / CONFIG
    if path.is_file():
        try:
            return config_from_dict(json.loads(path.read_text()))
        except (ValueError, TypeError, AttributeError) as error:
            raise RunDirError(f"{path}: unreadable run config ({error})") from error
    if not (run_dir / "checkpoints").is_dir():
        raise RunDirError(f"{run_dir}: no run to resume (no {CONFIG}, no checkpoints)")
    _, state = restore_newest(run_dir, lambda p: load_checkpoint(p, with_buffer=False)[0])
    return config_from_dict(state["config"])


def resume_settings(
    saved: RunConfig, wanted: RunConfig, run_dir: Path
) -> tuple[RunConfig, dict[str, tuple[Any, Any]]]:
    """The saved settings with the allowed changes of ``wanted``, and those changes
    (dotted path → (saved, new)).

    Any other difference is refused with :class:`ResumeConflictError`, which
    names every one at once.
    """
    differences = config_differences(saved, wanted)
    conflicts = {k: v for k, v in differences.items() if k not in RESUMABLE}
    if conflicts:
        raise ResumeConflictError(run_dir, conflicts)
    return with_changes(saved, {k: new for k, (_, new) in differences.items()}), differences
