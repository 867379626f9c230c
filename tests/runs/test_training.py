"""The loop trains every agent, resumes exactly, and survives SIGKILL mid-run."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from lirl.learners.config import PPOConfig, SACConfig
from lirl.runs.checkpoint import list_checkpoints, load_checkpoint
from lirl.runs.config import RunConfig
from lirl.runs.policy_controller import load_policy_controller
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import train
from tests.learning_fixtures import FakeCoverageEnv

FAKE = "lirl-test/FakeCoverage-v0"


def tiny(agent: str, **overrides: object) -> RunConfig:
    base = RunConfig(
        agent=agent,  # type: ignore[arg-type]
        env_id=FAKE,
        total_steps=120,
        n_envs=2,
        buffer_capacity=400,
        learning_starts=40,
        update_every=2,
        eval_every=60,
        eval_episodes=1,
        checkpoint_every=60,
        log_every=20,
        progress=False,
        sac=SACConfig(batch_size=16, hidden=(16,)),
        ppo=PPOConfig(n_steps=20, minibatch_size=20, n_epochs=2, hidden=(16,)),
    )
    return replace(base, **overrides)  # type: ignore[arg-type]


@pytest.mark.parametrize("agent", ["sac", "ddpg", "ppo"])
def test_each_agent_trains_checkpoints_and_scores(agent: str, tmp_path: Path) -> None:
    run = train(tiny(agent), tmp_path)
    assert run.state.step == 120
    assert list_checkpoints(tmp_path)
    assert (tmp_path / "episodes.csv").read_text().count("\n") > 5
    controller = load_policy_controller(tmp_path)
    action = controller.act(FakeCoverageEnv().reset()[0], {})
    assert action.shape == (2,) and np.all(np.abs(action) <= 1)


def test_resume_restores_step_buffer_networks_and_rng_streams(tmp_path: Path) -> None:
    config = tiny("sac", total_steps=100, checkpoint_every=100)
    first = train(config, tmp_path)
    expected_rng = first.state.rng.bit_generator.state
    expected_torch = torch.get_rng_state()
    assert first.buffer is not None
    resumed = build_run(replace(config, total_steps=200), tmp_path, resume=True)
    assert resumed.state.step == 100
    assert resumed.buffer is not None
    for key, value in first.buffer.state_arrays().items():
        if key == "head":  # step 100 is mid-episode: each env's open episode was truncated
            value = (value + 1) % first.buffer.slots
        assert np.array_equal(value, resumed.buffer.state_arrays()[key]), key
    for a, b in zip(
        first.agent.online.parameters(), resumed.agent.online.parameters(), strict=True
    ):
        assert torch.equal(a, b)
    assert resumed.state.rng.bit_generator.state == expected_rng
    assert torch.equal(torch.get_rng_state(), expected_torch)
    # ...and it goes on from there to the new end.
    resumed.release()  # the built run holds the directory until it is trained or let go
    assert train(replace(config, total_steps=200), tmp_path, resume=True).state.step == 200


@pytest.mark.slow
def test_sigkill_during_training_resumes_from_the_last_good_checkpoint(tmp_path: Path) -> None:
    script = (
        "import sys; from pathlib import Path; import torch; torch.set_num_threads(1)\n"
        "from tests.runs.test_training import tiny; from lirl.runs.training_loop import train\n"
        "train(tiny('sac', total_steps=100000, checkpoint_every=40), Path(sys.argv[1]))\n"
    )
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], cwd=root)
    try:
        deadline = time.time() + 60
        while len(list_checkpoints(tmp_path)) < 2 and time.time() < deadline:
            time.sleep(0.05)
        time.sleep(0.13)  # land somewhere inside the loop, maybe inside a save
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    assert list_checkpoints(tmp_path), "no checkpoint was written before the kill"
    run = build_run(tiny("sac", total_steps=100000), tmp_path, resume=True)
    saved, _ = load_checkpoint(run.last_checkpoint)  # type: ignore[arg-type]
    assert run.state.step == saved["run"]["step"] > 0


def test_a_diverging_run_stops_naming_its_last_good_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lirl.learners.divergence import DivergenceError
    from lirl.learners.sac import SAC

    update = SAC.update

    def diverge_after_the_first_checkpoint(self: SAC, batch: object, *args: object) -> object:
        if self.updates >= 15:  # updates start at step 40, one per 2 steps: past step 70
            raise DivergenceError("SAC loss is nan (injected)")
        return update(self, batch, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(SAC, "update", diverge_after_the_first_checkpoint)
    with pytest.raises(DivergenceError, match=r"Last good checkpoint: .*step_0000000060"):
        train(tiny("sac"), tmp_path)
    saved, _ = load_checkpoint(list_checkpoints(tmp_path)[-1])
    assert saved["run"]["step"] == 60
