"""Fixtures shared across test packages: a real (short) run directory for the CLI tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from lirl.cli import main


@pytest.fixture(scope="session")
def pendulum_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A SAC run on Pendulum-v1 to step 200, checkpoints at 100 and 200. Copy it to change it."""
    run = tmp_path_factory.mktemp("cli") / "pendulum"
    argv = ["train", "--scenario", "Pendulum-v1", "--steps", "200", "--set", "learning_starts=100"]
    argv += ["--set", "checkpoint_every=100", "--out", str(run), "--no-progress"]
    assert main(argv) == 0
    return run
