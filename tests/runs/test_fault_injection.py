"""Faults held as invariants (issue 18): a run killed anywhere loses nothing that completed.

A child process trains a tiny run (a fresh start, a resume or an ``--overwrite``) and
SIGKILLs itself at a chosen point: before or after the N-th call of ``os.replace``
(a checkpoint's rename into place, retention's rename before a delete, the moves of an
overwrite), ``os.unlink`` and ``shutil.rmtree`` (retention, discarding a replaced run),
the writing of a checkpoint's files, or a save. The points are drawn from a census of
an uninterrupted child. Now and then the newest checkpoint is also truncated afterwards.
After every fault:

- the newest checkpoint that loads is the one a resume starts from, at that step, and
  it is at least the last save the child saw complete;
- episodes.csv up to that step is the uninterrupted run's;
- a directory with no checkpoint accepts a new start; an overwrite's old run is either
  whole (every file as before) or replaced by a new run with a checkpoint, never neither;
- the run then trains to its end, keeping ``keep_checkpoints`` checkpoints.

Children are forked from a server that has imported torch once, so a kill point costs
the run, not the interpreter. ``LIRL_LONG_FAULTS=1`` draws five times as many points.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import random
import shutil
import signal
import traceback
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
import torch

from lirl.runs.checkpoint import list_checkpoints, load_checkpoint
from lirl.runs.config import RunConfig
from lirl.runs.errors import CheckpointError, RunDirError
from lirl.runs.run_build import build_run
from lirl.runs.run_dir import asides
from lirl.runs.training_loop import train
from tests.runs.test_training import tiny

TOTAL = 120
# 2 envs, 20-step episodes; a checkpoint every 20 steps, two kept; an eval (and maybe a
# new best) every 60 steps.
SAC = tiny("sac", total_steps=TOTAL, checkpoint_every=20, eval_every=60, log_every=20)
DDPG = tiny("ddpg", seed=1, total_steps=TOTAL, checkpoint_every=20, eval_every=60, log_every=20)
BASE_STEPS = 60  # the run a resume continues, and an overwrite replaces
TARGETS = ("replace", "unlink", "rmtree", "write", "save")
POINTS = 6 * (5 if os.environ.get("LIRL_LONG_FAULTS") == "1" else 1)  # drawn per scenario
SEED = int(os.environ.get("LIRL_FAULT_SEED", "18"))
# What a child would otherwise import (seconds each: torch's optimisers pull in dynamo).
PRELOAD = [
    "torch",
    "torch._dynamo",
    "torch.utils.tensorboard",
    "lirl.runs.training_loop",
    "tests.learning_fixtures",
]


@pytest.fixture(autouse=True)
def _one_thread() -> None:
    torch.set_num_threads(1)


@pytest.fixture(scope="module")
def forked() -> Any:
    """Children forked from a server that imported torch and lirl once."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(PRELOAD)
    return context


# The child.


def _child(run_dir: str, mode: str, config: RunConfig, fault: tuple[str, int, str] | None) -> None:
    """Train ``config`` in ``run_dir`` (``mode``: start, resume, overwrite, or failing
    overwrite: its envs fail to start), SIGKILLed at ``fault`` = (target, n, before|after);
    writes ``saves`` (each completed save's step), ``counts`` (calls of each target) and,
    on an exception, ``error`` next to ``run_dir``."""
    import lirl.runs.checkpoint as checkpoint
    import lirl.runs.run_state as run_state
    import lirl.runs.training_loop as training_loop

    out = Path(run_dir).parent
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    torch.set_num_threads(1)
    counts: Counter[str] = Counter()

    def wrap(owner: Any, name: str, key: str) -> None:
        inner = getattr(owner, name)

        def wrapped(*args: Any, **kwargs: Any) -> Any:
            counts[key] += 1
            hit = fault is not None and fault[0] == key and counts[key] == fault[1]
            if hit and fault is not None and fault[2] == "before":
                os.kill(os.getpid(), signal.SIGKILL)
            result = inner(*args, **kwargs)
            if hit:
                os.kill(os.getpid(), signal.SIGKILL)
            return result

        setattr(owner, name, wrapped)

    saved = run_state.save_checkpoint

    def logged(path: Path, step: int, *args: Any, **kwargs: Any) -> Path:
        written = saved(path, step, *args, **kwargs)
        with (out / "saves").open("a") as f:
            f.write(f"{step}\n")
            f.flush()
            os.fsync(f.fileno())
        return written

    run_state.save_checkpoint = logged  # type: ignore[assignment]
    wrap(run_state, "save_checkpoint", "save")
    wrap(checkpoint, "_write_files", "write")
    wrap(os, "replace", "replace")
    wrap(os, "unlink", "unlink")
    wrap(shutil, "rmtree", "rmtree")
    if mode == "failing overwrite":

        def fail(config: RunConfig) -> None:
            raise RuntimeError("the simulator would not start")

        training_loop.make_vector_env = fail  # type: ignore[assignment]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            train(config, Path(run_dir), resume=mode == "resume", overwrite="overwrite" in mode)
    except BaseException:
        (out / "counts").write_text(json.dumps(counts))
        (out / "error").write_text(traceback.format_exc())
        raise
    (out / "counts").write_text(json.dumps(counts))


