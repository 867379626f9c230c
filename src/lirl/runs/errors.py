"""Errors of a run's directory and checkpoints, with a message meant for the person running it."""

from __future__ import annotations

from typing import Any


class CheckpointError(ValueError):
    """A checkpoint is missing, truncated, tampered with or from another setup."""


class CorruptCheckpointError(CheckpointError):
    """A checkpoint's files do not match its manifest (truncated, edited, missing): damaged
    whatever code reads it, unlike contents a loader refuses."""


class RunDirError(ValueError):
    """A run directory cannot be used as asked (it holds another run, or none to resume)."""


class ResumeConflictError(ValueError):
    """A resume asked to change settings the saved run fixed (agent, envs, batch size...).

    ``conflicts`` maps each dotted config path to its (saved, asked) values, so
    a command line can name its own flags instead of the config fields.
    """

    def __init__(self, run_dir: object, conflicts: dict[str, tuple[Any, Any]]) -> None:
        self.run_dir = run_dir
        self.conflicts = conflicts
        named = ", ".join(f"{k} (saved {s!r}, asked {w!r})" for k, (s, w) in conflicts.items())
        super().__init__(f"{run_dir}: a resume cannot change {named}")

    def __reduce__(self) -> tuple[type, tuple[object, dict[str, tuple[Any, Any]]]]:
        """Rebuilt from its own arguments, so the error crosses processes (a Ray trial) intact."""
        return type(self), (self.run_dir, self.conflicts)
