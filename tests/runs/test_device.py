"""``--device``: cpu and auto both train; a checkpoint loads whatever device wrote it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.cli import main
from lirl.runs.checkpoint import load_checkpoint, resolve_checkpoint
from lirl.runs.device import resolve_device
from lirl.runs.policy_controller import load_agent
from lirl.runs.run_build import build_run
from lirl.runs.run_state import save
from lirl.runs.training_loop import train
from tests.runs.test_training import FAKE, tiny

CUDA = torch.cuda.is_available()


@pytest.mark.parametrize("device", ["cpu", "auto"])
def test_train_runs_on_cpu_and_auto(device: str, tmp_path: Path) -> None:
    args = ["train", "--agent", "sac", "--scenario", FAKE, "--steps", "60", "--envs", "2",
            "--set", "sac.batch_size=8", "--set", "learning_starts=20",
            "--set", "checkpoint_every=60", "--set", "eval_episodes=0", "--device", device,
            "--set", "encoder.conv_channels=4", "--set", "encoder.feature_dim=8",
            "--out", str(tmp_path), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    state, _ = load_checkpoint(resolve_checkpoint(tmp_path))
    assert state["config"]["device"] == device
    expected = "cuda" if device == "auto" and CUDA else "cpu"
    assert state["agent"]["log_alpha"].device.type == "cpu"  # always saved loadable anywhere
    agent, _ = load_agent(tmp_path, device=expected)
    assert next(agent.actor.parameters()).device.type == expected


@pytest.mark.skipif(CUDA, reason="checks the refusal on a machine without a GPU")
def test_cuda_without_a_gpu_is_a_clear_error() -> None:
    with pytest.raises(ValueError, match="no CUDA GPU"):
        resolve_device("cuda")


def test_a_checkpoint_written_for_cuda_resumes_and_loads_on_cpu(tmp_path: Path) -> None:
    """The saved config names cuda; loading and resuming on the CPU still work (the
    tensors are mapped to the CPU, and the device of a resume is the caller's)."""
    first = train(tiny("sac", total_steps=60, checkpoint_every=60), tmp_path)
    before = {k: v.clone() for k, v in first.agent.actor.state_dict().items()}
    first.config = replace(first.config, device="cuda")  # as a GPU run saves it
    save(first)
    agent, _ = load_agent(tmp_path, device="cpu")
    for key, value in agent.actor.state_dict().items():
        torch.testing.assert_close(value, before[key])
    resumed = build_run(tiny("sac", total_steps=120, device="cpu"), tmp_path, resume=True)
    assert resumed.device.type == "cpu" and resumed.state.step == 60
    assert resumed.config.device == "cpu"


@pytest.mark.skipif(not CUDA, reason="needs a CUDA GPU")
def test_a_cuda_run_matches_its_cpu_checkpoint_round_trip(tmp_path: Path) -> None:
    run = train(tiny("sac", total_steps=60, checkpoint_every=60, device="cuda"), tmp_path)
    assert run.device.type == "cuda"
    agent, _ = load_agent(tmp_path, device="cpu")
    obs = {"maps": np.zeros((1, 12, 16, 16), np.uint8), "lidar": np.zeros((1, 8), np.float32)}
    np.testing.assert_allclose(
        agent.act(obs, deterministic=True), run.agent.act(obs, deterministic=True), atol=1e-5
    )
