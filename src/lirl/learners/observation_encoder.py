"""Observation encoders: one feature vector per observation, shared by every head.

The coverage world observes a stack of egocentric multi-scale maps (uint8,
``scales × 3`` channels) and a lidar scan (§3.1). :class:`MapLidarEncoder`
runs a scale-grouped CNN over the maps — each scale its own convolution group,
as in Jonnarth et al. (2024) — and an MLP over the lidar, and fuses both into
``feature_dim`` units. :class:`FlatEncoder` passes plain vector observations
through unchanged, so the same algorithms run on standard tasks (Pendulum-v1)
with exactly the networks the reference library uses there.

One encoder pass per batch is shared by actor and critics (SAC-AE, Yarats et
al. 2021; DrQ, Kostrikov et al. 2021): the critic loss trains the encoder, the
actor reads detached features. That, not faster kernels, is where the speed of
:mod:`lirl.learners.sac` comes from.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from lirl.learners.config import EncoderConfig
from lirl.world.config import STALL_CLOCK

Observation = torch.Tensor | dict[str, torch.Tensor]


class FlatEncoder(nn.Module):
    """Identity on a flat float observation: ``feature_dim`` equals the observation size."""

    def __init__(self, size: int) -> None:
        super().__init__()
        self.feature_dim = size

    def forward(self, obs: Observation) -> torch.Tensor:
        assert isinstance(obs, torch.Tensor)
        return obs.float().flatten(1)


def _conv_output_size(size: int, layers: int) -> int:
    size = (size - 2) // 2 + 1
    for _ in range(layers):
        size -= 2
    return size


class MapLidarEncoder(nn.Module):
    """Scale-grouped CNN over ``maps`` plus an MLP over ``lidar``, fused by one linear layer.

    ``maps`` arrives as uint8 and is scaled to [0, 1] here, so buffers and
    rollouts keep it as bytes. With ``groups = scales`` each scale has its own
    filters (a coarse map is not a blurred fine map: its cells mean larger
    areas), which also cuts the convolution cost by the number of scales.
    With ``stall_clock`` the world's stall clock (``observation.stall_clock``) is one more
    input of the lidar MLP, its last.
    """

    def __init__(
        self,
        map_shape: tuple[int, int, int],
        lidar_size: int,
        config: EncoderConfig,
        stall_clock: bool = False,
    ) -> None:
        super().__init__()
        self.stall_clock = stall_clock
        channels, height, width = map_shape
        if height != width:
            raise ValueError(f"maps must be square, got {height}×{width}")
        groups = channels // 3 if config.grouped and channels % 3 == 0 else 1
        out = config.conv_channels
        if out % groups:
            raise ValueError(
                f"encoder.conv_channels ({out}) must be a multiple of the {groups} scale groups"
            )
        side = _conv_output_size(height, config.conv_layers)
        if side < 1:
            raise ValueError(f"maps of side {height} are too small for {config.conv_layers} convs")
        # In-place ReLUs (none of their inputs is needed by a backward pass): no fresh
        # activation buffer per layer, which took a no-grad 350-row pass from 24 to 18 CPU
        # ms (docs/benchmarks.md, "LIRL speed"); the same values.
        layers: list[nn.Module] = [
            nn.Conv2d(channels, out, 2, stride=2, groups=groups),
            nn.ReLU(inplace=True),
        ]
        for _ in range(config.conv_layers):
            layers += [nn.Conv2d(out, out, 3, groups=groups), nn.ReLU(inplace=True)]
        layers.append(nn.Flatten())
        # channels-last is 3× faster for these small grouped convs on oneDNN (CPU);
        # see benchmarks/sac_speed.py.
        self.cnn = nn.Sequential(*layers)
        self.cnn.to(memory_format=torch.channels_last)  # type: ignore[call-overload]
        self.lidar = nn.Sequential(
            nn.Linear(lidar_size + int(stall_clock), config.lidar_hidden), nn.ReLU(inplace=True)
        )
        self.fuse = nn.Sequential(
            nn.Linear(out * side * side + config.lidar_hidden, config.feature_dim),
            nn.ReLU(inplace=True),
        )
        self.feature_dim = config.feature_dim

    def forward(self, obs: Observation) -> torch.Tensor:
        """Features of ``obs``; its maps as uint8 bytes, or as :func:`scale_maps` made them
        (float, so an encoder pair reading one batch converts it once)."""
        assert isinstance(obs, dict)
        maps = scale_maps(obs["maps"])
        vector = obs["lidar"].float()
        if self.stall_clock:
            vector = torch.cat([vector, obs[STALL_CLOCK].float()], dim=1)
        return self.fuse(torch.cat([self.cnn(maps), self.lidar(vector)], dim=1))


def scale_maps(maps: torch.Tensor) -> torch.Tensor:
    """uint8 maps → float in [0, 1], channels-last: the convolutions' input. Float maps
    are taken as already scaled (this function's output) and pass unchanged.

    Reordered while still bytes, then widened (the float keeps the layout): one
    float-sized pass fewer than widening first, the same values."""
    if maps.dtype != torch.uint8:
        return maps
    return maps.contiguous(memory_format=torch.channels_last).float().mul_(1.0 / 255.0)


def make_encoder(space: gym.Space[Any], config: EncoderConfig) -> MapLidarEncoder | FlatEncoder:
    """The encoder for an observation space: maps+lidar Dict, or a flat Box."""
    if isinstance(space, gym.spaces.Dict) and "maps" in space.spaces:
        maps = space.spaces["maps"]
        lidar = space.spaces.get("lidar")
        assert maps.shape is not None and len(maps.shape) == 3
        lidar_size = int(math.prod(lidar.shape)) if lidar is not None and lidar.shape else 0
        return MapLidarEncoder(
            (int(maps.shape[0]), int(maps.shape[1]), int(maps.shape[2])),
            lidar_size,
            config,
            stall_clock=STALL_CLOCK in space.spaces,
        )
    if isinstance(space, gym.spaces.Box) and space.shape is not None:
        return FlatEncoder(int(math.prod(space.shape)))
    raise ValueError(f"no encoder for observation space {space}")


def to_tensor(obs: Any, device: torch.device | None = None) -> Observation:
    """Numpy observation (batched) → tensors, keeping dtypes (uint8 maps stay bytes)."""
    if isinstance(obs, Mapping):
        return {k: torch.as_tensor(np.asarray(v), device=device) for k, v in obs.items()}
    return torch.as_tensor(np.asarray(obs), device=device)
