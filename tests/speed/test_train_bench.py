"""``lirl bench train`` runs the real training loop and prints its throughput figures."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lirl.cli import main
from lirl.runs.run_build import build_run
from lirl.speed.train_speed import bench_config, prefill
from tests.learners.test_lirl import small_lim
from tests.runs.test_training import tiny

REQUIRED = (
    "env_steps_per_sec",
    "updates_per_sec",
    "gflop_per_update",
    "achieved_gflops",
    "matmul_gflops",
    "device",
)


def tiny_room(directory: Path) -> Path:
    grid = np.zeros((64, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(directory / "room.npy", grid)
    return directory / "room.npy"


def small_run(room: Path) -> list[str]:
    return [
        "bench", "train", "--agent", "sac", "--map", str(room), "--meters-per-pixel", "0.075",
        "--seconds", "3", "--envs", "4", "--set", "update_every=4", "--set", "sac.batch_size=8",
        "--set", "learning_starts=16", "--set", "encoder.conv_channels=4",
        "--set", "encoder.feature_dim=16", "--json",
    ]  # fmt: skip


def test_bench_train_prints_one_json_object_with_the_figures(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(small_run(tiny_room(tmp_path))) == 0
    result = json.loads(capsys.readouterr().out)
    for key in REQUIRED:
        assert key in result, key
    assert result["device"] == "cpu"
    assert result["updates"] > 0 and result["env_steps"] > 0
    # The loop's own update ratio: one update per 4 env steps (4 envs step together).
    assert result["env_steps"] / result["updates"] == pytest.approx(4, rel=0.1)
    # One update does forward and backward passes over two encoders: more than one act.
    assert result["gflop_per_update"] > result["gflop_per_act"] > 0
    assert result["achieved_gflops"] > 0 and result["matmul_gflops"] > 0


def test_bench_train_refuses_a_run_too_short_to_update(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = small_run(tiny_room(tmp_path))
    args[args.index("learning_starts=16")] = "learning_starts=100000000"
    args[args.index("--seconds") + 1] = "0.5"
    assert main(args) == 2
    assert "no update ran" in capsys.readouterr().err


def test_bench_train_refuses_ppo(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = small_run(tiny_room(tmp_path))
    args[args.index("--agent") + 1] = "ppo"
    assert main(args) == 2
    assert "off-policy" in capsys.readouterr().err


def test_prefill_stores_random_steps_and_trains_the_world_model_before_any_update(
    tmp_path: Path,
) -> None:
    training = build_run(bench_config(tiny("lirl", lim=small_lim()), 60.0), tmp_path)
    assert prefill(training, 64, world_model_steps=3) == 3
    agent, buffer = training.agent, training.buffer
    assert buffer is not None and len(buffer) == 64 and training.state.step == 64
    assert agent.env_steps == 64  # the agent heard of each step (priorities, memory)
    assert agent.sac.updates == 0 and agent.world_model.updates == 3
    assert training.config.max_seconds == 60.0  # the timed loop's settings are back
    # The envs' open episodes ended as truncations: no transition waits for its o_{t+1}.
    assert not buffer.truncate_pending().any()


def test_bench_train_reports_the_prefilled_replay_and_refuses_a_warmup_without_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = small_run(tiny_room(tmp_path))
    assert main([*args, "--prefill", "32", "--world-model-warmup", "5"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["prefill"] == result["replay_at_start"] == 32
    assert result["world_model_warmup"] == 0  # SAC has no world model to warm up
    assert result["replay_at_end"] >= 32 + result["env_steps"]
    assert main([*args, "--world-model-warmup", "5"]) == 2
    assert "--prefill" in capsys.readouterr().err
