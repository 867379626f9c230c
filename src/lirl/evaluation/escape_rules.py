"""Documented escape rules for learned controllers, off unless asked for.

A policy's mean action is a fixed map from what the robot sees to what it does, and it
can settle where nothing changes: on a heading into a wall, colliding until the stall
limit (``sac-rooms``: 29.5 collisions/min), or in a loop over covered floor. The public
coverage agent of Jonnarth et al. (2024) is evaluated with "flip when stuck" (rl-cpp
``eval.py``, on by default): after ``max_stuck_steps`` = 5 collisions in a row the
environment turns the robot by 180°. Here such rules are part of the controller, not the
world, and every learned agent gets them alike (``lirl eval --escape-when-stuck N``,
``--sample-when-stalled N``); report a policy with and without them.

* :class:`StuckEscape` — after N collided steps in a row the robot turns on the spot by
  180° (v = 0, full ω, the last step a part of it), then the policy drives again. A
  circular robot turning on the spot never collides.
* :class:`StallEscape` — with the mean action only: after N steps without new coverage
  the policy's own sampled actions drive (as in training) until it covers new ground
  again. Steps spent in a :class:`StuckEscape` turn are not counted.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np


class StuckEscape:
    """Counts collided steps in a row; after ``after`` of them, a half turn on the spot."""

    def __init__(self, after: int) -> None:
        if not isinstance(after, int) or after < 1:
            raise ValueError(f"--escape-when-stuck must be a positive number of steps: {after!r}")
        self.after = after
        self.turn: list[float] = [1.0]  # ω/ω_max of each step of a half turn
        self.in_a_row = 0
        self.turning: list[float] = []
        self.escapes = 0

    def reset(self, env: Any) -> None:
        config = env.unwrapped.config
        rate = config.robot.max_angular_speed * config.episode.dt  # radians per step
        full_steps = math.ceil(math.pi / rate - 1e-9) - 1
        self.turn = [1.0] * full_steps + [(math.pi - full_steps * rate) / rate]  # sums to π
        self.in_a_row = 0
        self.turning = []
        self.escapes = 0

    def override(self, info: dict[str, Any] | None) -> np.ndarray | None:
        """The escape's action for this step, or None to let the policy act."""
        if not self.turning:
            self.in_a_row = self.in_a_row + 1 if info and info.get("collided") else 0
            if self.in_a_row < self.after:
                return None
            self.in_a_row = 0
            self.turning = list(self.turn)
            self.escapes += 1
        return np.array([0.0, self.turning.pop(0)], dtype=np.float32)


class StallEscape:
    """Counts steps without new coverage; from ``after`` of them on, sample until progress."""

    def __init__(self, after: int) -> None:
        if not isinstance(after, int) or after < 1:
            raise ValueError(f"--sample-when-stalled must be a positive number of steps: {after!r}")
        self.after = after
        self.since_progress = 0
        self.sampled_steps = 0

    def reset(self) -> None:
        self.since_progress = 0
        self.sampled_steps = 0

    def sample_now(self, info: dict[str, Any] | None) -> bool:
        """Whether this step's action is to be sampled rather than the policy's mean."""
        if info and info.get("sim_time", 0.0) > 0.0:  # reset's info is no step's outcome
            self.since_progress = 0 if info["new_area"] > 0.0 else self.since_progress + 1
        if self.since_progress < self.after:
            return False
        self.sampled_steps += 1
        return True
