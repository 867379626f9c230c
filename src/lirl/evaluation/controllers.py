"""The controller protocol and registry: one name for every agent the harness can score.

A controller drives a :class:`lirl.world.env.CoverageEnv` only through its
(v/v_max, ω/ω_max) actions (§3.1.2).  Classical planners may read the
robot's own knowledge on ``env.world`` (``known_obstacle``, ``known_free``,
``covered``, ``pose``), never the ground truth; a trained policy sees the
observation only.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from lirl.world.config import EnvConfig


class Controller(Protocol):
    """Anything that can drive one episode."""

    def reset(self, env: Any) -> None:
        """Called after ``env.reset``; the controller may read ``env.world``."""
        ...

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        """The action in [−1, 1]² for the current step."""
        ...


def _spiral_stc(seed: int | None) -> Controller:
    from lirl.planners.driver import GoalDriver
    from lirl.planners.spiral_stc_planner import SpiralSTCPlanner
    from lirl.planners.sweep import ClosingSweep, Phases

    return GoalDriver(Phases(SpiralSTCPlanner(leftovers=False), ClosingSweep()))


def _ba_star(seed: int | None) -> Controller:
    from lirl.planners.ba_star import BAStarPlanner
    from lirl.planners.driver import GoalDriver
    from lirl.planners.sweep import ClosingSweep, Phases

    return GoalDriver(Phases(BAStarPlanner(), ClosingSweep()))


def _frontier(seed: int | None) -> Controller:
    from lirl.planners.driver import GoalDriver
    from lirl.planners.frontier import FrontierPlanner

    return GoalDriver(FrontierPlanner())


def _random(seed: int | None) -> Controller:
    from lirl.planners.random_walk import RandomWalk

    return RandomWalk(seed)


PLANNERS: dict[str, Callable[[int | None], Controller]] = {
    "spiral-stc": _spiral_stc,
    "ba-star": _ba_star,
    "frontier": _frontier,
    "random": _random,
}


def make_controller(
    name_or_path: str, seed: int | None = None, stochastic: bool = False
) -> Controller:
    """A planner by name (``spiral-stc``, ``ba-star``, ``frontier``, ``random``), a shipped
    model (``pretrained:NAME``, see ``lirl models``) or a checkpoint; a learned one acts
    by its policy's mean unless ``stochastic`` (then it samples, from ``seed``)."""
    if name_or_path in PLANNERS:
        if stochastic:
            raise ValueError(f"--stochastic is for learned agents, not planner {name_or_path!r}")
        return PLANNERS[name_or_path](seed)
    if name_or_path.startswith("pretrained:"):
        from lirl.agents.pretrained import load_pretrained

        name = name_or_path.removeprefix("pretrained:")
        return load_pretrained(name, deterministic=not stochastic, seed=seed)
    if Path(name_or_path).exists():
        from lirl.agents import load_policy_controller

        controller: Controller = load_policy_controller(name_or_path, not stochastic, seed)
        return controller
    raise ValueError(
        f"unknown agent {name_or_path!r}: choose one of {sorted(PLANNERS)}, "
        "pretrained:NAME (see `lirl models`) or a checkpoint path"
    )


def best_controller_name(config: EnvConfig) -> str:
    """The strongest classical planner for the scenario's coverage mode (docs/benchmarks.md).

    Exploration (outdoor): frontier reaches 99 % soonest (t95 47.6 vs 51.4 min for
    Spiral-STC).  Mowing: Spiral-STC and BA* tie (office 98.2 %, warehouse 98.5–98.9 %).
    """
    return "frontier" if config.coverage.mode == "exploration" else "spiral-stc"


best_planner_for = best_controller_name
