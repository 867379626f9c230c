"""The task's left–right mirror symmetry, as free extra data for replay (issue 10 §1).

Reflecting the world across the robot's heading line turns a transition
(o, a, r, o′) into an equally valid one of the mirrored world,
(M o, M a, r, M o′):

* maps — rows run along the heading's left normal (docs/environment.md,
  "Observation"), so the mirror reverses the row axis of every channel;
* lidar — a full circle casts beam b at θ + 2πb/N, whose mirror image is
  beam −b mod N; a partial field of view casts beam b at θ − fov/2 + b·fov/(N−1),
  whose image is N − 1 − b (exact only when every beam is observed);
* action — (v, ω) → (v, −ω); the reward (new area, total variation,
  collisions) does not change.

``tests/learners/test_symmetry.py`` holds this as a property of the simulator:
stepping the row-flipped map from the reflected pose with −ω gives the mirrored
observation and the same reward. :class:`MirrorSampler` mirrors each sampled
transition with probability ½, which costs a flip per batch and no FLOPs.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from lirl.learners.observation_encoder import Observation
from lirl.learners.replay import Batch, ReplayBuffer, Sampler
from lirl.world.config import EnvConfig

TURN = 1  # index of ω in the action (v / v_max, ω / ω_max)


def lidar_mirror_index(config: EnvConfig) -> np.ndarray:
    """Which observed beam each observed beam becomes in the mirror image."""
    lidar = config.lidar
    n = lidar.observed_beams
    if lidar.field_of_view >= 2.0 * math.pi - 1e-9:
        return (-np.arange(n)) % n
    if n != lidar.beams:
        raise ValueError(
            "mirror symmetry needs every lidar beam observed with a partial field of view "
            f"(observed_beams={n}, beams={lidar.beams})"
        )
    return np.arange(n)[::-1].copy()


class Mirror:
    """M on batched observation and action tensors, for one world's lidar layout."""

    def __init__(self, config: EnvConfig) -> None:
        self.lidar_index = torch.from_numpy(lidar_mirror_index(config))

    def observation(self, obs: Observation, mask: torch.Tensor) -> Observation:
        """``obs`` with the rows where ``mask`` holds mirrored (a new dict)."""
        assert isinstance(obs, dict), "mirror symmetry is defined for the coverage world's Dict"
        maps, lidar = obs["maps"], obs["lidar"]
        index = self.lidar_index.to(lidar.device)
        return {
            **obs,
            "maps": torch.where(mask.view(-1, 1, 1, 1), maps.flip(-2), maps),
            "lidar": torch.where(mask.view(-1, 1), lidar[:, index], lidar),
        }

    def action(self, action: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        sign = torch.ones_like(action)
        sign[:, TURN] = -1.0
        return torch.where(mask.view(-1, 1), action * sign, action)


class MirrorSampler:
    """Any sampler's batch, each transition mirrored with probability ½.

    Indices and weights are kept, so a prioritised replay updates the stored
    transition's priority from its mirrored TD error — the same transition,
    seen from the other side.
    """

    def __init__(self, inner: Sampler, mirror: Mirror, rng: np.random.Generator) -> None:
        self.inner, self.mirror, self.rng = inner, mirror, rng

    def sample(self, buffer: ReplayBuffer, batch_size: int, device: torch.device) -> Batch:
        batch = self.inner.sample(buffer, batch_size, device)
        mask = torch.from_numpy(self.rng.random(len(batch)) < 0.5).to(device)
        batch.obs = self.mirror.observation(batch.obs, mask)
        batch.next_obs = self.mirror.observation(batch.next_obs, mask)
        batch.action = self.mirror.action(batch.action, mask)
        return batch
