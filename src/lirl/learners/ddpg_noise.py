"""Exploration noise for deterministic policies (DDPG): Gaussian or Ornstein–Uhlenbeck."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch


class GaussianNoise:
    """Independent N(0, σ²) per step."""

    def __init__(self, shape: tuple[int, int], std: float, rng: np.random.Generator) -> None:
        self.shape, self.std, self.rng = shape, std, rng

    def sample(self) -> np.ndarray:
        return (self.std * self.rng.standard_normal(self.shape)).astype(np.float32)

    def reset(self, env_mask: np.ndarray) -> None:
        del env_mask

    def state_dict(self) -> dict[str, Any]:
        return {"rng": self.rng.bit_generator.state}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.rng.bit_generator.state = state["rng"]


class OrnsteinUhlenbeckNoise(GaussianNoise):
    """x ← x − θ x dt + σ √dt N(0, 1), dt = 1 (Lillicrap et al. 2016); reset per episode."""

    def __init__(
        self, shape: tuple[int, int], std: float, theta: float, rng: np.random.Generator
    ) -> None:
        super().__init__(shape, std, rng)
        self.theta = theta
        self.x = np.zeros(shape, dtype=np.float32)

    def sample(self) -> np.ndarray:
        self.x = (1.0 - self.theta) * self.x + super().sample()
        return self.x.astype(np.float32)

    def reset(self, env_mask: np.ndarray) -> None:
        self.x[np.asarray(env_mask, dtype=bool)] = 0.0

    def state_dict(self) -> dict[str, Any]:
        return {**super().state_dict(), "x": torch.from_numpy(self.x.copy())}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        super().load_state_dict(state)
        self.x = state["x"].numpy().copy()
