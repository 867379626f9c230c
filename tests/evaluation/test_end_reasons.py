"""Each episode says why it ended (issue 9, §2): goal, time limit, stall, or the controller
finished — so a stuck run never reads like one that ran out of time — in JSON and CSV."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lirl.evaluation import report
from lirl.evaluation.harness import END_REASONS, EvalConfig, evaluate, run_episode
from lirl.world.config import EnvConfig, EpisodeConfig


class StandStill:
    """Never moves: no new coverage after the first scan."""

    done = False

    def reset(self, env: Any) -> None:
        return None

    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        return np.zeros(2, dtype=np.float32)


class FinishAtOnce(StandStill):
    done = True


class FullAhead(StandStill):
    def act(self, observation: Any, info: dict[str, Any]) -> np.ndarray:
        return np.array([1.0, 0.0], dtype=np.float32)


@pytest.fixture(scope="module")
def room(tmp_path_factory: pytest.TempPathFactory) -> str:
    path = Path(tmp_path_factory.mktemp("maps")) / "room.npy"
    np.save(path, np.zeros((40, 40), dtype=np.uint8))  # 0.1 m/px: 4 m × 4 m
    return str(path)


def config(room: str, **episode: float) -> EnvConfig:
    return EnvConfig.from_map_file(room, 0.1, episode=EpisodeConfig(**episode))


def test_each_way_an_episode_ends_has_its_own_reason(room: str) -> None:
    stalled = run_episode(StandStill(), config(room, max_stall_time=2.0), seed=0)
    assert stalled["end"] == "stalled" and stalled["steps"] == 4
    # Standing still 5 s within a 10 s stall allowance: the time cap ends it first.
    out_of_time = run_episode(StandStill(), config(room, max_time=5.0, max_stall_time=10.0), 0)
    assert out_of_time["end"] == "time_limit" and out_of_time["steps"] == 10
    finished = run_episode(FinishAtOnce(), config(room), seed=0)
    assert finished["end"] == "done" and finished["steps"] == 1
    reached = run_episode("random", config(room, goal_coverage=0.001), seed=0)
    assert reached["end"] == "goal"
    capped = run_episode(StandStill(), config(room), seed=0, max_steps=3)
    assert capped["end"] == "max_steps"
    crashed = run_episode(FullAhead(), config(room, end_on_collision=True), seed=0)
    assert crashed["end"] == "collision" and crashed["collisions"] == 1
    ends = {e["end"] for e in (stalled, out_of_time, finished, reached, capped, crashed)}
    assert ends == set(END_REASONS)


def test_end_reasons_are_written_to_json_and_csv(room: str, tmp_path: Path) -> None:
    env = config(room, max_time=5.0)
    result = evaluate(EvalConfig(agent="random", env=env, episodes=2), progress=False)
    assert result["end_reasons"] == {**dict.fromkeys(END_REASONS, 0), "time_limit": 2}
    saved = json.loads(report.write_json(result, tmp_path / "r.json").read_text())
    assert [e["end"] for e in saved["episodes"]] == ["time_limit", "time_limit"]
    assert saved["end_reasons"]["time_limit"] == 2
    lines = report.write_csv(result, tmp_path / "r.csv").read_text().splitlines()
    rows = list(csv.reader(lines[1:]))
    column = rows[0].index("end")
    assert [r[column] for r in rows[1:] if r[0] == "episode"] == ["time_limit", "time_limit"]
