"""Checkpoints that survive being killed mid-write and cannot run code when loaded.

A checkpoint is a directory ``checkpoints/step_<N>/`` holding

* ``state.pt`` — networks, optimisers, RNG states, counters, config: tensors and
  plain Python values only, loaded with ``torch.load(weights_only=True)``;
* ``buffer.npz`` — the replay arrays, loaded with ``allow_pickle=False``;
* ``manifest.json`` — the size and SHA-256 of each file, written last.

It is built in a temporary sibling directory and renamed into place (atomic on
POSIX), so a SIGKILL leaves either the old set of checkpoints or the new one,
never a half-written ``step_<N>``. Loading checks the manifest first: a
truncated or edited file is refused with :class:`CheckpointError`; so is one
whose contents do not fit (a pickle ``weights_only`` blocks, an object or
wrong-shape replay array, a state dict of the wrong structure), and
:func:`restore_newest` falls back to the previous good one with a warning.

A writer killed mid-save leaves ``.step_<N>.partial-<pid>``;
:func:`remove_stale_partials` removes those whose process is gone. A save
that fails (a full disk) removes its partial directory, keeps every earlier
checkpoint and says so in one line. Retention renames a checkpoint to
``.step_<N>.deleting-<pid>`` before deleting it, and a save that replaces one
(a re-save of a step, a new best) renames the old one to
``.<name>.superseded-<pid>`` first: a kill mid-delete never leaves a half
checkpoint under a ``step_<N>`` name, and a kill between the two renames gives the
superseded one back. A resume sets a checkpoint whose files do not match its
manifest aside as ``step_<N>.corrupt`` (:func:`set_aside_corrupt`): it is never
loaded or counted among the kept ones again, and never deleted.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import re
import shutil
import warnings
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import torch

from lirl.runs.errors import CheckpointError, CorruptCheckpointError

FORMAT = 1
STATE = "state.pt"
BUFFER = "buffer.npz"
MANIFEST = "manifest.json"
BEST = "best"  # checkpoints/best: the best periodic evaluation so far
_PREFIX = "step_"
# A writer's leftovers: a checkpoint being written, being deleted, or just replaced.
_PARTIAL = re.compile(r"^\.(step_\d+|best)\.(partial|deleting|superseded)-(\d+)$")
CORRUPT = ".corrupt"  # step_<N>.corrupt: set aside by a resume, never loaded again
_NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def file_sha256(path: Path) -> str:
    """SHA-256 of a file, read in 8 MB chunks (replay arrays run to a GB)."""
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 23), b""):
            digest.update(chunk)
    return digest.hexdigest()


def fsync_path(path: Path) -> None:
    """Flush a file or directory to disk (a directory: the renames in it)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def checkpoint_dir(run_dir: Path, step: int) -> Path:
    return Path(run_dir) / "checkpoints" / f"{_PREFIX}{step:010d}"


def save_checkpoint(
    run_dir: Path,
    step: int,
    state: Mapping[str, Any],
    buffer_arrays: Mapping[str, np.ndarray] | None = None,
    keep: int = 2,
) -> Path:
    """Write checkpoint ``step`` atomically and keep only the newest ``keep``.

    The checkpoint just written (the last good one) is never among the ones removed,
    whatever other steps the directory holds; checkpoints set aside as corrupt are not
    counted. Each one removed is renamed out of the ``step_<N>`` names first, so a kill
    mid-delete leaves no half checkpoint that a resume would try.
    """
    final = _write_atomically(checkpoint_dir(run_dir, step), step, state, buffer_arrays)
    older = [p for p in list_checkpoints(run_dir) if p != final]
    for old in older[: max(0, len(older) - (keep - 1))]:
        _remove(old, "deleting")
    return final


def _remove(path: Path, why: str) -> None:
    """Rename ``path`` to ``.<name>.<why>-<pid>`` (atomic), then delete it."""
    doomed = path.parent / f".{path.name}.{why}-{os.getpid()}"
    if doomed.exists():
        shutil.rmtree(doomed)
    os.replace(path, doomed)
    shutil.rmtree(doomed, ignore_errors=True)


def save_best(run_dir: Path, step: int, state: Mapping[str, Any]) -> Path:
    """Write ``checkpoints/best`` (no replay: it is for acting and fine-tuning, not resuming),
    replacing the previous best atomically."""
    return _write_atomically(Path(run_dir) / "checkpoints" / BEST, step, state, None)


