"""The controller protocol and the planners' registry: one name for every classical planner.

A controller drives a :class:`lirl.world.env.CoverageEnv` only through its
(v/v_max, ω/ω_max) actions (§3.1.2).  Classical planners may read the
robot's own knowledge on ``env.world`` (``known_obstacle``, ``known_free``,
``covered``, ``pose``), never the ground truth; a trained policy sees the
observation only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from lirl.planners.ba_star import BAStarPlanner
from lirl.planners.driver import GoalDriver
from lirl.planners.frontier import FrontierPlanner
from lirl.planners.random_walk import RandomWalk
from lirl.planners.spiral_stc_goals import SpiralSTCPlanner
from lirl.planners.sweep import ClosingSweep, Phases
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
    return GoalDriver(Phases(SpiralSTCPlanner(leftovers=False), ClosingSweep()))


def _ba_star(seed: int | None) -> Controller:
    return GoalDriver(Phases(BAStarPlanner(), ClosingSweep()))


def _frontier(seed: int | None) -> Controller:
    return GoalDriver(FrontierPlanner())


def _random(seed: int | None) -> Controller:
    return RandomWalk(seed)


PLANNERS: dict[str, Callable[[int | None], Controller]] = {
    "spiral-stc": _spiral_stc,
    "ba-star": _ba_star,
    "frontier": _frontier,
    "random": _random,
}


def make_planner(name: str, seed: int | None = None) -> Controller:
    """A classical planner by name (one of :data:`PLANNERS`)."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}: choose one of {sorted(PLANNERS)}")
    return PLANNERS[name](seed)


def best_planner_name(config: EnvConfig) -> str:
    """The strongest classical planner for the scenario's coverage mode (docs/benchmarks.md).

    Exploration (outdoor): frontier reaches 99 % soonest (t95 47.6 vs 51.4 min for
    Spiral-STC).  Mowing: Spiral-STC and BA* tie (office 98.2 %, warehouse 98.5–98.9 %).
    """
    return "frontier" if config.coverage.mode == "exploration" else "spiral-stc"
