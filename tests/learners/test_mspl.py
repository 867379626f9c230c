"""MSPL: windows stop at episode ends, G^(n) is the hand sum, n_t minimises |δ| + λU(n − 1)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.learners.config import SACConfig
from lirl.learners.lirl.config import LirlConfig
from lirl.learners.lirl.mspl import AdaptiveNStep, n_step_returns, select_n
from lirl.learners.replay import ReplayBuffer
from lirl.learners.replay_windows import gather_window, window_lengths
from lirl.learners.sac import SAC
from lirl.learners.sac_targets import TargetInputs, value_target

BOX = gym.spaces.Box(-100, 100, (1,), np.float32)
GAMMA = 0.9


def episode_buffer() -> ReplayBuffer:
    """One env; obs value t (final obs 100 + t), reward t, episodes of 4 then 6 steps.

    The first episode terminates, the second is truncated; 3 steps of a third follow.
    """
    buffer = ReplayBuffer(BOX, 1, capacity=40)
    t = 0
    for length, terminal in ((4, True), (6, False), (3, False)):
        for k in range(length):
            end = k == length - 1 and length != 3
            nxt = 100.0 + t if end else t + 1.0
            buffer.add(
                np.array([[t]], np.float32), np.zeros((1, 1), np.float32), np.array([float(t)]),
                np.array([[nxt]], np.float32), np.array([end and terminal]), np.array([end]),
            )  # fmt: skip
            t += 1
    return buffer


def hand_return(rewards: list[float], bootstrap: float | None, gamma: float = GAMMA) -> float:
    g = sum(gamma**k * r for k, r in enumerate(rewards))
    return g if bootstrap is None else g + gamma ** len(rewards) * bootstrap


def test_windows_stop_at_episode_ends_and_at_the_ring_head() -> None:
    buffer = episode_buffer()
    # Slots: episode 1 in 0..3 (final obs in 4), episode 2 in 5..10 (final in 11), 12..14.
    slot = np.array([0, 2, 3, 5, 8, 12, 14])
    lengths = window_lengths(buffer, np.zeros(7, np.int64), slot, 5)
    assert lengths.tolist() == [4, 2, 1, 5, 3, 3, 1]


def test_a_window_holds_each_observation_it_needs_once() -> None:
    buffer = episode_buffer()
    slot = np.array([0, 1, 2, 5, 6, 6])  # overlapping windows, one slot drawn twice
    window = gather_window(buffer, np.zeros(6, np.int64), slot, 5, torch.device("cpu"))
    assert isinstance(window.obs, torch.Tensor)
    stored = window.obs[:, 0].tolist()
    assert len(stored) == len(set(stored))
    for row, (start, length) in enumerate(zip(slot, window.length.tolist(), strict=True)):
        for k in range(6):
            at = int(window.index[row, k])
            if k <= 1 or k > length:  # o_t, o_{t+1}: the batch's obs, next_obs; past L: unread
                assert at == -1
            else:
                assert stored[at] == buffer.obs[""][0, start + k, 0]
    # 18 needed entries (o_t and o_{t+1} aside) over episode 1's slots 2..4 (final obs in 4)
    # and episode 2's 7..11: 8 distinct observations, each encoded once.
    assert int((window.index >= 0).sum()) == 18 and len(stored) == 8


def test_values_from_the_distinct_observations_equal_encoding_every_step() -> None:
    torch.manual_seed(0)
    buffer = episode_buffer()
    sac = SAC(BOX, 1, SACConfig(hidden=(8,), gamma=GAMMA, q_target="value"))
    target = AdaptiveNStep(LirlConfig(horizon=5), 1, 40, lambda x, f: x.target_value(f))
    slot = np.array([0, 1, 5, 6, 7, 12])
    x = inputs_for(sac, buffer, slot)
    with torch.no_grad():
        x.next_features = sac.target_encoder(x.batch.next_obs)
        values = target.step_values(x, x.batch.window)  # type: ignore[arg-type]
        for row, start in enumerate(slot.tolist()):
            length = int(x.batch.window.length[row])  # type: ignore[union-attr]
            steps = torch.from_numpy(buffer.obs[""][0, start + 1 : start + length + 1])
            plain = sac.target_value(sac.target_encoder(steps))
            assert torch.allclose(values[row, :length], plain, atol=1e-6)
        # V(s_t): the online V on the online features of o_t, not the target networks'.
        sac.value.net[-1].bias.add_(1.0)  # online and target apart, as after updates
        online = sac.value(sac.encoder(x.batch.obs))
        assert torch.equal(target.state_value(x, len(slot)), online)
        assert not torch.allclose(online, sac.target_value(sac.target_encoder(x.batch.obs)))


def make_target(**overrides: object) -> tuple[AdaptiveNStep, SAC]:
    config = LirlConfig(horizon=5, **overrides)  # type: ignore[arg-type]
    sac = SAC(BOX, 1, SACConfig(hidden=(4,), gamma=GAMMA, q_target="value"))
    # b(s) = obs value: V̄ and V := identity on the flat encoder's one feature.
    with torch.no_grad():
        for head in (sac.value, sac.target_value):
            for layer in head.net:
                if isinstance(layer, torch.nn.Linear):
                    layer.weight.zero_()
                    layer.bias.zero_()
            head.net[0].weight[0, 0] = 1.0
            head.net[-1].weight[0, 0] = 1.0
    return AdaptiveNStep(config, 1, 40, lambda x, f: x.target_value(f)), sac


def inputs_for(sac: SAC, buffer: ReplayBuffer, slot: np.ndarray, horizon: int = 5) -> TargetInputs:
    env = np.zeros(len(slot), np.int64)
    batch = buffer.gather(env, slot, torch.device("cpu"))
    batch.window = gather_window(buffer, env, slot, horizon, torch.device("cpu"))
    return TargetInputs(
        batch, batch.next_obs, sac.actor, sac.target_critic, sac.value, sac.target_value,
        sac.alpha, GAMMA, target_encoder=sac.target_encoder,
        features=sac.encoder(batch.obs).detach(), critic=sac.critic,
    )  # fmt: skip


@pytest.mark.parametrize("fixed", [1, 2, 3, 5])
def test_n_step_returns_equal_the_hand_sum_across_episode_ends(fixed: int) -> None:
    buffer = episode_buffer()
    target, sac = make_target(fixed_n=fixed)
    slot = np.array([0, 2, 3, 5, 8])
    y = target(inputs_for(sac, buffer, slot)).tolist()
    # Episode 1 (t = 0..3) terminates at t = 3: no bootstrap from its final obs.
    # Episode 2 (t = 4..9) is truncated: bootstrap from its final obs 100 + 9.
    want = {
        0: hand_return([0, 1, 2, 3][:fixed], None if fixed >= 4 else fixed),
        2: hand_return([2, 3][:fixed], None if fixed >= 2 else 3),
        3: hand_return([3], None),
        5: hand_return([4, 5, 6, 7, 8][:fixed], 4 + fixed),
        8: hand_return([7, 8, 9][:fixed], 109.0 if fixed >= 3 else 7 + fixed),
    }
    assert y == pytest.approx([want[s] for s in slot.tolist()], rel=1e-6)


def test_n_equal_one_is_the_one_step_sac_target() -> None:
    buffer = episode_buffer()
    target, sac = make_target(fixed_n=1)
    x = inputs_for(sac, buffer, np.array([0, 3, 5, 9, 12]))
    assert torch.allclose(target(x), value_target(x))


def test_the_selected_n_is_the_argmin_in_a_constructed_case() -> None:
    delta = torch.tensor([[3.0, 1.0, 0.5, 2.0], [0.2, 0.15, 0.05, 0.0], [1.0, 1.0, 1.0, 1.0]])
    u = torch.tensor([1.0, 1.0, 1.0])
    length = torch.tensor([4, 4, 4])
    # λ = 0: plain argmin |δ|; the third row ties everywhere and takes the shortest n.
    assert select_n(delta, u, 0.0, length).tolist() == [2, 3, 0]
    # λ = 0.1: scores row 0 → 3, 1.1, 0.7, 2.3; row 1 → 0.2, 0.25, 0.25, 0.3.
    assert select_n(delta, u, 0.1, length).tolist() == [2, 0, 0]
    # n past the episode's end is never chosen.
    assert select_n(delta, u, 0.0, torch.tensor([2, 1, 4])).tolist() == [1, 0, 0]


def test_the_chosen_n_shortens_as_lambda_grows() -> None:
    g = torch.Generator().manual_seed(0)
    delta = torch.randn(500, 5, generator=g)
    u = torch.rand(500, generator=g) + 0.1
    length = torch.randint(1, 6, (500,), generator=g)
    chosen = [select_n(delta, u, lam, length) for lam in (0.0, 0.1, 0.3, 1.0, 3.0, 100.0)]
    for shorter, longer in zip(chosen[1:], chosen[:-1], strict=True):
        assert torch.all(shorter <= longer)
    assert chosen[0].float().mean() > 1.0 and torch.all(chosen[-1] == 0)


def test_uncertainty_is_an_average_of_one_step_errors_kept_per_experience() -> None:
    buffer = episode_buffer()
    target, sac = make_target()
    x = inputs_for(sac, buffer, np.array([5]))
    # δ^(1) at t = 4: r + γ V(s_5) − V(s_4) = 4 + 0.9·5 − 4 = 4.5.
    target(x)
    assert target.uncertainty[0, 5] == pytest.approx(0.45)
    target(x)
    assert target.uncertainty[0, 5] == pytest.approx(0.9 * 0.45 + 0.45)
    assert target.stats["mspl/uncertainty_mean"] == pytest.approx(0.855)
    target.forget(np.array([5]))
    assert target.uncertainty[0, 5] == 0.0


def test_n_step_returns_of_a_terminating_row() -> None:
    reward = torch.tensor([[1.0, 2.0, 3.0]])
    terminated = torch.tensor([[0.0, 1.0, 0.0]])
    bootstrap = torch.tensor([[10.0, 20.0, 30.0]])
    g = n_step_returns(reward, terminated, bootstrap, 0.5)
    assert g[0, :2].tolist() == pytest.approx([1 + 0.5 * 10, 1 + 0.5 * 2])
