"""The one timer the benchmark scripts share: the median wall time of repeated calls."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable


def median_seconds(
    fn: Callable[[], object],
    repeats: int,
    warmup: int = 1,
    clock: Callable[[], float] = time.perf_counter,
) -> float:
    """Median seconds of ``repeats`` calls of ``fn`` after ``warmup`` untimed ones
    (the first call pays for JIT compilation and allocator growth).

    ``clock=time.process_time`` counts this process's CPU seconds instead of wall
    time: on a machine shared with other jobs it leaves out the time spent waiting
    for a core (single-threaded work only; it sums every thread's time)."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append(clock() - start)
    return statistics.median(times)
