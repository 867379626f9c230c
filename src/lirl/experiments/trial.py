"""One trial: train its run to the budget (resumable), then score it under the protocol.

Everything a trial makes lives in its own folder, which is what makes an experiment
resumable whatever happens to the scheduler's state:

    TRIAL/run.toml            the run config (``lirl train --config TRIAL/run.toml`` reruns it)
    TRIAL/run/                its run directory (checkpoints, episodes.csv, TensorBoard)
    TRIAL/eval_<mode>.json    each evaluation (mode: mean, sampled, planner; ``_changed``
                              with the obstacle changes)
    TRIAL/result.json         written last, atomically: a trial with it is finished

A killed trial resumes from its last checkpoint; a finished one is never redone.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from lirl.evaluation.harness import EvalConfig, evaluate
from lirl.evaluation.report import write_json
from lirl.experiments.spec import EVAL_SEED, Trial, trial_world
from lirl.runs.agent_lookup import controller_factory
from lirl.runs.checkpoint import list_checkpoints, step_of
from lirl.runs.config_file import write_run_config
from lirl.runs.training_loop import train

RESULT = "result.json"
Report = Callable[[dict[str, Any]], None]
SUMMARY = ("coverage", "t95_min", "path_efficiency", "collisions_per_min", "t95_over_bound")


def finished(trial_dir: Path) -> dict[str, Any] | None:
    """The result of a finished trial, or None."""
    path = trial_dir / RESULT
    return json.loads(path.read_text()) if path.is_file() else None


def run_trial(
    trial: Trial,
    settings: dict[str, Any],
    trial_dir: Path,
    report: Report = lambda metrics: None,
    chunks: int = 5,
) -> dict[str, Any]:
    """Train (in ``chunks`` resumable legs, reporting after each) and evaluate ``trial``."""
    done = finished(trial_dir)
    if done is not None:
        return done
    trial_dir.mkdir(parents=True, exist_ok=True)
    training: dict[str, Any] = {}
    if trial.config is not None:
        (trial_dir / "run.toml").write_text(write_run_config(trial.config))
        training = _train(trial, trial_dir / "run", report, chunks)
    evaluations = {}
    started = time.monotonic()
    for changed in (False, True) if trial.protocol.changes else (False,):
        for mode in ("mean", "sampled") if trial.trained else ("planner",):
            key = mode + ("_changed" if changed else "")
            report({"phase": f"eval {key}", "step": training.get("env_steps", 0)})
            evaluations[key] = _evaluate(trial, settings, mode, changed, trial_dir, key)
    result = {
        "id": trial.id,
        "variant": trial.variant,
        "world": trial.world,
        "seed": trial.seed,
        "trained": trial.trained,
        "agent": trial.config.agent if trial.config is not None else trial.planner,
        "code": code_version(),
        "protocol": trial.protocol.to_dict(),
        "training": training,
        "evaluations": evaluations,
        "evaluation_seconds": time.monotonic() - started,
    }
    _write_atomically(trial_dir / RESULT, result)
    report({"phase": "done", "step": training.get("env_steps", 0), **_headline(evaluations)})
    return result


def _train(trial: Trial, run_dir: Path, report: Report, chunks: int) -> dict[str, Any]:
    assert trial.config is not None
    total = trial.config.total_steps
    first = min(total, trial.config.learning_starts + trial.config.n_envs)  # a leg that learns
    targets = sorted({max(first, round(total * (k + 1) / chunks)) for k in range(chunks)})
    run = None
    for target in targets:
        reached = trained_to(run_dir)
        if reached >= target:
            continue  # a resumed trial skips the legs it finished
        config = replace(trial.config, total_steps=target, progress=False)
        # No checkpoint yet (a kill before the first): a new start replaces what is there.
        run = train(config, run_dir, resume=reached > 0)
        report({"phase": "train", "step": run.state.step, "train_coverage": _recent(run_dir)})
    steps = trained_to(run_dir)
    seconds = run.state.seconds if run is not None else _saved_seconds(run_dir)
    return {"env_steps": steps, "train_seconds": seconds, "steps_per_s": steps / max(seconds, 1e-9)}


def trained_to(run_dir: Path) -> int:
    """The env steps of the newest checkpoint in ``run_dir`` (0: none yet)."""
    steps = [step_of(p) or 0 for p in list_checkpoints(run_dir)] if run_dir.is_dir() else []
    return max(steps, default=0)


def _saved_seconds(run_dir: Path) -> float:
    """Training seconds of a run finished in an earlier call (its episodes' clock)."""
    rows = _episodes(run_dir)
    return float(rows[-1]["seconds"]) if rows else 0.0


def _episodes(run_dir: Path) -> list[dict[str, str]]:
    path = run_dir / "episodes.csv"
    return list(csv.DictReader(path.open())) if path.is_file() else []


def _recent(run_dir: Path, last: int = 10) -> float | None:
    """Mean coverage of the last training episodes, for the progress table."""
    values = [float(r["coverage"]) for r in _episodes(run_dir)[-last:] if r.get("coverage")]
    return float(np.mean(values)) if values else None


def _evaluate(
    trial: Trial, settings: dict[str, Any], mode: str, changed: bool, trial_dir: Path, key: str
) -> dict[str, Any]:
    stochastic = mode == "sampled"
    agent = trial.planner or str(trial_dir / "run")
    factory = None if trial.planner else controller_factory(agent, stochastic)
    config = EvalConfig(
        agent=trial.variant,
        env=trial_world(trial, settings, changed),
        episodes=trial.protocol.episodes,
        seed=EVAL_SEED,
        max_steps=trial.protocol.max_steps,
        stochastic=stochastic,
        controller=factory,
    )
    result = evaluate(config, progress=False)
    write_json(result, trial_dir / f"eval_{key}.json")
    return {k: result["summary"][k] for k in SUMMARY} | {"end_reasons": result["end_reasons"]}


def _headline(evaluations: dict[str, Any]) -> dict[str, float]:
    first = next(iter(evaluations.values()))
    return {"coverage": float(first["coverage"]["mean"])}


def _write_atomically(path: Path, data: dict[str, Any]) -> None:
    partial = path.with_suffix(".partial")
    write_json(data, partial)
    os.replace(partial, path)


def code_version() -> str:
    """The package version and commit (``-dirty`` with uncommitted changes) that finished a
    trial: a suite resumed across commits says per trial which one it was."""
    from importlib.metadata import version

    here = Path(__file__).parent
    try:
        commit = subprocess.run(
            ["git", "-C", str(here), "describe", "--always", "--dirty"],
            capture_output=True, text=True, check=True, timeout=5,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        commit = "unknown commit"
    return f"lirl {version('lirl')} ({commit})"
