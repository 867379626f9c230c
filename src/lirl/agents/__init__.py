"""The learners (paper §3.5, §4.2.2): SAC, DDPG and PPO on one shared stack.

Encoder (:mod:`.encoder`), replay (:mod:`.replay`), the algorithms
(:mod:`.sac`, :mod:`.ddpg`, :mod:`.ppo`), the loop (:mod:`.training`) and
checkpoints (:mod:`.checkpoint`) each live once; LIRL's parts plug into SAC's
update as a sampler (MAER: :mod:`.maer`, :mod:`.sum_tree`, :mod:`.memory`), extra
batch rows and z_t (LIM, through :class:`.lirl.WorldModel`) and a target function
(MSPL: :mod:`.mspl`, :mod:`.windows`); :mod:`.lirl` composes them (Algorithm 1).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any


def load_policy_controller(
    path: str | Path, deterministic: bool = True, seed: int | None = None
) -> Any:
    """A Controller (``reset(env)``, ``act(obs, info)``) for a checkpoint."""
    from lirl.agents.controller import load_policy_controller as load

    return load(path, deterministic, seed)


__all__ = ["load_policy_controller"]
