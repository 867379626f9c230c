"""A run directory, and whether a new run, an overwrite or a resume may use it.

Layout (docs/runs.md)::

    config.json        the settings of the latest start or resume
    checkpoints/       step_<N>/ (state.pt, buffer.npz, manifest.json), newest kept
    episodes.csv       one row per finished training episode
    tb/                TensorBoard events
    .lock              held by the process training the run (its pid inside)
    .replaced-<stamp>/ the run an --overwrite replaces, until the new run's first checkpoint

One process trains a run at a time: a second ``lirl train`` on the same directory
(a resume started twice) is refused while the first holds the lock. A new run
refuses a directory that holds another run (two runs mixed in one directory
cannot be told apart afterwards) unless asked to overwrite; the files of a start
that never wrote a checkpoint are not a run, and a new start replaces them. An
overwrite moves the old run aside (:func:`set_aside`) and deletes it only once the
new run has saved its first checkpoint; a failure before that puts it back
(:func:`restore_aside`), and a kill before that is undone by the next command in
the directory (:func:`recover_aside`). A resume keeps the saved settings: it may
change only how the run is executed and recorded (:data:`RESUMABLE`), never what
it learns.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import time
import warnings
from pathlib import Path
from typing import IO, Any

from lirl.runs.checkpoint import (
    fsync_path,
    is_partial,
    list_checkpoints,
    load_checkpoint,
    restore_newest,
)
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
# An old run set aside by --overwrite: being moved (replacing), moved (replaced), being put
# back (restoring). Hidden folders of the run directory, so on its filesystem.
_ASIDE = re.compile(r"^\.(replacing|replaced|restoring)-(.+)$")

# How a run is executed and recorded, not what it learns: a resume may change these.
RESUMABLE = frozenset(
    {
        "total_steps",
        "torch_threads",
        "device",
        "max_seconds",
        "total_seconds",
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


def check_new_run(run_dir: Path, overwrite: bool) -> bool:
    """Refuse to start a run over another one unless ``overwrite``; returns whether
    ``run_dir`` holds run files the new run replaces.

    A start that never wrote a checkpoint (it failed, or was killed, before its first)
    left no run: its files are replaced without ``overwrite``, as long as the directory
    holds nothing but lirl's own (:func:`is_failed_start`).
    """
    held = run_contents(run_dir)
    if not held:
        return False
    if not overwrite and not is_failed_start(run_dir):
        raise RunDirError(
            f"{run_dir} already holds a run ({', '.join(held)}); continue it with "
            f"--resume {run_dir}, or replace it with --overwrite"
        )
    return True


def holds_checkpoint(run_dir: Path) -> bool:
    """Whether ``checkpoints/`` holds anything but writers' partial folders: a step, a best,
    a checkpoint set aside as corrupt."""
    root = Path(run_dir) / "checkpoints"
    return root.is_dir() and any(not is_partial(p) for p in root.iterdir())


def is_failed_start(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds only what a start that wrote no checkpoint leaves:
    config.json, episodes.csv, tb/, .lock and checkpoints/ with partial folders at most."""
    own = {*RUN_FILES, LOCK}
    entries = list(Path(run_dir).iterdir())
    return all(p.name in own for p in entries) and not holds_checkpoint(run_dir)


def clear_run(run_dir: Path) -> None:
    """Remove every file of the run in ``run_dir`` (other files there are left alone)."""
    for name in RUN_FILES:
        _remove(Path(run_dir) / name)


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.exists() or path.is_symlink():
        path.unlink()


def asides(run_dir: Path) -> list[Path]:
    """The old runs an --overwrite set aside in ``run_dir`` (none unless it was interrupted)."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        return []
    return sorted(p for p in run_dir.iterdir() if _ASIDE.match(p.name) and p.is_dir())


def set_aside(run_dir: Path) -> Path:
    """Move the run in ``run_dir`` into ``.replaced-<stamp>/`` there; returns that folder.

    Each file is moved by a rename into ``.replacing-<stamp>/``, which is renamed
    ``.replaced-`` once all are in: a kill mid-move leaves a ``.replacing-`` folder that
    :func:`recover_aside` empties back, and once it is ``.replaced-`` every run file
    in ``run_dir`` is the new run's. Call it holding the directory (:func:`claim_run_dir`).
    """
    run_dir = Path(run_dir)
    stamp = f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    moving = run_dir / f".replacing-{stamp}"
    moving.mkdir()
    for name in RUN_FILES:
        if os.path.lexists(run_dir / name):
            os.replace(run_dir / name, moving / name)
    aside = run_dir / f".replaced-{stamp}"
    os.replace(moving, aside)
    fsync_path(run_dir)
    return aside


def restore_aside(run_dir: Path, aside: Path) -> None:
    """Put the run set aside in ``aside`` back, removing the new run's files first.

    ``.replaced-`` is renamed ``.restoring-`` once the new run's files are gone, so a
    kill at any point leaves a state :func:`recover_aside` finishes.
    """
    run_dir, aside = Path(run_dir), Path(aside)
    match = _ASIDE.match(aside.name)
    if match is None:
        raise ValueError(f"{aside} is not a run set aside by --overwrite")
    if match.group(1) == "replaced":
        clear_run(run_dir)  # the new run's files; the old run's are all in `aside`
        restoring = run_dir / f".restoring-{match.group(2)}"
        os.replace(aside, restoring)
        aside = restoring
    for entry in sorted(aside.iterdir()):
        target = run_dir / entry.name
        _remove(target)  # nothing is there: the new run's files are gone (or never were)
        os.replace(entry, target)
    aside.rmdir()
    fsync_path(run_dir)


def discard_aside(aside: Path) -> None:
    """Delete the old run an --overwrite set aside: the new run has its first checkpoint."""
    shutil.rmtree(aside, ignore_errors=True)


def recover_aside(run_dir: Path) -> None:
    """Finish an --overwrite that was killed with the old run set aside (hold the directory).

    If the new run saved a checkpoint, the old run is deleted; otherwise the new run's
    files are and the old run is put back as it was, with a warning.
    """
    for aside in asides(run_dir):
        if aside.name.startswith(".replaced-") and list_checkpoints(run_dir):
            discard_aside(aside)
            continue
        restore_aside(run_dir, aside)
        warnings.warn(
            f"{run_dir}: an interrupted --overwrite had set this run aside before the new "
            "run's first checkpoint; it is restored",
            stacklevel=2,
        )


def recover_if_free(run_dir: Path) -> None:
    """:func:`recover_aside` if ``run_dir`` holds an aside and no process holds ``run_dir``
    (one that does may be the --overwrite itself)."""
    if not asides(run_dir):
        return
    try:
        lock = claim_run_dir(run_dir)
    except RunDirError:
        return
    try:
        recover_aside(run_dir)
    finally:
        lock.close()


def write_config(run_dir: Path, config: RunConfig) -> None:
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    (Path(run_dir) / CONFIG).write_text(json.dumps(config_to_dict(config), indent=1))


def saved_config(run_dir: Path) -> RunConfig:
    """The settings a resume of ``run_dir`` starts from: config.json, else the newest checkpoint's.

    config.json is only a starting point: the resume itself compares against
    the checkpoint it loads, so an edited config.json cannot change a run. An
    --overwrite killed before its new run's first checkpoint is undone first (when no
    process holds the directory), so the settings read are the run's that a resume gets.
    """
    run_dir = Path(run_dir)
    recover_if_free(run_dir)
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