def _write_atomically(
    final: Path, step: int, state: Mapping[str, Any], buffer_arrays: Mapping[str, np.ndarray] | None
) -> Path:
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = final.parent / f".{final.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    try:
        tmp.mkdir()
        files = _write_files(tmp, step, state, buffer_arrays)
        for name in [*files, MANIFEST]:  # a delayed-allocation filesystem fails here
            fsync_path(tmp / name)
    except OSError as error:
        shutil.rmtree(tmp, ignore_errors=True)
        raise CheckpointError(f"could not write checkpoint {final}: {_why(error)}") from error
    old = final.parent / f".{final.name}.superseded-{os.getpid()}"
    if final.exists():  # a re-save of the same step (e.g. after resume), or a new best
        if old.exists():
            shutil.rmtree(old)
        os.replace(final, old)  # a kill before the next rename gets it back (stale partials)
    os.replace(tmp, final)
    fsync_path(final.parent)
    if old.exists():
        shutil.rmtree(old, ignore_errors=True)
    return final


def _write_files(
    tmp: Path, step: int, state: Mapping[str, Any], buffer_arrays: Mapping[str, np.ndarray] | None
) -> list[str]:
    # Serialised in memory first: torch's zip writer reports a short write on a full
    # disk as a RuntimeError ("unexpected pos"), a plain file write as OSError(ENOSPC).
    data = io.BytesIO()
    torch.save(dict(state), data)
    (tmp / STATE).write_bytes(data.getbuffer())
    files = [STATE]
    if buffer_arrays is not None:
        named: dict[str, Any] = {k.replace("/", "__"): v for k, v in buffer_arrays.items()}
        np.savez(tmp / BUFFER, **named)
        files.append(BUFFER)
    manifest = {
        "format": FORMAT,
        "step": step,
        "files": {
            name: {"bytes": (tmp / name).stat().st_size, "sha256": file_sha256(tmp / name)}
            for name in files
        },
    }
    (tmp / MANIFEST).write_text(json.dumps(manifest, indent=1))
    return files


def _why(error: OSError) -> str:
    if error.errno in _NO_SPACE:
        return "no space left on device; the earlier checkpoints are kept"
    return f"{error.strerror or error}; the earlier checkpoints are kept"


def step_of(path: Path) -> int | None:
    """The step a ``step_<N>`` directory holds, or None for any other name."""
    digits = Path(path).name.removeprefix(_PREFIX)
    return int(digits) if Path(path).name.startswith(_PREFIX) and digits.isdigit() else None


def remove_stale_partials(run_dir: Path) -> list[Path]:
    """Remove the ``.step_*.partial-<pid>`` and ``.best.partial-<pid>`` folders (and the
    ``.deleting-<pid>`` ones) left by writers that are gone; returns them.

    A ``.<name>.superseded-<pid>`` folder is a complete checkpoint its writer was replacing
    when it died: it is renamed back to ``<name>`` if nothing took that name, else removed.
    A partial whose process is still alive is another writer's save in flight
    and is left alone (a dead writer's pid reused by another process is kept
    too: the safe side).
    """
    root = Path(run_dir) / "checkpoints"
    removed = []
    for path in sorted(root.iterdir()) if root.is_dir() else []:
        match = _PARTIAL.match(path.name)
        if not match or _alive(int(match.group(3))):
            continue
        name, kind = match.group(1), match.group(2)
        if kind == "superseded" and not (root / name).exists():
            os.replace(path, root / name)
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path)
    return removed


def is_partial(path: Path) -> bool:
    """Whether ``path`` is a checkpoint being written or deleted (a superseded one, complete,
    is not: :func:`remove_stale_partials` may give it back)."""
    match = _PARTIAL.match(Path(path).name)
    return match is not None and match.group(2) != "superseded"


def set_aside_corrupt(path: Path) -> Path:
    """Rename a damaged checkpoint ``step_<N>`` to ``step_<N>.corrupt`` (``.corrupt-2``, … if
    taken): kept for a look, never loaded or counted among the kept checkpoints again."""
    target = corrupt_name(path)
    os.replace(path, target)
    fsync_path(target.parent)
    return target


def corrupt_name(path: Path) -> Path:
    """The first free ``<name>.corrupt[-k]`` beside ``path``."""
    path = Path(path)
    target, k = path.with_name(path.name + CORRUPT), 1
    while target.exists():
        k += 1
        target = path.with_name(f"{path.name}{CORRUPT}-{k}")
    return target


def _alive(pid: int) -> bool:
    if pid == os.getpid():  # this process is starting a run: no save of its own is in flight
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, owned by someone else
        return True
    return True


def list_checkpoints(run_dir: Path) -> list[Path]:
    """Completed checkpoint directories, oldest first (partial ones are skipped)."""
    root = Path(run_dir) / "checkpoints"
    if not root.is_dir():
        return []
    steps = {p: step_of(p) for p in root.iterdir() if p.is_dir()}
    # By the step as a number: names of other widths must not sort a newer step first.
    return sorted((p for p, n in steps.items() if n is not None), key=lambda p: steps[p] or 0)


