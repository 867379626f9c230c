"""Errors the learners raise with a message meant for the person running them."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch


class DivergenceError(RuntimeError):
    """A loss became NaN or infinite: the update was not applied."""


def raise_if_diverged(
    total: torch.Tensor, what: str, updates: int, detail: Callable[[], str] | None = None
) -> None:
    """Refuse to step on a NaN or infinite loss; ``detail`` is only built when it fails."""
    if not torch.isfinite(total):
        extra = f" ({detail()})" if detail is not None else ""
        raise DivergenceError(f"{what} loss is {total.item()} after {updates} updates{extra}")


class CheckpointError(ValueError):
    """A checkpoint is missing, truncated, tampered with or from another setup."""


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