def _run_child(
    forked: Any, run_dir: Path, mode: str, config: RunConfig, fault: tuple[str, int, str] | None
) -> int:
    process = forked.Process(target=_child, args=(str(run_dir), mode, config, fault))
    process.start()
    process.join(120)
    if process.exitcode is None:
        process.kill()
        process.join()
        pytest.fail(f"the child ({mode}, {fault}) hung")
    error = run_dir.parent / "error"
    failed = error.exists() and "would not start" in error.read_text()
    assert process.exitcode in (0, -signal.SIGKILL) or (mode == "failing overwrite" and failed), (
        error.read_text() if error.exists() else process.exitcode
    )
    return int(process.exitcode)


def _saves(case: Path) -> list[int]:
    path = case / "saves"
    return [int(line) for line in path.read_text().split()] if path.exists() else []


# What the parent checks.


def _snapshot(run_dir: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(run_dir)): p.read_bytes()
        for p in sorted(run_dir.rglob("*"))
        if p.is_file() and p.name != ".lock"
    }


def _rows(run_dir: Path, upto: int) -> list[list[str]]:
    """episodes.csv rows up to step ``upto``, without the wall-clock column."""
    path = run_dir / "episodes.csv"
    lines = path.read_text().splitlines()[1:] if path.exists() else []
    return [row.split(",")[:-1] for row in lines if int(row.split(",")[0]) <= upto]


def _newest_good(run_dir: Path) -> tuple[Path, dict[str, Any]] | None:
    for path in reversed(list_checkpoints(run_dir)):
        try:
            return path, load_checkpoint(path)[0]
        except CheckpointError:
            continue
    return None


def _maybe_corrupt(run_dir: Path, rng: random.Random) -> Path | None:
    """Truncate a file of the newest checkpoint (when an older one would remain), at random."""
    kept = list_checkpoints(run_dir)
    if len(kept) < 2 or rng.random() < 0.6:
        return None
    newest = kept[-1]
    victim = newest / rng.choice(sorted(p.name for p in newest.iterdir()))
    with victim.open("r+b") as f:
        f.truncate(rng.randrange(victim.stat().st_size))
    return newest


def _resumes_at_newest_good(
    run_dir: Path, config: RunConfig, completed: int, reference: list[list[str]]
) -> int:
    """The run resumes at its newest good checkpoint's step, ≥ ``completed``; returns it."""
    expected = _newest_good(run_dir)
    assert expected is not None, "no checkpoint loads"
    path, state = expected
    step = int(state["run"]["step"])
    assert step >= completed, f"a completed save ({completed}) was lost; newest good: {path}"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = build_run(replace(config, total_steps=TOTAL + 40), run_dir, resume=True)
    run.release()
    assert run.last_checkpoint == path and run.state.step == step
    assert _rows(run_dir, step) == [r for r in reference if int(r[0]) <= step]
    return step


def _finishes(run_dir: Path, config: RunConfig, step: int) -> None:
    """Resumed once more, the run trains to its end and keeps what it should (one more when
    the kill came between its last checkpoint and that save's retention)."""
    extra = 1
    if step < TOTAL:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            assert train(config, run_dir, resume=True).state.step == TOTAL
        extra = 0
    kept = list_checkpoints(run_dir)
    assert [int(load_checkpoint(p)[0]["run"]["step"]) for p in kept][-1] == TOTAL
    assert len(kept) <= config.keep_checkpoints + extra and asides(run_dir) == []
    assert not [p for p in (run_dir / "checkpoints").iterdir() if ".partial-" in p.name]


def _points(counts: dict[str, int], rng: random.Random, n: int) -> list[tuple[str, int, str]]:
    """``n`` kill points drawn over the targets the census saw called."""
    targets = [t for t in TARGETS if counts.get(t)]
    points = [
        (target, rng.randint(1, counts[target]), rng.choice(("before", "after")))
        for target in (targets[i % len(targets)] for i in range(n))
    ]
    return sorted(set(points))


def _census(
    forked: Any, case: Path, mode: str, config: RunConfig, prepare: Callable[[Path], None]
) -> tuple[dict[str, int], list[list[str]]]:
    """An uninterrupted child: the calls of each target, and the reference episodes.csv."""
    case.mkdir()
    prepare(case / "run")
    _run_child(forked, case / "run", mode, config, None)
    counts = json.loads((case / "counts").read_text())
    return counts, _rows(case / "run", TOTAL)


def _base(tmp_path: Path) -> Path:
    """The run at step BASE_STEPS (checkpoints 40 and 60) that resumes and overwrites start from."""
    base = tmp_path / "base"
    train(replace(SAC, total_steps=BASE_STEPS), base)
    return base


def _completed(saves: list[int], corrupt: Path | None) -> int:
    """The newest completed save the run must still hold (below a checkpoint we truncated)."""
    return max([s for s in saves if corrupt is None or s < _step(corrupt)], default=0)


