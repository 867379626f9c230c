"""DAgger stores the oracle's label at the learner's own states and fits the actor to it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lirl.agents.checkpoint import latest_checkpoint, load_checkpoint
from lirl.agents.config import DaggerConfig, EncoderConfig, RunConfig, SACConfig
from lirl.agents.dagger import _rollout, run_dagger
from lirl.agents.replay import ReplayBuffer
from lirl.agents.sac import SAC
from lirl.agents.training import train
from lirl.cli import main
from lirl.evaluation import controllers
from lirl.world.config import EnvConfig
from lirl.world.env import CoverageEnv

LABEL = np.array([0.6, -0.4], dtype=np.float32)
SMALL = EncoderConfig(conv_channels=12, conv_layers=1, lidar_hidden=16, feature_dim=16)


class ConstantExpert:
    def reset(self, env: object) -> None:
        del env

    def act(self, obs: object, info: object) -> np.ndarray:
        return LABEL


def _room(tmp_path: Path) -> EnvConfig:
    grid = np.zeros((48, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(tmp_path / "room.npy", grid)
    return EnvConfig.from_map_file(tmp_path / "room.npy", 0.075)


def _agent(env: CoverageEnv) -> SAC:
    return SAC(env.observation_space, 2, SACConfig(hidden=(16,)), SMALL)


def test_the_learner_drives_but_every_state_gets_the_expert_label(tmp_path: Path) -> None:
    env = CoverageEnv(_room(tmp_path))
    agent = _agent(env)
    labels = ReplayBuffer(env.observation_space, 2, 1_000, n_envs=1)
    config = DaggerConfig(max_episode_steps=60)
    rng = np.random.default_rng(0)
    _, steps = _rollout(agent, ConstantExpert(), env, labels, 0.0, 3, rng, config)
    assert steps == 60
    np.testing.assert_array_equal(labels.action[0, :60], np.tile(LABEL, (60, 1)))
    # The path is the learner's: replaying its own actions from the same seed retraces it.
    replay = CoverageEnv(_room(tmp_path))
    obs, _ = replay.reset(seed=3)
    for t in range(60):
        np.testing.assert_array_equal(obs["maps"], labels.obs["maps"][0, t])
        obs, *_ = replay.step(agent.act({k: v[None] for k, v in obs.items()}, True)[0])


def test_the_actor_is_fitted_to_the_labels(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(controllers.PLANNERS, "constant", lambda seed: ConstantExpert())
    env = CoverageEnv(_room(tmp_path))
    agent = _agent(env)
    reports: list[dict[str, float]] = []
    config = DaggerConfig(
        expert="constant",
        iterations=2,
        episodes_per_iteration=1,
        updates_per_iteration=150,
        batch_size=32,
        max_episode_steps=40,
        learning_rate=3e-3,
    )
    steps = run_dagger(agent, env, config, np.random.default_rng(0), lambda m, s: reports.append(m))
    assert steps == 80
    assert [r["expert_share"] for r in reports] == [1.0, 0.5]
    obs, _ = env.reset(seed=9)
    action = agent.act({k: v[None] for k, v in obs.items()}, deterministic=True)[0]
    np.testing.assert_allclose(action, LABEL, atol=0.1)


def test_the_warm_start_runs_once_and_is_checkpointed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    world = _room(tmp_path)
    config = RunConfig(
        agent="sac",
        env_id="lirl/MapFile-v0",
        env_kwargs={"map_path": world.map_path, "meters_per_pixel": 0.075},
        total_steps=20,
        n_envs=1,
        buffer_capacity=100,
        learning_starts=100,
        eval_episodes=0,
        progress=False,
        encoder=SMALL,
        sac=SACConfig(batch_size=8, hidden=(16,)),
        warm_start=DaggerConfig(
            iterations=1, episodes_per_iteration=1, updates_per_iteration=5, max_episode_steps=30
        ),
    )
    run = train(config, tmp_path / "run")
    assert run.state.warm_steps == 30
    saved, _ = load_checkpoint(latest_checkpoint(tmp_path / "run"))
    assert saved["run"]["warm_steps"] == 30
    from dataclasses import replace

    resumed = train(replace(config, total_steps=30), tmp_path / "run", resume=True)
    assert resumed.state.warm_steps == 30 and resumed.state.step == 30
    assert main(["train", "--agent", "ppo", "--dagger", "ba-star", "--steps", "5"]) == 2
    assert "use it with sac, not ppo" in capsys.readouterr().err
