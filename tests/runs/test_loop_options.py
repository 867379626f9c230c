"""Loop options of issue 10: a wall-clock limit, and mirrored replay on the coverage world."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.runs.config import RunConfig
from lirl.runs.errors import RunDirError
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import train
from tests.learners.test_learning import empty_room
from tests.runs.test_training import tiny


def test_max_seconds_stops_the_loop_long_before_total_steps(tmp_path: Path) -> None:
    run = train(tiny("sac", total_steps=10**9, max_seconds=0.5, checkpoint_every=10**9), tmp_path)
    assert 0 < run.state.step < 10**9
    assert run.last_checkpoint is not None  # the limit ends a run like its last step does


def test_max_seconds_must_be_positive() -> None:
    with pytest.raises(ValueError, match="max_seconds"):
        RunConfig(max_seconds=0.0)
    with pytest.raises(ValueError, match="total_seconds"):
        RunConfig(total_seconds=-1.0)


def test_total_seconds_is_the_runs_budget_over_its_resumes(tmp_path: Path) -> None:
    """A run that spent its budget is not resumed with it; a larger one trains on."""
    config = tiny("sac", total_steps=10**9, total_seconds=0.5, checkpoint_every=10**9)
    first = train(config, tmp_path)
    assert 0 < first.state.step < 10**9 and first.state.elapsed() >= 0.5
    with pytest.raises(RunDirError, match="nothing to train; resume it with a larger total_s"):
        train(config, tmp_path, resume=True)
    second = train(replace(config, total_seconds=1.0), tmp_path, resume=True)
    assert second.state.step > first.state.step and second.state.elapsed() >= 1.0


def test_mirror_is_refused_on_a_world_without_the_mirror_symmetry(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="mirror needs the coverage world"):
        build_run(tiny("sac", mirror=True), tmp_path)


def test_sac_trains_with_mirrored_replay_on_a_room(tmp_path: Path) -> None:
    config = RunConfig(
        agent="sac", env_id="lirl/MapFile-v0", env_kwargs=empty_room(tmp_path), total_steps=80,
        n_envs=4, buffer_capacity=200, learning_starts=40, update_every=4, eval_episodes=0,
        checkpoint_every=80, progress=False, mirror=True,
        encoder=EncoderConfig(conv_channels=4, feature_dim=16, lidar_hidden=8),
        sac=SACConfig(batch_size=8, hidden=(16,)),
    )  # fmt: skip
    run = train(config, tmp_path / "run")
    assert run.mirror is not None and run.state.step == 80
    assert run.agent.updates == 11  # one per 4 env steps, from the step that reaches 40
    assert np.isfinite(run.last_metrics["loss/critic"])


def test_mean_action_envs_store_the_policys_mean_and_the_others_sample(tmp_path: Path) -> None:
    # No update ever runs (the batch outgrows the replay), so the stored actions can be
    # checked against the unchanged policy afterwards.
    config = tiny(
        "sac", n_envs=3, mean_action_envs=2, learning_starts=0, total_steps=30,
        sac=SACConfig(batch_size=64, hidden=(16,)), eval_episodes=0,
    )  # fmt: skip
    run = train(config, tmp_path)
    assert run.agent.updates == 0 and run.buffer is not None
    buffer = run.buffer
    steps = np.arange(int(buffer.filled[0]) - 1)  # the last slot's transition is pending
    for env in range(3):
        obs = {k: v[env, steps] for k, v in buffer.obs.items()}
        mean = run.agent.act(obs if buffer.is_dict else obs[""], deterministic=True)
        stored = buffer.action[env, steps]
        assert np.allclose(stored, mean, atol=1e-5) == (env < 2)


def test_mean_action_envs_must_fit_the_envs_and_an_off_policy_agent() -> None:
    with pytest.raises(ValueError, match="mean_action_envs must be an integer from 0 to n_envs"):
        tiny("sac", mean_action_envs=3)
    with pytest.raises(ValueError, match="ppo learns from its own samples"):
        tiny("ppo", mean_action_envs=1)