def _kill_and_check(
    forked: Any,
    tmp_path: Path,
    mode: str,
    config: RunConfig,
    prepare: Callable[[Path], None],
    check: Callable[[Path, list[int], list[list[str]], random.Random], None],
    fixed: tuple[tuple[str, int, str], ...] = (),
    drawn: int = POINTS,
) -> int:
    """Kill a child at ``fixed`` points and ``drawn`` random ones, ``check`` after each."""
    rng = random.Random(f"{SEED}-{mode}")
    counts, reference = _census(forked, tmp_path / "census", mode, config, prepare)
    points = sorted({*fixed, *_points(counts, rng, drawn)})
    kills = 0
    for i, fault in enumerate(points):
        case = tmp_path / f"case{i}"
        case.mkdir()
        prepare(case / "run")
        kills += _run_child(forked, case / "run", mode, config, fault) == -signal.SIGKILL
        check(case / "run", _saves(case), reference, rng)
    assert kills >= len(points) - 1, f"only {kills} of {len(points)} kill points were reached"
    return kills


# The scenarios.


@pytest.mark.slow
def test_kills_during_a_start_lose_nothing_that_completed(forked: Any, tmp_path: Path) -> None:
    def check(run: Path, saves: list[int], reference: list[list[str]], rng: random.Random) -> None:
        if not list_checkpoints(run):
            assert not saves
            build_run(SAC, run).release()  # no checkpoint, no run: a new start is accepted
            return
        corrupt = _maybe_corrupt(run, rng)
        step = _resumes_at_newest_good(run, SAC, _completed(saves, corrupt), reference)
        assert corrupt is None or Path(f"{corrupt}.corrupt").is_dir()
        _finishes(run, SAC, step)

    _kill_and_check(forked, tmp_path, "start", SAC, lambda run: None, check)


@pytest.mark.slow
def test_kills_during_a_resume_lose_nothing_that_completed(forked: Any, tmp_path: Path) -> None:
    base = _base(tmp_path)

    def prepare(run: Path) -> None:
        shutil.copytree(base, run)

    def check(run: Path, saves: list[int], reference: list[list[str]], rng: random.Random) -> None:
        corrupt = _maybe_corrupt(run, rng)
        completed = _completed([BASE_STEPS - 20, BASE_STEPS, *saves], corrupt)
        step = _resumes_at_newest_good(run, SAC, completed, reference)
        assert corrupt is None or Path(f"{corrupt}.corrupt").is_dir()
        _finishes(run, SAC, step)

    _kill_and_check(forked, tmp_path, "resume", SAC, prepare, check)


@pytest.mark.slow
def test_kills_during_an_overwrite_leave_the_old_run_whole_or_the_new_one_started(
    forked: Any, tmp_path: Path
) -> None:
    base = _base(tmp_path)
    old = _snapshot(base)

    def prepare(run: Path) -> None:
        shutil.copytree(base, run)

    def check(run: Path, saves: list[int], reference: list[list[str]], rng: random.Random) -> None:
        # The next command: recovers the directory, then refuses to start over either run.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(RunDirError, match="already holds a run"):
                train(SAC, run)
        assert asides(run) == []
        newest = _newest_good(run)
        assert newest is not None
        if newest[1]["agent_name"] == "sac":  # the old run, every file as it was
            assert not saves, "the new run saved a checkpoint, and the old run came back"
            assert _snapshot(run) == old
            return
        corrupt = _maybe_corrupt(run, rng)
        step = _resumes_at_newest_good(run, DDPG, _completed(saves, corrupt), reference)
        assert corrupt is None or Path(f"{corrupt}.corrupt").is_dir()
        _finishes(run, DDPG, step)

    # The old run's four files are moved aside by os.replace 1-4, the folder renamed by
    # the 5th; the 6th puts the new run's first checkpoint in place, then the old run goes.
    swap = tuple(("replace", k, "before") for k in range(1, 7)) + (("replace", 5, "after"),)
    _kill_and_check(forked, tmp_path, "overwrite", DDPG, prepare, check, swap, POINTS // 2)


@pytest.mark.slow
def test_kills_while_a_failed_overwrite_puts_the_old_run_back_leave_it_whole(
    forked: Any, tmp_path: Path
) -> None:
    base = _base(tmp_path)
    old = _snapshot(base)

    def prepare(run: Path) -> None:
        shutil.copytree(base, run)

    def check(run: Path, saves: list[int], reference: list[list[str]], rng: random.Random) -> None:
        assert not saves
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with pytest.raises(RunDirError, match="already holds a run"):
                train(SAC, run)  # the next command: recovers, then refuses
        assert asides(run) == [] and _snapshot(run) == old

    # os.replace 6-10 put the old run back (the folder renamed, then its four files), after
    # os.unlink 1-2 and the rmtree of tb/ removed the new run's config.json, CSV and events.
    restore = tuple(("replace", k, "before") for k in range(6, 11))
    restore += (("replace", 10, "after"), ("unlink", 1, "before"), ("unlink", 2, "after"))
    _kill_and_check(forked, tmp_path, "failing overwrite", DDPG, prepare, check, restore, 0)


def _step(checkpoint: Path) -> int:
    return int(checkpoint.name.removeprefix("step_"))
