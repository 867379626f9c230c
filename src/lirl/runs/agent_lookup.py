"""What an ``--agent`` names: a planner, a shipped model or a checkpoint, as a controller.

The evaluation harness runs whatever controller it is handed (:mod:`lirl.evaluation`);
this is where a name typed by a user becomes one. Worker processes need to build their
own, so :func:`controller_factory` gives a picklable seed → controller function.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from lirl.planners.registry import PLANNERS, Controller, make_planner
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.pretrained import PREFIX, load_pretrained


def make_controller(
    name_or_path: str, seed: int | None = None, stochastic: bool = False
) -> Controller:
    """A planner by name (``spiral-stc``, ``ba-star``, ``frontier``, ``random``), a shipped
    model (``pretrained:NAME``, see ``lirl models``) or a checkpoint; a learned one acts
    by its policy's mean unless ``stochastic`` (then it samples, from ``seed``)."""
    if name_or_path in PLANNERS:
        if stochastic:
            raise ValueError(f"--stochastic is for learned agents, not planner {name_or_path!r}")
        return make_planner(name_or_path, seed)
    if name_or_path.startswith(PREFIX):
        name = name_or_path.removeprefix(PREFIX)
        return load_pretrained(name, deterministic=not stochastic, seed=seed)
    if Path(name_or_path).exists():
        controller: Controller = load_policy_controller(name_or_path, not stochastic, seed)
        return controller
    raise ValueError(
        f"unknown agent {name_or_path!r}: choose one of {sorted(PLANNERS)}, "
        "pretrained:NAME (see `lirl models`) or a checkpoint path"
    )


def controller_factory(name_or_path: str, stochastic: bool = False) -> Callable[[int], Controller]:
    """seed → a fresh controller of ``name_or_path`` for that episode (picklable)."""
    return partial(_seeded, name_or_path, stochastic)


def _seeded(name_or_path: str, stochastic: bool, seed: int) -> Controller:
    return make_controller(name_or_path, seed=seed, stochastic=stochastic)
