"""SAC's losses are the formulas of §3.5, its targets a Polyak average, α moves the right way."""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from torch import nn

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.learners.divergence import DivergenceError
from lirl.learners.networks import polyak_update, squashed_gaussian_log_prob
from lirl.learners.observation_encoder import MapLidarEncoder
from lirl.learners.sac import SAC
from lirl.learners.sac_targets import TargetInputs, paper_target, twin_q_target, value_target
from tests.learning_fixtures import flat_batch

BOX = gym.spaces.Box(-1, 1, (3,), np.float32)


def make_sac(**overrides: object) -> SAC:
    return SAC(BOX, 2, SACConfig(hidden=(8,), **overrides))  # type: ignore[arg-type]


def test_losses_equal_their_formulas_on_a_hand_checked_batch() -> None:
    sac = make_sac()
    batch = flat_batch()
    torch.manual_seed(1)
    total, parts = sac.losses(batch)
    # Recompute by the §3.5 formulas, replaying the same random draws.
    torch.manual_seed(1)
    alpha = sac.alpha
    with torch.no_grad():
        a2, logp2 = sac.actor(batch.next_obs)
        q_next = sac.target_critic(batch.next_obs, a2).min(0).values
        y = batch.reward + 0.99 * (1 - batch.terminated) * (q_next - alpha * logp2)
        q = sac.critic(batch.obs, batch.action)
        a, logp = sac.actor(batch.obs)
        q_pi = sac.critic(batch.obs, a).min(0).values
    critic = ((q[0] - y) ** 2).mean() + ((q[1] - y) ** 2).mean()
    actor = (alpha * logp - q_pi).mean()
    value = ((sac.value(batch.obs) - (q_pi - alpha * logp)) ** 2).mean()
    alpha_loss = (-alpha * (logp + sac.target_entropy)).mean()
    assert parts["loss/critic"].item() == pytest.approx(critic.item(), rel=1e-5)
    assert parts["loss/actor"].item() == pytest.approx(actor.item(), rel=1e-5)
    assert parts["loss/value"].item() == pytest.approx(value.item(), rel=1e-5)
    assert parts["loss/alpha"].item() == pytest.approx(alpha_loss.item(), rel=1e-5)
    assert total.item() == pytest.approx((critic + actor + value + alpha_loss).item(), rel=1e-5)


def test_actor_loss_does_not_move_the_critic() -> None:
    sac = make_sac()
    _, parts = sac.losses(flat_batch())
    sac.optimizer.zero_grad()
    torch.manual_seed(2)
    detached = flat_batch().obs
    a, logp = sac.actor(detached)
    (sac.alpha * logp - sac.critic(detached, a, frozen=True).min(0).values).mean().backward()
    assert all(p.grad is None for p in sac.critic.parameters())
    assert all(p.grad is not None for p in sac.actor.parameters())


def test_terminal_transitions_do_not_bootstrap() -> None:
    sac = make_sac()
    batch = flat_batch()
    inputs = TargetInputs(
        batch, batch.next_obs, sac.actor, sac.target_critic, sac.value, sac.target_value,
        sac.alpha, 0.99,
    )  # fmt: skip
    for fn in (twin_q_target, value_target, paper_target):
        y = fn(inputs)
        terminal = batch.terminated.bool()
        assert torch.allclose(y[terminal], batch.reward[terminal])


def test_value_target_is_r_plus_gamma_target_v() -> None:
    sac = make_sac()
    batch = flat_batch()
    inputs = TargetInputs(
        batch, batch.next_obs, sac.actor, sac.target_critic, sac.value, sac.target_value,
        sac.alpha, 0.9,
    )  # fmt: skip
    expected = batch.reward + 0.9 * (1 - batch.terminated) * sac.target_value(batch.next_obs)
    assert torch.allclose(value_target(inputs), expected)


def test_target_update_is_the_polyak_average() -> None:
    online = torch.nn.Linear(3, 2)
    target = copy.deepcopy(online)
    with torch.no_grad():
        for p in online.parameters():
            p.add_(1.0)
    before = [p.clone() for p in target.parameters()]
    polyak_update(target, online, 0.1)
    for t, b, o in zip(target.parameters(), before, online.parameters(), strict=True):
        assert torch.allclose(t, 0.9 * b + 0.1 * o)


def test_update_moves_targets_by_tau() -> None:
    sac = make_sac(tau=0.5)
    before = [p.clone() for p in sac.target.parameters()]
    sac.update(flat_batch(8))
    for t, b, o in zip(sac.target.parameters(), before, sac.online.parameters(), strict=True):
        assert torch.allclose(t, 0.5 * b + 0.5 * o, atol=1e-6)


@pytest.mark.parametrize(("shift", "direction"), [(+3.0, -1), (-3.0, +1)])
def test_temperature_moves_towards_the_target_entropy(shift: float, direction: int) -> None:
    """Policy entropy above H_target (shift = +3) → α falls; below → α rises."""
    sac = make_sac()
    batch = flat_batch(16)
    with torch.no_grad():
        _, logp = sac.actor(batch.obs)
    # Place the target so that −log π is `shift` nats above (or below) it.
    sac.target_entropy = float(-logp.mean()) - shift
    before = sac.alpha.item()
    sac.update(batch)
    assert math.copysign(1, sac.alpha.item() - before) == direction


def test_tanh_gaussian_log_prob_matches_change_of_variables() -> None:
    torch.manual_seed(3)
    mean, log_std = torch.randn(5, 2), torch.randn(5, 2) * 0.3
    noise = torch.randn(5, 2)
    u = mean + noise * log_std.exp()
    normal = torch.distributions.Normal(mean, log_std.exp())
    expected = (normal.log_prob(u) - torch.log(1 - torch.tanh(u) ** 2)).sum(-1)
    assert torch.allclose(squashed_gaussian_log_prob(u, noise, log_std), expected, atol=1e-5)


def test_nan_loss_raises_and_leaves_the_networks_unchanged() -> None:
    sac = make_sac()
    batch = flat_batch()
    batch.reward[0] = float("nan")
    before = [p.clone() for p in sac.online.parameters()]
    with pytest.raises(DivergenceError, match="SAC loss is nan"):
        sac.update(batch)
    assert all(torch.equal(a, b) for a, b in zip(before, sac.online.parameters(), strict=True))


def test_a_custom_target_fn_replaces_the_bootstrap() -> None:
    sac = make_sac()
    batch = flat_batch()
    _, parts = sac.losses(batch, target_fn=lambda x: torch.zeros_like(x.batch.reward))
    q = sac.critic(batch.obs, batch.action)
    assert parts["loss/critic"].item() == pytest.approx((q**2).mean(1).sum().item(), rel=1e-5)


def test_the_encoders_in_place_activations_give_plain_relus_features_and_gradients() -> None:
    torch.manual_seed(0)
    encoder = MapLidarEncoder((12, 16, 16), 8, EncoderConfig())
    plain = copy.deepcopy(encoder)
    for module in plain.modules():
        if isinstance(module, nn.ReLU):
            module.inplace = False
    obs = {
        "maps": torch.randint(0, 256, (4, 12, 16, 16), dtype=torch.uint8),
        "lidar": torch.rand(4, 8),
    }
    for net in (encoder, plain):
        net(obs).pow(2).sum().backward()
    assert torch.equal(encoder(obs), plain(obs))
    for a, b in zip(encoder.parameters(), plain.parameters(), strict=True):
        assert a.grad is not None and b.grad is not None and torch.equal(a.grad, b.grad)
