"""The golden run: SAC and LIRL, 2,000 steps each on a small walled room, fixed seed.

Recorded before the learners and the run machinery moved (issue 17 §3) so a test can
hold that the move changed no behaviour: the same ``episodes.csv`` (less its wall-clock
column) and the same final weights, bit for bit, as on one of the machines recorded in
``golden.json`` (floating point differs between CPUs). This prints the record of this
machine; add it there from a commit that passed (a new kind of machine), or replace every
record for a change that is meant to alter training, and say so in the commit:

    python -m tests.runs.golden_run
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch

from lirl.learners.config import EncoderConfig, SACConfig
from lirl.runs.config import RunConfig
from lirl.runs.training_loop import train

AGENTS = ("sac", "lirl")


def room_config(agent: str, directory: Path) -> RunConfig:
    """A 4.8 m walled room and networks small enough to train 2,000 steps in seconds."""
    grid = np.zeros((64, 64), dtype=np.uint8)
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    np.save(directory / "room.npy", grid)
    return RunConfig(
        agent=agent,  # type: ignore[arg-type]
        env_id="lirl/MapFile-v0",
        env_kwargs={"map_path": "room.npy", "meters_per_pixel": 0.075, "max_episode_steps": 200},
        total_steps=2_000, n_envs=2, learning_starts=500, update_every=4, seed=7,
        buffer_capacity=4_000, eval_every=10**6, eval_episodes=0, checkpoint_every=10**6,
        log_every=10**6, progress=False, torch_threads=1, device="cpu",
        encoder=EncoderConfig(conv_channels=8, conv_layers=1, lidar_hidden=16, feature_dim=32),
        sac=SACConfig(batch_size=32, hidden=(32,)),
    )  # fmt: skip


def _weights_digest(state: Any) -> str:
    """sha256 over every tensor of a nested state dict, in key order."""
    digest = hashlib.sha256()

    def visit(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for key in sorted(value, key=str):
                visit(f"{prefix}.{key}", value[key])
        elif isinstance(value, torch.Tensor):
            digest.update(prefix.encode())
            digest.update(value.detach().cpu().contiguous().numpy().tobytes())

    visit("", state)
    return digest.hexdigest()


def _episodes_digest(path: Path) -> str:
    """sha256 of episodes.csv without its wall-clock column."""
    rows = list(csv.DictReader(path.open()))
    out = io.StringIO()
    for row in rows:
        row.pop("seconds", None)
        out.write(",".join(f"{k}={v}" for k, v in row.items()) + "\n")
    return hashlib.sha256(out.getvalue().encode()).hexdigest()


def golden_run(agent: str, directory: Path) -> dict[str, Any]:
    """Train ``agent`` in ``directory`` (the map is found relative to it); its digests."""
    import os

    here = Path.cwd()
    os.chdir(directory)
    try:
        torch.manual_seed(0)
        run = train(room_config(agent, directory), directory / "run")
    finally:
        os.chdir(here)
    return {
        "steps": run.state.step,
        "episodes": run.state.episodes,
        "episodes_csv": _episodes_digest(directory / "run" / "episodes.csv"),
        "weights": _weights_digest(run.agent.state_dict()),
    }


def main() -> None:
    import tempfile

    result = {}
    for agent in AGENTS:
        with tempfile.TemporaryDirectory() as tmp:
            result[agent] = golden_run(agent, Path(tmp))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
