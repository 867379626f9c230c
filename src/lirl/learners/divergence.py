"""A learner's update refuses a NaN or infinite loss instead of stepping on it."""

from __future__ import annotations

from collections.abc import Callable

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
