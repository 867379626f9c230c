"""The stall clock (world.observation.stall_clock) as the learners see it: one more input of
the lidar MLP, left alone by the mirror, refused where LIM would imagine it away."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.learners.config import EncoderConfig
from lirl.learners.lirl.config import LirlConfig
from lirl.learners.mirror_symmetry import Mirror
from lirl.learners.observation_encoder import make_encoder
from lirl.runs.config import RunConfig
from lirl.runs.factory import make_agent
from lirl.world.config import STALL_CLOCK, ObservationConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config

SMALL = EncoderConfig(conv_channels=12, conv_layers=1, lidar_hidden=16, feature_dim=16)


def clocked_env() -> CoverageEnv:
    office = scenario_config("office")
    return CoverageEnv(replace(office, observation=ObservationConfig(stall_clock=60.0)))


def batch_of(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.from_numpy(np.asarray(v)[None]) for k, v in obs.items()}


def test_the_encoder_reads_the_clock_after_the_lidar() -> None:
    env = clocked_env()
    encoder = make_encoder(env.observation_space, SMALL)
    beams = env.config.lidar.observed_beams
    assert encoder.lidar[0].in_features == beams + 1
    obs = batch_of(env.reset(seed=0)[0])
    with torch.no_grad():
        at_zero = encoder(obs)
        later = encoder({**obs, STALL_CLOCK: torch.ones(1, 1)})
    assert not torch.equal(at_zero, later)


def test_the_mirror_leaves_the_clock_as_it_is() -> None:
    env = clocked_env()
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs = env.step(np.zeros(2, dtype=np.float32))[0]
    mirrored = Mirror(env.config).observation(batch_of(obs), torch.ones(1, dtype=torch.bool))
    assert float(mirrored[STALL_CLOCK][0, 0]) == pytest.approx(float(obs[STALL_CLOCK][0]))
    assert float(obs[STALL_CLOCK][0]) > 0.0


@pytest.mark.parametrize(
    "agent, parts", [("lirl", LirlConfig()), ("mb-i", LirlConfig(maer=False, mspl=False))]
)
def test_lim_is_refused_with_the_clock_it_cannot_imagine(agent: str, parts: LirlConfig) -> None:
    env = clocked_env()
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    with_lim = RunConfig(agent=agent, env_id="lirl/Office-v0", encoder=SMALL, lirl=parts)
    with pytest.raises(ValueError, match="LIM's imagined observations have no stall clock"):
        make_agent(with_lim, env.observation_space, action_space)
    sac = make_agent(replace(with_lim, agent="sac"), env.observation_space, action_space)
    assert sac.act(batch_of(env.reset(seed=0)[0]), deterministic=True).shape == (1, 2)
