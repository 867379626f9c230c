"""Progress a person can follow: a rich bar on a terminal, plain lines anywhere else.

rich draws its bar only on a terminal; written to a log file, a pipe or a CI console
it shows nothing until the end, so a long run there read "0/400" for hours. Without a
terminal, :class:`Progress` prints one plain line when it starts, one every
``every_s`` seconds while it runs and one when it ends, e.g.
``train 1,200/400,000 (0.3 %)  85.2 steps/s  elapsed 0:00:14, about 1:18:02 left``.
Both go to stderr, so a command's own output on stdout (a JSON summary) stays clean.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any, TextIO

PLAIN_EVERY_S = 30.0
"""Seconds between two plain progress lines."""


def on_a_terminal(stream: TextIO | None = None) -> bool:
    """Whether ``stream`` (stderr by default) is a terminal, as rich decides it."""
    from rich.console import Console

    console = Console(stderr=True) if stream is None else Console(file=stream)
    return bool(console.is_terminal)


def count(value: float) -> str:
    """A whole count with thousands separators: ``1,200``."""
    return f"{value:,.0f}"


def _clock(seconds: float) -> str:
    whole = int(max(seconds, 0.0))
    return f"{whole // 3600}:{whole // 60 % 60:02d}:{whole % 60:02d}"


class Progress:
    """``update(done, stats)`` towards ``total``: a rich bar on a terminal, else plain lines.

    ``enabled=False`` shows nothing; ``terminal`` overrides the detection (tests, or a
    caller that knows better); ``shown`` formats ``done`` and ``total`` (whole counts by
    default, e.g. :func:`count`; simulated minutes in an episode).
    """

    def __init__(
        self,
        label: str,
        total: float,
        *,
        done: float = 0.0,
        enabled: bool = True,
        every_s: float | None = None,
        stream: TextIO | None = None,
        terminal: bool | None = None,
        shown: Callable[[float], str] = count,
    ) -> None:
        self.label = label
        self.total = float(total)
        self.done = float(done)
        self.stats = ""
        self.enabled = enabled
        self.every_s = PLAIN_EVERY_S if every_s is None else every_s
        self.shown = shown
        self._stream = stream
        self._bar: Any = None
        self._task: Any = None
        self._t0 = time.monotonic()
        self._d0 = self.done
        self._printed_at: float | None = None
        self._printed: tuple[float, str] | None = None
        self._running = False
        if enabled and (on_a_terminal(stream) if terminal is None else terminal):
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            console = Console(stderr=True) if stream is None else Console(file=stream)
            self._bar = Progress(
                TextColumn(f"[bold]{label}"),
                BarColumn(),
                TextColumn("{task.fields[shown]}"),
                TextColumn("{task.fields[stats]}"),
                TimeRemainingColumn(),
                console=console,
                transient=True,
            )
            self._task = self._bar.add_task(
                label, total=self.total, completed=self.done, shown=self._fraction(), stats=""
            )

    @property
    def plain(self) -> bool:
        """Whether this shows plain lines (enabled, and no terminal to draw a bar on)."""
        return self.enabled and self._bar is None

    def __enter__(self) -> Progress:
        self.start()
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def start(self) -> None:
        if self._running or not self.enabled:
            return
        self._running = True
        self._t0 = time.monotonic()
        self._d0 = self.done
        if self._bar is not None:
            self._bar.start()
        else:
            self._line()

    def update(self, done: float, stats: str | None = None) -> None:
        """Now at ``done`` (with ``stats``, e.g. a speed, shown after the count)."""
        self.done = float(done)
        if stats is not None:
            self.stats = stats
        if self._bar is not None:
            self._bar.update(
                self._task, completed=self.done, shown=self._fraction(), stats=self.stats
            )
        elif self.plain and self._running:
            assert self._printed_at is not None
            if time.monotonic() - self._printed_at >= self.every_s:
                self._line()

    def advance(self, amount: float = 1.0) -> None:
        self.update(self.done + amount)

    def note(self, text: str) -> None:
        """One line of what is happening now (``writing episode.gif``), above a bar."""
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.console.print(text, markup=False, highlight=False)
        else:
            print(text, file=self._out(), flush=True)

    def close(self) -> None:
        """End the bar, or print the last plain line (if it says something new)."""
        if not self._running:
            return
        self._running = False
        if self._bar is not None:
            self._bar.stop()
        elif self._printed != (self.done, self.stats):
            self._line()

    def _out(self) -> TextIO:
        return sys.stderr if self._stream is None else self._stream

    def _fraction(self) -> str:
        return f"{self.shown(self.done)}/{self.shown(self.total)}"

    def _line(self) -> None:
        now = time.monotonic()
        elapsed = now - self._t0
        text = f"{self.label} {self._fraction()}"
        if self.total > 0:
            text += f" ({100.0 * self.done / self.total:.1f} %)"
        if self.stats:
            text += f"  {self.stats.strip()}"
        text += f"  elapsed {_clock(elapsed)}"
        rate = (self.done - self._d0) / elapsed if elapsed > 0 else 0.0
        if 0 < self.done < self.total and rate > 0:
            text += f", about {_clock((self.total - self.done) / rate)} left"
        print(text, file=self._out(), flush=True)
        self._printed_at = now
        self._printed = (self.done, self.stats)
