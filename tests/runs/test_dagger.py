"""DAgger stores the oracle's label at the learner's own states and fits the actor to it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import main
from lirl.learners.config import SACConfig
from lirl.learners.replay import ReplayBuffer
from lirl.learners.sac import SAC
from lirl.planners import registry
from lirl.runs.checkpoint import latest_checkpoint, load_checkpoint
from lirl.runs.config import DaggerConfig
from lirl.runs.dagger import run_dagger
from lirl.runs.prior_data import label_episode
from lirl.runs.training_loop import train
from lirl.world.env import CoverageEnv
from tests.learning_fixtures import SMALL_ENCODER, tiny_map_run, walled_room

LABEL = np.array([0.6, -0.4], dtype=np.float32)


class ConstantExpert:
    def reset(self, env: object) -> None:
        del env

    def act(self, obs: object, info: object) -> np.ndarray:
        return LABEL


def _agent(env: CoverageEnv) -> SAC:
    return SAC(env.observation_space, 2, SACConfig(hidden=(16,)), SMALL_ENCODER)


def test_the_learner_drives_but_every_state_gets_the_expert_label(tmp_path: Path) -> None:
    env = CoverageEnv(walled_room(tmp_path))
    agent = _agent(env)
    labels = ReplayBuffer(env.observation_space, 2, 1_000, n_envs=1)

    def learner(obs: dict[str, np.ndarray], label: np.ndarray) -> np.ndarray:
        return agent.act({k: v[None] for k, v in obs.items()}, deterministic=True)[0]

    _, steps = label_episode(env, ConstantExpert(), labels, 3, learner, max_steps=60)
    assert steps == 60
    np.testing.assert_array_equal(labels.action[0, :60], np.tile(LABEL, (60, 1)))
    # The path is the learner's: replaying its own actions from the same seed retraces it.
    replay = CoverageEnv(walled_room(tmp_path))
    obs, _ = replay.reset(seed=3)
    for t in range(60):
        np.testing.assert_array_equal(obs["maps"], labels.obs["maps"][0, t])
        obs, *_ = replay.step(agent.act({k: v[None] for k, v in obs.items()}, True)[0])


def test_the_actor_is_fitted_to_the_labels(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(registry.PLANNERS, "constant", lambda seed: ConstantExpert())
    env = CoverageEnv(walled_room(tmp_path))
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
    config = tiny_map_run(
        walled_room(tmp_path),
        warm_start=DaggerConfig(
            iterations=1, episodes_per_iteration=1, updates_per_iteration=5, max_episode_steps=30
        ),
    )
    run = train(config, tmp_path / "run")
    assert run.state.warm_steps == 30
    saved, _ = load_checkpoint(latest_checkpoint(tmp_path / "run"))
    assert saved["run"]["warm_steps"] == 30
    resumed = train(replace(config, total_steps=30), tmp_path / "run", resume=True)
    assert resumed.state.warm_steps == 30 and resumed.state.step == 30
    assert (
        main(["train", "--agent", "ppo", "--set", "warm_start.expert=ba-star", "--steps", "5"]) == 2
    )
    assert "use it with sac, not ppo" in capsys.readouterr().err