def verify_checkpoint(path: Path) -> dict[str, Any]:
    """The manifest of ``path`` if every file matches it; else :class:`CheckpointError`."""
    path = Path(path)
    manifest_path = path / MANIFEST
    if not manifest_path.is_file():
        raise CorruptCheckpointError(f"{path}: no {MANIFEST}; not a complete checkpoint")
    try:
        manifest = json.loads(manifest_path.read_text())
        files = dict(manifest["files"])
    except (ValueError, KeyError, TypeError) as error:
        raise CorruptCheckpointError(f"{manifest_path}: unreadable manifest ({error})") from error
    if manifest.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {manifest.get('format')} != {FORMAT}")
    for name, meta in files.items():
        file = path / name
        if not file.is_file():
            raise CorruptCheckpointError(f"{path}: {name} is missing")
        size = file.stat().st_size
        if size != meta["bytes"]:
            raise CorruptCheckpointError(
                f"{file}: {size} bytes, manifest says {meta['bytes']} (truncated or replaced)"
            )
        if file_sha256(file) != meta["sha256"]:
            raise CorruptCheckpointError(f"{file}: SHA-256 does not match the manifest (tampered)")
    return manifest


def load_checkpoint(
    path: Path, *, with_buffer: bool = True
) -> tuple[dict[str, Any], dict[str, np.ndarray] | None]:
    """Verified state (and replay arrays) of one checkpoint directory."""
    path = Path(path)
    manifest = verify_checkpoint(path)
    try:
        state = torch.load(path / STATE, map_location="cpu", weights_only=True)
    except Exception as error:  # weights_only refuses anything that is not plain data
        raise CheckpointError(f"{path / STATE}: refused by the safe loader ({error})") from error
    arrays = None
    if with_buffer and BUFFER in manifest["files"]:
        try:
            with np.load(path / BUFFER, allow_pickle=False) as data:
                arrays = {k.replace("__", "/"): data[k] for k in data.files}
        except Exception as error:
            raise CheckpointError(f"{path / BUFFER}: unreadable ({error})") from error
    return state, arrays


_T = TypeVar("_T")


def restore_newest(run_dir: Path, restore: Callable[[Path], _T]) -> tuple[Path, _T]:
    """``restore(path)`` of the newest checkpoint it accepts.

    Each one refused (``restore`` raised :class:`CheckpointError`: a bad
    manifest, contents the safe loader blocks, a structure that does not fit)
    is reported with a warning naming it and why, and the previous one is tried.
    """
    candidates = list_checkpoints(run_dir)
    if not candidates:
        raise CheckpointError(f"{run_dir}: no checkpoints to resume from")
    for path in reversed(candidates):
        try:
            return path, restore(path)
        except CheckpointError as error:
            warnings.warn(f"skipping refused checkpoint {path.name}: {error}", stacklevel=2)
    raise CheckpointError(f"{run_dir}: every checkpoint was refused")


def latest_checkpoint(run_dir: Path) -> Path:
    """The newest checkpoint that verifies; refused ones are reported and skipped."""
    return restore_newest(run_dir, verify_checkpoint)[0]


def restore_from(path: Path, restore: Callable[[Path], _T]) -> tuple[Path, _T]:
    """A checkpoint directory, or a run directory's newest good one, through ``restore``."""
    path = Path(path)
    if (path / MANIFEST).exists() or path.name.startswith(_PREFIX):
        return path, restore(path)
    if (path / "checkpoints").is_dir():
        return restore_newest(path, restore)
    raise CheckpointError(f"{path}: neither a checkpoint nor a run directory with checkpoints")


def resolve_checkpoint(path: Path) -> Path:
    """A run directory or a checkpoint directory → the checkpoint directory to load.

    Only the manifest is checked here; a caller that loads the contents should
    go through :func:`restore_from`, which also falls back past contents it refuses.
    """
    return restore_from(path, verify_checkpoint)[0]


@contextmanager
def refused_unless_it_fits(path: Path, what: str) -> Iterator[None]:
    """Turn a loaded state that does not fit (missing key, wrong shape, type or
    structure) into a one-line :class:`CheckpointError` naming ``path``."""
    try:
        yield
    except CheckpointError:
        raise
    except (KeyError, TypeError, ValueError, RuntimeError, AttributeError, IndexError) as error:
        reason = f"missing {error}" if isinstance(error, KeyError) else str(error)
        first = reason.strip().splitlines()[0] if reason.strip() else type(error).__name__
        raise CheckpointError(f"{path}: {what} does not fit ({first})") from error
