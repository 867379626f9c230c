"""Where the networks live: ``--device auto|cpu|cuda`` resolved to a :class:`torch.device`.

Nothing in lirl needs a GPU; ``auto`` takes CUDA only when torch sees one, and a
checkpoint is always loaded onto the CPU first (``map_location``) and then copied
into the agent's parameters, so one written on either device loads on the other.
"""

from __future__ import annotations

import torch


def resolve_device(name: str) -> torch.device:
    """``auto`` → ``cuda`` when available, else ``cpu``; ``cuda`` without a GPU is refused."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ValueError("device 'cuda' asked for, but torch sees no CUDA GPU (use auto or cpu)")
    if name not in ("cpu", "cuda"):
        raise ValueError(f"device must be auto, cpu or cuda, got {name!r}")
    return torch.device(name)
