"""A new run started from trained weights (--init-from) holds exactly those weights,
and starts its own counters, replay and curriculum; weights that do not fit are refused."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from lirl.cli import build_parser
from lirl.commands.run_options import new_config
from lirl.runs.errors import CheckpointError
from lirl.runs.factory import make_agent
from lirl.runs.initial_weights import load_initial_weights
from lirl.runs.pretrained import load_pretrained, pretrained_run_config
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import train
from tests.learning_fixtures import SMALL_ENCODER, tiny_map_run, walled_room


def _same_tensors(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_a_run_started_from_a_checkpoint_holds_its_whole_agent(tmp_path: Path) -> None:
    world = walled_room(tmp_path)
    trained = train(tiny_map_run(world, total_steps=40, learning_starts=8), tmp_path / "old")
    assert trained.agent.updates > 0
    new = build_run(tiny_map_run(world, init_from=str(tmp_path / "old"), seed=3), tmp_path / "new")
    try:
        old_state, new_state = trained.agent.state_dict(), new.agent.state_dict()
        for part in ("online", "target", "actor"):
            assert _same_tensors(old_state[part], new_state[part]), part
        assert torch.equal(old_state["log_alpha"], new_state["log_alpha"])
        assert new.state.step == 0 and len(new.buffer) == 0
        assert new.config.init_from == str(tmp_path / "old")
    finally:
        new.release()
    fresh = build_run(tiny_map_run(world, seed=3), tmp_path / "fresh")
    fresh.release()
    assert not _same_tensors(old_state["actor"], fresh.agent.state_dict()["actor"])


def test_weights_of_another_shape_are_refused_and_leave_no_run(tmp_path: Path) -> None:
    world = walled_room(tmp_path)
    train(tiny_map_run(world, total_steps=10), tmp_path / "old")
    wider = replace(SMALL_ENCODER, feature_dim=32)
    config = tiny_map_run(world, init_from=str(tmp_path / "old"), encoder=wider)
    with pytest.raises(CheckpointError, match="does not fit"):
        build_run(config, tmp_path / "new")
    assert not (tmp_path / "new").exists()


def test_a_critic_of_another_function_is_refused_and_the_command_takes_the_sources(
    tmp_path: Path,
) -> None:
    # LayerNorm without affine parameters: the same state dict in either critic, so only
    # the saved setting tells them apart.
    world = walled_room(tmp_path)
    normed = tiny_map_run(world, total_steps=10)
    normed = replace(normed, sac=replace(normed.sac, critic_layer_norm=True))
    train(normed, tmp_path / "old")
    plain = tiny_map_run(world, init_from=str(tmp_path / "old"))
    with pytest.raises(CheckpointError, match="critic_layer_norm = True and this run has False"):
        build_run(plain, tmp_path / "new")
    assert not (tmp_path / "new").exists()
    argv = ["train", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    config = new_config(
        build_parser().parse_args([*argv, "--set", "init_from=" + str(tmp_path / "old")])
    )
    assert config.sac.critic_layer_norm
    assert not new_config(build_parser().parse_args(argv)).sac.critic_layer_norm


def test_a_shipped_model_gives_its_encoder_and_actor() -> None:
    config = pretrained_run_config("sac-rooms")
    shipped = load_pretrained("sac-rooms")
    space = shipped.observation_space
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    agent = make_agent(config, space, action_space)
    critic_before = {k: v.clone() for k, v in agent.critic.state_dict().items()}
    load_initial_weights(agent, replace(config, init_from="pretrained:sac-rooms"))
    assert _same_tensors(
        agent.policy_modules().state_dict(), shipped.agent.policy_modules().state_dict()
    )
    assert _same_tensors(agent.critic.state_dict(), critic_before)  # no critic ships


def test_the_critic_warm_up_holds_the_policy_and_alpha_while_the_critic_learns(
    tmp_path: Path,
) -> None:
    world = walled_room(tmp_path)
    train(tiny_map_run(world, total_steps=40, learning_starts=8), tmp_path / "old")
    start = build_run(tiny_map_run(world, init_from=str(tmp_path / "old")), tmp_path / "start")
    before = start.agent.state_dict()
    start.release()
    warm = tiny_map_run(world, init_from=str(tmp_path / "old"), learning_starts=8)
    held = train(replace(warm, total_steps=30, critic_warmup=100), tmp_path / "held")
    after = held.agent.state_dict()
    assert _same_tensors(before["actor"], after["actor"])
    assert torch.equal(before["log_alpha"], after["log_alpha"])
    encoder = {k: v for k, v in after["online"].items() if k.startswith("encoder.")}
    assert encoder and all(torch.equal(before["online"][k], v) for k, v in encoder.items())
    assert not _same_tensors(before["online"], after["online"])  # the critic heads learned
    moved = train(replace(warm, total_steps=30, critic_warmup=12), tmp_path / "moved")
    assert not _same_tensors(before["actor"], moved.agent.state_dict()["actor"])


def test_the_critic_warm_up_is_for_sac_alone(tmp_path: Path) -> None:
    world = walled_room(tmp_path)
    with pytest.raises(ValueError, match="critic warm-up holds a SAC actor"):
        replace(tiny_map_run(world), agent="ddpg", critic_warmup=10)


def test_initial_alpha_starts_a_shipped_policy_at_its_temperature_and_is_refused_elsewhere(
    tmp_path: Path,
) -> None:
    # A shipped model holds no α, so a fine-tune of it starts at the default 0.2 unless
    # told; a checkpoint brings its own α.
    world = walled_room(tmp_path)
    argv = ["train", "--map", str(world.map_path), "--meters-per-pixel", "0.075"]
    config = new_config(build_parser().parse_args([*argv, "--set", "sac.initial_alpha=0.02"]))
    run = build_run(config, tmp_path / "fresh")
    try:
        assert float(run.agent.alpha) == pytest.approx(0.02)
    finally:
        run.release()
    train(tiny_map_run(world, total_steps=10), tmp_path / "old")
    checkpoint = [
        *argv,
        "--set",
        "init_from=" + str(tmp_path / "old"),
        "--set",
        "sac.initial_alpha=0.02",
    ]
    with pytest.raises(ValueError, match="brings its own α"):
        new_config(build_parser().parse_args(checkpoint))


def test_a_shipped_model_fine_tuned_with_the_stall_clock_starts_as_the_model(
    tmp_path: Path,
) -> None:
    # The clock is a new input: it gets a zero weight, so the policy acts as shipped at
    # every clock value until training says what the clock is worth.
    from lirl.world.config import STALL_CLOCK

    config = pretrained_run_config("sac-rooms")
    shipped = load_pretrained("sac-rooms")
    space = shipped.observation_space
    assert isinstance(space, gym.spaces.Dict)
    clocked = gym.spaces.Dict({**space.spaces, STALL_CLOCK: gym.spaces.Box(0.0, 1.0, (1,))})
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    agent = make_agent(config, clocked, action_space)
    load_initial_weights(agent, replace(config, init_from="pretrained:sac-rooms"))
    obs = {k: torch.as_tensor(s.sample()[None]) for k, s in space.spaces.items()}
    expected = shipped.agent.act(obs, deterministic=True)
    for clock in (0.0, 0.5, 1.0):
        seen = {**obs, STALL_CLOCK: torch.tensor([[clock]])}
        # the same sums in another order: equal to float rounding
        np.testing.assert_allclose(agent.act(seen, deterministic=True), expected, atol=1e-5)


def test_a_lidar_of_another_size_is_still_refused_without_the_clock() -> None:
    # The zero column is for the clock alone: one more lidar beam is another sensor.
    config = pretrained_run_config("sac-rooms")
    space = load_pretrained("sac-rooms").observation_space
    assert isinstance(space, gym.spaces.Dict)
    beams = space.spaces["lidar"].shape[0]
    wider = gym.spaces.Dict({**space.spaces, "lidar": gym.spaces.Box(0.0, 1.0, (beams + 1,))})
    action_space = gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
    agent = make_agent(config, wider, action_space)
    with pytest.raises(CheckpointError, match="does not fit"):
        load_initial_weights(agent, replace(config, init_from="pretrained:sac-rooms"))
