"""What an ``--agent`` names: a planner, a shipped model or a checkpoint, as a controller.

The evaluation harness runs whatever controller it is handed (:mod:`lirl.evaluation`);
this is where a name typed by a user becomes one. Worker processes need to build their
own, so :func:`controller_factory` gives a picklable seed → controller function.
Every command that takes an agent (``eval``, ``demo``, ``render``) resolves it here,
so ``pretrained:NAME`` works wherever a checkpoint path does.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from pathlib import Path

from lirl.evaluation.escape_rules import StallEscape, StuckEscape
from lirl.planners.registry import PLANNERS, Controller, make_planner
from lirl.runs.checkpoint import BEST, list_checkpoints, step_of
from lirl.runs.config import RunConfig
from lirl.runs.errors import RunDirError
from lirl.runs.policy_controller import load_policy_controller, saved_run_config
from lirl.runs.pretrained import PREFIX, load_pretrained, pretrained_run_config
from lirl.runs.run_dir import saved_config


def make_controller(
    name_or_path: str,
    seed: int | None = None,
    stochastic: bool = False,
    escape_after: int | None = None,
    sample_after: int | None = None,
) -> Controller:
    """A planner by name (``spiral-stc``, ``ba-star``, ``frontier``, ``random``), a shipped
    model (``pretrained:NAME``, see ``lirl models``) or a checkpoint; a learned one acts
    by its policy's mean unless ``stochastic`` (then it samples, from ``seed``). The escape
    rules of :mod:`lirl.evaluation.escape_rules`: ``escape_after`` collisions in a row make
    it turn 180° on the spot, ``sample_after`` steps without new coverage make it sample."""
    check_acting_flags(name_or_path, stochastic, escape_after, sample_after)
    if name_or_path in PLANNERS:
        return make_planner(name_or_path, seed)
    if name_or_path.startswith(PREFIX):
        name = name_or_path.removeprefix(PREFIX)
        controller = load_pretrained(name, deterministic=not stochastic, seed=seed)
    else:
        controller = load_policy_controller(checkpoint_path(name_or_path), not stochastic, seed)
    if escape_after is not None:
        controller.escape = StuckEscape(escape_after)
    if sample_after is not None:
        controller.stall = StallEscape(sample_after)
    return controller


def check_acting_flags(
    name_or_path: str, stochastic: bool, escape_after: int | None, sample_after: int | None
) -> None:
    """Refuse how-to-act flags the agent cannot take: none of them for a planner, and the
    stall rule beside sampled actions (which sample every step already)."""
    if name_or_path in PLANNERS:
        for flag, given in (
            ("--stochastic", stochastic),
            ("--escape-when-stuck", escape_after),
            ("--sample-when-stalled", sample_after),
        ):
            if given not in (None, False):  # 0 is a value given, and refused as such
                raise ValueError(f"{flag} is for learned agents, not planner {name_or_path!r}")
    elif stochastic and sample_after is not None:
        raise ValueError(
            "--sample-when-stalled is for the mean action: --stochastic samples every step"
        )


def learned_run_config(name_or_path: str) -> RunConfig:
    """The run config a learned agent (``pretrained:NAME``, a checkpoint or a run directory)
    was trained with: its robot, sensor and world."""
    if name_or_path in PLANNERS:
        raise ValueError(
            f"{name_or_path!r} is a planner, not a learned agent: it has no training run "
            "(pretrained:NAME, a checkpoint or a run directory)"
        )
    if name_or_path.startswith(PREFIX):
        return pretrained_run_config(name_or_path.removeprefix(PREFIX))
    return saved_run_config(checkpoint_path(name_or_path))


def checkpoint_path(name_or_path: str) -> Path:
    """``name_or_path`` as an existing checkpoint or run directory, or a ValueError that
    says why not: a best checkpoint its run has not written yet, or an unknown name."""
    path = Path(name_or_path)
    if path.exists():
        return path
    if path.name == BEST and path.parent.name == "checkpoints" and path.parent.parent.is_dir():
        raise ValueError(no_best_checkpoint_yet(path.parent.parent))
    raise ValueError(
        f"unknown agent {name_or_path!r}: choose one of {sorted(PLANNERS)}, "
        "pretrained:NAME (see `lirl models`) or a checkpoint path"
    )  # worded as in docs/runs.md's table of errors


def no_best_checkpoint_yet(run_dir: Path) -> str:
    """Why ``run_dir/checkpoints/best`` is missing, and when the run writes it."""
    steps = [step_of(p) for p in list_checkpoints(run_dir)]
    newest = (
        f"; its newest checkpoint is step {steps[-1]} (--agent {run_dir})"
        if steps and steps[-1] is not None
        else ""
    )
    try:
        config = saved_config(run_dir)
    except (RunDirError, ValueError):  # no readable settings: say what is known
        return (
            f"{run_dir} has no best checkpoint yet: checkpoints/best is written by the "
            f"run's periodic evaluations (every eval_every steps){newest}"
        )
    if config.eval_episodes == 0:
        return (
            f"{run_dir} has no best checkpoint: it runs no periodic evaluation "
            f"(eval_episodes = 0), which is what writes checkpoints/best{newest}"
        )
    every = config.eval_every
    return (
        f"{run_dir} has no best checkpoint yet: checkpoints/best is written by the run's "
        f"first periodic evaluation, at step {every}, and replaced by a better one every "
        f"{every} steps after (eval_every){newest}"
    )


def controller_factory(
    name_or_path: str,
    stochastic: bool = False,
    escape_after: int | None = None,
    sample_after: int | None = None,
) -> Callable[[int], Controller]:
    """seed → a fresh controller of ``name_or_path`` for that episode (picklable)."""
    return partial(_seeded, name_or_path, stochastic, escape_after, sample_after)


def _seeded(
    name_or_path: str,
    stochastic: bool,
    escape_after: int | None,
    sample_after: int | None,
    seed: int,
) -> Controller:
    return make_controller(name_or_path, seed, stochastic, escape_after, sample_after)
