"""What a run holds and what its checkpoints save: counters, RNGs, the agent and replay.

:class:`RunState` is everything a resume must restore besides the agent and replay
(counters, RNG streams, the curriculum stage, the best evaluation so far); :class:`Run`
is one run in memory; :func:`save` writes its checkpoint and :func:`keep_best` the
``checkpoints/best`` that the best periodic evaluation earns.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np
import torch

from lirl.learners.mirror_symmetry import Mirror
from lirl.learners.replay import ReplayBuffer
from lirl.runs.checkpoint import (
    BEST,
    load_checkpoint,
    save_best,
    save_checkpoint,
)
from lirl.runs.config import RunConfig, config_to_dict
from lirl.runs.errors import CheckpointError
from lirl.runs.run_dir import discard_aside, restore_aside
from lirl.world.curriculum import CurriculumProgress


@dataclass
class RunState:
    """Counters, RNGs and curriculum stage a resume must restore."""

    step: int = 0
    episodes: int = 0
    rng: np.random.Generator = field(default_factory=np.random.default_rng)
    curriculum: CurriculumProgress | None = None
    warm_steps: int = 0  # env steps the DAgger warm start took (0: not run yet)
    seconds: float = 0.0  # training wall-clock, summed over the calls that resumed the run
    best_score: float | None = None  # best periodic evaluation so far (checkpoints/best)
    _clock_origin: float | None = field(default=None, repr=False, compare=False)

    @classmethod
    def fresh(cls, config: RunConfig) -> RunState:
        progress = None if config.curriculum is None else CurriculumProgress(config.curriculum)
        return cls(rng=np.random.default_rng(config.seed), curriculum=progress)

    def start_clock(self) -> None:
        """Count wall-clock from now on, on top of the seconds already trained."""
        self._clock_origin = time.monotonic() - self.seconds

    def elapsed(self) -> float:
        """Training seconds so far (the saved total while the clock is not running)."""
        if self._clock_origin is None:
            return self.seconds
        return time.monotonic() - self._clock_origin

    def state_dict(self) -> dict[str, Any]:
        state: dict[str, Any] = {
            "step": self.step,
            "episodes": self.episodes,
            "warm_steps": self.warm_steps,
            "seconds": self.elapsed(),
            "best_score": self.best_score,
            "numpy_rng": self.rng.bit_generator.state,
            "torch_rng": torch.get_rng_state(),
        }
        if self.curriculum is not None:
            state["curriculum"] = self.curriculum.state_dict()
        if torch.cuda.is_initialized():  # the actor's noise on a GPU draws from its own stream
            state["cuda_rng"] = torch.cuda.get_rng_state_all()
        return state

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.step = int(state["step"])
        self.episodes = int(state["episodes"])
        self.warm_steps = int(state.get("warm_steps", 0))
        self.seconds = float(state.get("seconds", 0.0))
        best = state.get("best_score")
        self.best_score = None if best is None else float(best)
        self._clock_origin = None
        self.rng.bit_generator.state = state["numpy_rng"]
        torch.set_rng_state(state["torch_rng"])
        if "cuda_rng" in state and torch.cuda.is_available():
            # A run resumed on another machine restores the streams its GPUs share.
            saved = state["cuda_rng"][: torch.cuda.device_count()]
            torch.cuda.set_rng_state_all(saved)
        if self.curriculum is not None:
            self.curriculum.load_state_dict(state["curriculum"])


@dataclass
class Run:
    """Everything one training run holds; built by :func:`lirl.runs.run_build.build_run`."""

    config: RunConfig
    out_dir: Path
    agent: Any
    state: RunState
    buffer: ReplayBuffer | None
    device: torch.device = field(default_factory=lambda: torch.device("cpu"))
    mirror: Mirror | None = None
    last_checkpoint: Path | None = None
    prior: ReplayBuffer | None = None  # planner transitions (RunConfig.prior_data)
    last_metrics: dict[str, float] = field(default_factory=dict)
    # Settings a resume changed: dotted config path → (saved, new).
    changes: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    lock: IO[str] | None = None  # run_dir.claim_run_dir's hold on out_dir
    # The run this one replaces (--overwrite), set aside until this one's first checkpoint.
    replaced: Path | None = None

    def release(self) -> None:
        """Let another process train this run directory.

        A run that replaced another (``--overwrite``) and saved no checkpoint (it
        failed first) puts the old run back before letting go.
        """
        try:
            if self.replaced is not None:
                aside, self.replaced = self.replaced, None
                restore_aside(self.out_dir, aside)
        finally:
            if self.lock is not None:
                self.lock.close()
                self.lock = None


def payload(run: Run) -> dict[str, Any]:
    return {
        "config": config_to_dict(run.config),
        "agent": run.agent.state_dict(),
        "run": run.state.state_dict(),
        "agent_name": run.config.agent,
    }


def save(run: Run) -> Path:
    """Write the run's checkpoint; the first one of a run that replaced another
    (``--overwrite``) deletes the old run, set aside until now."""
    arrays = run.buffer.state_arrays() if run.buffer is not None else None
    run.last_checkpoint = save_checkpoint(
        run.out_dir, run.state.step, payload(run), arrays, keep=run.config.keep_checkpoints
    )
    if run.replaced is not None:
        aside, run.replaced = run.replaced, None
        discard_aside(aside)
    return run.last_checkpoint


def best_kept(out_dir: Path, saved: float | None) -> float | None:
    """The score to beat after a resume: a best written after the checkpoint resumed from
    (the run was killed in between) still stands until a later evaluation beats it."""
    best = out_dir / "checkpoints" / BEST
    if not best.is_dir():
        return saved
    try:
        kept = load_checkpoint(best, with_buffer=False)[0]["run"].get("best_score")
    except (CheckpointError, KeyError):
        return saved  # a damaged best is replaced by the next evaluation
    scores = [float(x) for x in (saved, kept) if x is not None]
    return max(scores) if scores else None


def keep_best(run: Run, result: dict[str, float]) -> None:
    """Write ``checkpoints/best`` when this evaluation beats every earlier one.

    Policies swing between checkpoints a few thousand updates apart (docs/training.md),
    so the newest is not the one to ship; SB3's EvalCallback keeps the best the same way.
    The score is coverage on a coverage world, the mean return elsewhere.
    """
    score = result.get("coverage", result.get("return"))
    if score is None or not np.isfinite(score):
        return
    if run.state.best_score is None or score > run.state.best_score:
        run.state.best_score = float(score)
        save_best(run.out_dir, run.state.step, payload(run))
