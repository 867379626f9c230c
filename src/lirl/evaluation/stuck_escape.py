"""A documented escape rule for learned controllers that push into a wall.

The public coverage agent of Jonnarth et al. (2024) is evaluated with "flip when stuck"
(rl-cpp ``eval.py``, on by default): after ``max_stuck_steps`` = 5 collisions in a row the
environment turns the robot by 180°. A policy's mean action can settle on a heading into
a wall and collide there until the stall limit (``sac-rooms``: 29.5 collisions/min).
Here the rule is part of the controller, not the world: after ``after`` collided steps
in a row the robot turns on the spot (v = 0, full ω) for the steps a half turn takes at
its top angular speed, then the policy drives again. A circular robot turning on the
spot never collides, so the turn is always feasible. Off unless asked for, and reported
beside the plain policy wherever it is used (``lirl eval --escape-when-stuck N``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

TURN_ON_THE_SPOT = np.array([0.0, 1.0], dtype=np.float32)  # (v/v_max, ω/ω_max)


class StuckEscape:
    """Counts collided steps in a row; after ``after`` of them, a half turn on the spot."""

    def __init__(self, after: int) -> None:
        if not isinstance(after, int) or after < 1:
            raise ValueError(f"--escape-when-stuck must be a positive number of steps: {after!r}")
        self.after = after
        self.half_turn_steps = 1
        self.in_a_row = 0
        self.turning = 0
        self.escapes = 0

    def reset(self, env: Any) -> None:
        config = env.unwrapped.config
        rate = config.robot.max_angular_speed * config.episode.dt  # radians per step
        self.half_turn_steps = max(1, math.ceil(math.pi / rate - 1e-9))
        self.in_a_row = 0
        self.turning = 0
        self.escapes = 0

    def override(self, info: dict[str, Any] | None) -> np.ndarray | None:
        """The escape's action for this step, or None to let the policy act."""
        if self.turning > 0:
            self.turning -= 1
            return TURN_ON_THE_SPOT.copy()
        self.in_a_row = self.in_a_row + 1 if info and info.get("collided") else 0
        if self.in_a_row < self.after:
            return None
        self.in_a_row = 0
        self.turning = self.half_turn_steps - 1
        self.escapes += 1
        return TURN_ON_THE_SPOT.copy()
