"""The floor every planner must beat: drive straight until a collision, then turn at random."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class RandomWalk:
    """Bump-and-turn: full speed ahead; after a collision rotate in place by U(−π, π).

    Seeded by ``seed`` (the harness passes the episode seed) so episodes repeat.
    """

    def __init__(self, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self._turn_left = 0.0
        self._w_max = 1.0
        self._dt = 1.0
        self.done = False

    def reset(self, env: Any) -> None:
        cfg = env.world.config
        self._w_max = cfg.robot.max_angular_speed
        self._dt = cfg.episode.dt
        self._turn_left = 0.0

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        if info.get("collided", False) and self._turn_left == 0.0:
            self._turn_left = float(self.rng.uniform(-math.pi, math.pi))
        if self._turn_left != 0.0:
            step = max(-self._w_max * self._dt, min(self._w_max * self._dt, self._turn_left))
            self._turn_left -= step
            if abs(self._turn_left) < 1e-9:
                self._turn_left = 0.0
            return np.array([0.0, step / (self._w_max * self._dt)], dtype=np.float32)
        return np.array([1.0, 0.0], dtype=np.float32)
