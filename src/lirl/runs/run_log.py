"""What a run reports while it trains: TensorBoard scalars, progress, episodes.csv.

Kept apart from the loop so the loop reads like Algorithm 1 and a test can
run it silently (``progress=False``, no ``log_dir``).

A run that restarts from a checkpoint at step N (a resume) reports steps
after N again, so both logs forget what they hold past N: TensorBoard by
``purge_step`` (its readers drop the older events from N + 1 on), the CSV by
rewriting itself without those rows. Neither then shows a step twice.
"""

from __future__ import annotations

import csv
import os
import time
from collections import deque
from pathlib import Path
from types import TracebackType
from typing import Any, TextIO

import numpy as np

from lirl.evaluation.progress import Progress


class RunLog:
    """TensorBoard writer + progress + recent-episode statistics.

    The progress is a rich bar on a terminal and, without one (a log file, a pipe, CI),
    a plain line every ``plain_every_s`` seconds (:class:`lirl.evaluation.progress.Progress`).
    """

    def __init__(
        self,
        log_dir: Path | None,
        total_steps: int,
        start_step: int,
        progress: bool,
        *,
        stream: TextIO | None = None,
        terminal: bool | None = None,
        plain_every_s: float | None = None,
    ) -> None:
        self.writer: Any = None
        if log_dir is not None:
            from torch.utils.tensorboard import SummaryWriter

            purge = start_step + 1 if start_step > 0 else None
            self.writer = SummaryWriter(str(log_dir), purge_step=purge)
        self.returns: deque[float] = deque(maxlen=20)
        self.coverages: deque[float] = deque(maxlen=20)
        self._t0 = time.perf_counter()
        self._s0 = start_step
        self._progress: Progress | None = None
        if progress:
            self._progress = Progress(
                "train",
                total_steps,
                done=start_step,
                stream=stream,
                terminal=terminal,
                every_s=plain_every_s,
            )

    def __enter__(self) -> RunLog:
        if self._progress is not None:
            self._progress.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        if self._progress is not None:
            self._progress.close()
            self._progress = None
        if self.writer is not None:
            self.writer.close()
            self.writer = None

    def steps_per_second(self, step: int) -> float:
        return (step - self._s0) / max(time.perf_counter() - self._t0, 1e-9)

    def finish(self, step: int) -> None:
        """The loop has stopped at ``step``: the progress shows where (it ticks only every
        ``log_every`` steps), before its last line."""
        if self._progress is not None:
            self._progress.update(step)

    def episode(self, step: int, episode_return: float, coverage: float | None) -> None:
        if self._progress is not None:  # between ticks too: a plain line stays on time
            self._progress.update(step)
        self.returns.append(episode_return)
        self.scalar("episode/return", episode_return, step)
        if coverage is not None:
            self.coverages.append(coverage)
            self.scalar("episode/coverage", coverage, step)

    def scalar(self, name: str, value: float, step: int) -> None:
        if self.writer is not None:
            self.writer.add_scalar(name, value, step)

    def scalars(self, values: dict[str, float], step: int, prefix: str = "") -> None:
        for name, value in values.items():
            self.scalar(prefix + name, value, step)

    def tick(self, step: int) -> None:
        """Refresh the bar and log steps/s."""
        sps = self.steps_per_second(step)
        self.scalar("time/steps_per_s", sps, step)
        if self._progress is None:
            return
        stats = f"{sps:6.1f} steps/s"
        if self.returns:
            stats += f"  return {np.mean(self.returns):8.2f}"
        if self.coverages:
            stats += f"  coverage {100 * np.mean(self.coverages):5.1f}%"
        self._progress.update(step, stats)


class EpisodeCsv:
    """episodes.csv: one row per finished training episode (the learning curve).

    ``stage`` is the curriculum stage the episode was drawn from (empty without
    a curriculum) and ``seconds`` the run's training wall-clock at its end,
    summed over resumes, so curves can be read against time as well as steps.
    Opened at ``start_step`` > 0, rows past that step (written by a run killed
    after its last checkpoint) are dropped first; a file of an older run
    without the last two columns gets them, empty. The header is written and
    flushed as soon as the file is empty, so a run killed before its first
    episode still leaves a well-formed file.
    """

    HEADER = ("step", "episode", "return", "coverage", "stage", "seconds")

    def __init__(self, path: Path, start_step: int = 0) -> None:
        if start_step > 0 and path.exists():
            _drop_rows_after(path, start_step)
        self.file = path.open("a", newline="")
        self.writer = csv.writer(self.file)
        if self.file.tell() == 0:
            self.writer.writerow(self.HEADER)
            self.file.flush()

    def __enter__(self) -> EpisodeCsv:
        return self

    def __exit__(self, *exc: object) -> None:
        self.file.close()

    def row(
        self,
        step: int,
        episode: int,
        ret: float,
        coverage: float | None,
        stage: int | None = None,
        seconds: float | None = None,
    ) -> None:
        self.writer.writerow(
            [
                step,
                episode,
                f"{ret:.6g}",
                _blank(coverage),
                _blank(stage),
                "" if seconds is None else f"{seconds:.1f}",
            ]
        )
        self.file.flush()


def _blank(value: object) -> object:
    return "" if value is None else value


def _drop_rows_after(path: Path, step: int) -> None:
    """Rewrite ``path`` (atomically) with only the rows of steps ≤ ``step``.

    A half-written last line (a kill mid-row) does not parse and goes too;
    rows of the older four-column file are padded to the current header.
    """
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    width = len(rows[0]) if rows else len(EpisodeCsv.HEADER)
    padding = [""] * (len(EpisodeCsv.HEADER) - width)
    kept = [list(EpisodeCsv.HEADER)] + [
        row + padding
        for row in rows[1:]
        if len(row) == width and row[0].isdigit() and int(row[0]) <= step
    ]
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with tmp.open("w", newline="") as f:
        csv.writer(f).writerows(kept)
    os.replace(tmp, path)
