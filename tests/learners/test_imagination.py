"""Imagined transitions fill exactly the share of a batch asked for (paper §3.3)."""

from __future__ import annotations

import io
import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.lirl.config import LIMConfig
from lirl.learners.lirl.lim_imagination import (
    Imagination,
    imagined_count,
    is_imagined,
    sac_policy,
)
from lirl.learners.lirl.lim_world_model import IMAGINED, WorldModel
from lirl.learners.sac import SAC
from tests.learning_fixtures import MAP_SPACE

SMALL = LIMConfig(latent_dim=8, hidden_dim=32, feature_dim=32, decoder_channels=4, start_pool=16)


def map_obs(n: int, seed: int) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {
        "maps": torch.randint(0, 256, (n, 12, 16, 16), dtype=torch.uint8, generator=g),
        "lidar": torch.rand(n, 8, generator=g),
    }


@pytest.fixture
def imagination() -> Imagination:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    out = Imagination(model, np.random.default_rng(0))
    out.refresh(map_obs(SMALL.start_pool, 2), env_step=0)
    return out


def policy() -> object:
    agent = SAC(
        MAP_SPACE, 2, SACConfig(hidden=(16,)), EncoderConfig(conv_channels=12, feature_dim=16)
    )
    return sac_policy(agent)


@pytest.mark.parametrize("size", [1, 7, 64, 128, 256])
@pytest.mark.parametrize("share", [0.0, 0.3, 0.5])
def test_the_imagined_share_of_a_batch_rounds_to_the_nearest_row(size: int, share: float) -> None:
    # The agent's sampler fills this many rows of each batch with imagination
    # (tests/learners/test_lirl.py holds it to that on whole batches).
    assert imagined_count(size, share) == round(share * size + 1e-9)  # 0.3 · 128 = 38.4 → 38


def test_an_imagined_share_of_the_whole_batch_is_refused() -> None:
    with pytest.raises(ValueError, match="share"):
        imagined_count(10, 1.0)


def test_terminations_cut_rollouts_yet_the_count_is_exact_from_one_rollout(
    imagination: Imagination,
) -> None:
    with torch.no_grad():
        imagination.world_model.nets.termination[-1].bias.fill_(50.0)
    acting = policy()
    rows: list[int] = []

    def counted(obs: dict[str, torch.Tensor]) -> torch.Tensor:
        rows.append(len(obs["lidar"]))
        return acting(obs)  # type: ignore[operator]

    batch = imagination.transitions(counted, 11)
    assert len(batch) == 11 and torch.all(batch.terminated == 1)
    assert np.all(batch.env_index == IMAGINED)
    # Every step ended its trajectory, yet one batched rollout of ⌈11 / 5⌉ rows sufficed,
    # and each row after the first step began again from a real starting observation.
    assert rows == [3] * 5
    assert isinstance(batch.obs, dict) and imagination.start_obs is not None
    pool = imagination.start_obs["maps"].flatten(1)
    starts = batch.obs["maps"].flatten(1)
    assert all(bool((pool == row).all(1).any()) for row in starts)


def test_starting_latents_are_refreshed_every_tau_update_env_steps() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    imagination = Imagination(model, np.random.default_rng(0))
    fetched: list[int] = []

    def real(step: int) -> dict[str, torch.Tensor]:
        fetched.append(step)
        return map_obs(4, step)

    for step in range(0, 42, 2):  # two envs: the step counter moves by 2
        imagination.maybe_refresh(step, lambda s=step: real(s))
    assert fetched == [0, 10, 20, 30, 40]
    with pytest.raises(RuntimeError, match="call refresh first"):
        Imagination(model, np.random.default_rng(0)).transitions(lambda o: o["lidar"][:, :2], 1)


def test_imagination_state_round_trips(imagination: Imagination) -> None:
    saved = io.BytesIO()
    torch.save(imagination.state_dict(), saved)
    saved.seek(0)
    other = Imagination(imagination.world_model, np.random.default_rng(0))
    other.load_state_dict(torch.load(saved, weights_only=True))
    assert other.refreshed_at == 0 and not other.due(9) and other.due(10)
    assert other.start_mean is not None and imagination.start_mean is not None
    assert torch.equal(other.start_mean, imagination.start_mean)
    torch.manual_seed(3)
    a = imagination.transitions(lambda o: torch.zeros(len(o["lidar"]), 2), 5)
    torch.manual_seed(3)
    b = other.transitions(lambda o: torch.zeros(len(o["lidar"]), 2), 5)
    assert isinstance(a.next_obs, dict) and isinstance(b.next_obs, dict)
    assert torch.equal(a.next_obs["maps"], b.next_obs["maps"])


def test_the_model_buffer_rolls_every_k_th_draw_and_uses_each_transition_once() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    imagination = Imagination(model, np.random.default_rng(0), replace(SMALL, rollout_every=4))
    acting = policy()
    rolled: list[int] = []

    def counted(obs: dict[str, torch.Tensor]) -> torch.Tensor:
        rolled.append(len(obs["lidar"]))
        return acting(obs)  # type: ignore[operator]

    fetched: list[int] = []

    def real(step: int) -> dict[str, torch.Tensor]:
        fetched.append(step)
        return map_obs(SMALL.start_pool, step)

    n = imagined_count(128, 0.3)
    draws = [imagination.draw(counted, n, 2 * i, lambda i=i: real(2 * i)) for i in range(9)]
    assert all(len(b) == n and np.all(is_imagined(b)) for b in draws)  # the exact share
    # One rollout of 4·n transitions (⌈4n / T⌉ rows, T steps) per four draws: draws 0, 4, 8
    # (env steps 0, 8, 16). Each rollout starts from latents at most τ_update = 10 env
    # steps old: step 8 keeps step 0's starts, step 16 refreshes them.
    assert rolled == [math.ceil(4 * n / SMALL.horizon)] * SMALL.horizon * 3
    assert fetched == [0, 16]
    # No transition of a rollout is handed out twice.
    first = torch.cat([b.reward for b in draws[:4]])
    assert len(torch.unique(first)) == 4 * n


def test_the_model_buffer_survives_a_checkpoint() -> None:
    model = WorldModel(MAP_SPACE, 2, SMALL)
    config = replace(SMALL, rollout_every=3)
    imagination = Imagination(model, np.random.default_rng(0), config)
    imagination.draw(policy(), 5, 0, lambda: map_obs(SMALL.start_pool, 0))  # 10 rows left
    saved = io.BytesIO()
    torch.save(imagination.state_dict(), saved)
    saved.seek(0)
    other = Imagination(model, np.random.default_rng(0), config)
    other.load_state_dict(torch.load(saved, weights_only=True))
    never = lambda o: pytest.fail("a draw from a full model buffer must not roll")  # noqa: E731
    a, b = imagination.draw(never, 5, 2, map_obs), other.draw(never, 5, 2, map_obs)  # type: ignore[arg-type]
    assert torch.equal(a.reward, b.reward) and np.all(is_imagined(b))
    assert isinstance(a.next_obs, dict) and isinstance(b.next_obs, dict)
    assert torch.equal(a.next_obs["maps"], b.next_obs["maps"])
    state = imagination.state_dict()
    state.pop("pool")  # a checkpoint written before the model buffer
    other.load_state_dict(state)
    assert other.pool is None
