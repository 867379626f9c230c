"""The escape rules of learned agents: a half turn on the spot after N collisions in a row,
sampled actions after N steps without new coverage."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from lirl.cli import main
from lirl.evaluation.escape_rules import StallEscape, StuckEscape
from lirl.evaluation.harness import run_episode
from lirl.runs.policy_controller import PolicyController
from lirl.world.config import EpisodeConfig
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config


def _env(omega_max: float, dt: float) -> Any:
    config = SimpleNamespace(
        robot=SimpleNamespace(max_angular_speed=omega_max), episode=SimpleNamespace(dt=dt)
    )
    return SimpleNamespace(unwrapped=SimpleNamespace(config=config))


def test_three_collisions_in_a_row_start_a_half_turn_and_one_free_step_resets_the_count() -> None:
    escape = StuckEscape(after=3)
    escape.reset(_env(omega_max=1.0, dt=0.5))  # 0.5 rad per step: 6 full steps and a part
    hit, free = {"collided": True}, {"collided": False}
    assert [escape.override(i) for i in (hit, hit, free, hit, hit)] == [None] * 5
    turn = [escape.override(hit) for _ in range(7)]  # the third hit in a row, then the turn
    assert all(a is not None and a[0] == 0.0 for a in turn)
    assert sum(float(a[1]) * 0.5 for a in turn if a is not None) == pytest.approx(math.pi)
    assert escape.override(hit) is None  # the policy drives again, the count starts over
    assert escape.escapes == 1
    with pytest.raises(ValueError, match="--escape-when-stuck must be a positive"):
        StuckEscape(after=0)


def test_the_robot_faces_the_other_way_after_an_escape() -> None:
    config = scenario_config("office", map_seed=1, map_size=14.0)
    env = CoverageEnv(config)
    env.reset(seed=0)
    escape = StuckEscape(after=1)
    escape.reset(env)
    heading = env.world.pose[2]
    action = escape.override({"collided": True})
    while action is not None:
        env.step(action)
        action = escape.override({"collided": False})
    turned = math.remainder(env.world.pose[2] - heading, 2 * math.pi)
    assert abs(turned) == pytest.approx(math.pi, abs=1e-6)


class _IntoTheWall:
    """An agent whose mean action is full speed ahead, whatever it sees."""

    def act(self, observation: Any, deterministic: bool = True) -> np.ndarray:
        return np.array([[1.0, 0.0]], dtype=np.float32)


class _StandsStill:
    """An agent whose mean action is to stand still and whose samples drive about."""

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def act(self, observation: Any, deterministic: bool = True) -> np.ndarray:
        if deterministic:
            return np.zeros((1, 2), dtype=np.float32)
        return self.rng.uniform([0.5, -1.0], [1.0, 1.0], (1, 2)).astype(np.float32)


def _episode(
    agent: Any, escape_after: int | None = None, sample_after: int | None = None
) -> dict[str, Any]:
    config = scenario_config(
        "office", map_seed=1, map_size=14.0, episode=EpisodeConfig(max_time=None)
    )
    controller = PolicyController(agent, gym.spaces.Box(-1.0, 1.0, (2,), dtype=np.float32))
    if escape_after is not None:
        controller.escape = StuckEscape(escape_after)
    if sample_after is not None:
        controller.stall = StallEscape(sample_after)
    return run_episode(controller, config, seed=3, max_steps=300)


def test_a_policy_that_drives_into_a_wall_escapes_with_the_rule_and_not_without() -> None:
    plain, escaping = _episode(_IntoTheWall()), _episode(_IntoTheWall(), escape_after=5)
    assert "escapes" not in plain
    assert plain["collisions"] > 100  # pinned against the first wall it meets
    # every fifth collision in a row ends in a half turn, and the robot crosses the room
    assert escaping["escapes"] >= escaping["collisions"] // 5 - 1 >= 1
    assert escaping["collisions"] < 0.6 * plain["collisions"]
    assert escaping["path_length_m"] > 2 * plain["path_length_m"]
    assert escaping["coverage"] > plain["coverage"]


def test_steps_without_new_coverage_switch_to_sampling_until_progress() -> None:
    stall = StallEscape(after=2)
    env = CoverageEnv(scenario_config("office", map_seed=1, map_size=14.0))
    _, at_reset = env.reset(seed=0)
    still, moving = {"new_area": 0.0, "sim_time": 1.0}, {"new_area": 0.3, "sim_time": 1.5}
    assert [stall.sample_now(i) for i in (at_reset, still, still, still, moving, still)] == [
        False, False, True, True, False, False,
    ]  # fmt: skip
    assert stall.sampled_steps == 2
    with pytest.raises(ValueError, match="--sample-when-stalled must be a positive"):
        StallEscape(after=-1)


def test_a_policy_whose_mean_stands_still_covers_ground_once_stalls_are_sampled() -> None:
    plain, sampling = _episode(_StandsStill()), _episode(_StandsStill(), sample_after=10)
    assert plain["path_length_m"] == 0.0 and "stall_sampled_steps" not in plain
    assert sampling["stall_sampled_steps"] > 0
    assert sampling["coverage"] > 2 * plain["coverage"]


@pytest.mark.parametrize("flag", ["--escape-when-stuck", "--sample-when-stalled"])
def test_the_rules_are_refused_for_a_planner(flag: str, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["eval", "--agent", "spiral-stc", "--scenario", "office", "--episodes", "1"]
    assert main([*argv, flag, "5"]) == 2
    assert f"{flag} is for learned agents, not planner 'spiral-stc'" in capsys.readouterr().err


def test_sampling_when_stalled_is_refused_beside_sampled_actions(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["eval", "--agent", "pretrained:sac-rooms", "--scenario", "office", "--episodes", "1"]
    assert main([*argv, "--stochastic", "--sample-when-stalled", "20"]) == 2
    assert "--sample-when-stalled is for the mean action" in capsys.readouterr().err
