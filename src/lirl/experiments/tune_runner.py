"""Run an experiment's trials with Ray Tune: on this machine, or on a Ray cluster.

By default a local Ray is started for the command, sized to this machine's cores, and
stopped after it; ``address`` joins a running cluster instead (every node needs lirl
installed, and ``storage`` a path every node can write). Each trial is one Tune trial
with ``cpus_per_trial`` / ``gpus_per_trial``; its work lives in ``OUT/trials/ID`` (see
:mod:`lirl.experiments.trial`), so a killed experiment run again with the same ``OUT``
restores Tune's own state when it can, never redoes a finished trial, and resumes every
unfinished one from its last checkpoint even when Tune's state is lost.
"""

from __future__ import annotations

import json
import os
import time
from functools import partial
from pathlib import Path
from typing import Any

from lirl.experiments.manifest import record_run
from lirl.experiments.spec import load_experiment, load_scale, trials
from lirl.experiments.trial import finished, run_trial

PROGRESS_COLUMNS = {"phase": "phase", "step": "env steps", "train_coverage": "train cov",
                    "coverage": "eval cov"}  # fmt: skip


def run_experiment(
    name: str,
    scale: str,
    out: Path,
    seeds: int | None = None,
    address: str | None = None,
    cpus_per_trial: float = 1.0,
    gpus_per_trial: float = 0.0,
    storage: Path | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Every trial's result (finished ones read back, the others run through Tune)."""
    experiment = load_experiment(name)
    grid = trials(experiment, scale, seeds)
    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    record_run(out, name, scale, seeds, [t.id for t in grid])
    pending = [t.id for t in grid if finished(out / "trials" / t.id) is None]
    if pending:
        _tune(name, scale, seeds, out, pending, address, cpus_per_trial, gpus_per_trial,
              (storage or out / "ray").resolve(), progress)  # fmt: skip
    results = [finished(out / "trials" / t.id) for t in grid]
    missing = [t.id for t, r in zip(grid, results, strict=True) if r is None]
    if missing:
        raise RuntimeError(
            f"{len(missing)} trials did not finish ({', '.join(missing[:5])}…): their logs "
            f"are in {out / 'ray'}; run the same command again to resume them"
        )
    return [r for r in results if r is not None]


def _tune(
    name: str,
    scale: str,
    seeds: int | None,
    out: Path,
    pending: list[str],
    address: str | None,
    cpus: float,
    gpus: float,
    storage: Path,
    progress: bool,
) -> None:
    import ray  # Ray starts in seconds and pulls in much: only when trials are to run
    from ray import tune

    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            address=address,
            num_cpus=None if address else os.cpu_count(),
            include_dashboard=False,
            log_to_driver=False,
            configure_logging=False,
        )
    try:
        trainable = tune.with_resources(
            partial(_trainable, name=name, scale=scale, seeds=seeds, out=str(out)),
            {"cpu": cpus, "gpu": gpus},
        )
        label = f"{name}-{scale}-seeds{seeds or 'default'}"
        path = storage / label
        tuner = None
        if tune.Tuner.can_restore(str(path)) and set(pending) <= _saved_grid(path):
            try:
                tuner = tune.Tuner.restore(
                    str(path), trainable, resume_unfinished=True, restart_errored=True
                )
            except (ValueError, RuntimeError):  # a damaged state: start anew
                tuner = None
        if tuner is None:
            _set_aside(path)  # a grid without some pending trial (the file grew), or damaged
            path.mkdir(parents=True)
            (path / GRID).write_text(json.dumps(pending))
            reporter = tune.CLIReporter(
                metric_columns=PROGRESS_COLUMNS, parameter_columns={"trial": "trial"},
                max_report_frequency=30, print_intermediate_tables=True,
            )  # fmt: skip
            tuner = tune.Tuner(
                trainable,
                param_space={"trial": tune.grid_search(pending)},
                tune_config=tune.TuneConfig(reuse_actors=True),  # one worker process runs many
                run_config=tune.RunConfig(
                    name=label,
                    storage_path=str(storage),
                    progress_reporter=reporter,
                    verbose=1 if progress else 0,
                    failure_config=tune.FailureConfig(max_failures=0),
                ),
            )
        tuner.fit()
    finally:
        if started_here:
            ray.shutdown()


GRID = "lirl_grid.json"  # the trial ids a Tune state was started for, beside it


def _saved_grid(path: Path) -> set[str]:
    """The trial ids of the Tune state at ``path`` (none if it does not say)."""
    try:
        return set(json.loads((path / GRID).read_text()))
    except (OSError, ValueError):
        return set()


def _set_aside(path: Path) -> None:
    """Move a Tune state that cannot run the pending trials out of the way, its trial logs
    kept beside it (the trials' own work is in OUT/trials and is not touched)."""
    if path.exists():
        stamp = f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
        path.rename(path.with_name(f"{path.name}.superseded-{stamp}"))


def _trainable(
    params: dict[str, Any], *, name: str, scale: str, seeds: int | None, out: str
) -> None:
    """One Tune trial: the lirl trial of that id, its progress reported to Tune."""
    from ray import tune

    import lirl  # noqa: F401  (registers the envs in this worker)

    wanted = params["trial"]
    trial = next(t for t in trials(load_experiment(name), scale, seeds) if t.id == wanted)
    settings = load_scale(scale)
    run_trial(trial, settings, Path(out) / "trials" / trial.id, report=lambda m: tune.report(m))
