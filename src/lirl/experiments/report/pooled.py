"""Evaluation episodes pooled over an experiment's trials, and the statistics the report
reads from them.

A metric's mean and 95 % interval pool seeds × evaluation episodes (n is stated; a
Student-t interval, so few values give a wide one); time to 95 % averages the episodes that
reached it and says how many did. A comparison holds when the intervals of the two agents
do not overlap, fails when they do not overlap the other way, and is inconclusive otherwise.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lirl.evaluation.metrics import summarize
from lirl.experiments.manifest import read_manifest
from lirl.experiments.spec import Experiment
from lirl.experiments.trial import RESULT

METRICS = {  # name → (label, better)
    "coverage": ("coverage %", "higher"),
    "t95_min": ("time to 95 % (min)", "lower"),
    "path_efficiency": ("path efficiency (m²/m)", "higher"),
    "collisions_per_min": ("collisions / min", "lower"),
}

MODES = {"mean": "mean action", "sampled": "sampled actions", "planner": "planner"}
ENDS = {"goal": "goal", "collision": "collision", "time_limit": "time cap",
        "stalled": "stalled", "done": "done", "max_steps": "step cap"}  # fmt: skip


def agent_modes(part: Experiment) -> Iterator[tuple[str, str]]:
    """Every agent of ``part`` with each evaluation it has, in the report's order: a learned
    agent's mean and sampled actions, a planner's one run."""
    for agent in [*part.variants, *part.planners]:
        for key in ("mean", "sampled") if agent in part.variants else ("planner",):
            yield agent, key


@dataclass(frozen=True)
class Stat:
    """A pooled metric: mean ± half-width over n values; ``missing`` never reached it."""

    mean: float
    half: float
    n: int
    missing: int = 0

    @classmethod
    def of(cls, values: Iterable[float | None]) -> Stat:
        v = [math.nan if x is None else float(x) for x in values]
        s = summarize(v)
        return cls(s.mean, s.ci95, s.n, s.missing)

    def text(self, digits: int = 1) -> str:
        if self.n == 0:
            return f"not reached (0 of {self.missing})"
        core = f"{self.mean:.{digits}f}"
        notes = [f"{self.n} of {self.n + self.missing}"] if self.missing else []
        if self.n == 1:
            notes.append("no interval")  # one value: its ± would read as certainty
        else:
            core += f" ± {self.half:.{digits}f}"
        return core + (f" ({', '.join(notes)})" if notes else "")

    @property
    def low(self) -> float:
        return self.mean - self.half

    @property
    def high(self) -> float:
        return self.mean + self.half


class Trials:
    """The finished trials of an experiment folder and their evaluation episodes."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.manifest = read_manifest(out)
        self.results: dict[str, dict[str, Any]] = {}
        for trial_id in self.manifest.trials:
            path = out / "trials" / trial_id / RESULT
            if path.is_file():
                self.results[trial_id] = json.loads(path.read_text())
        if not self.results:
            raise ValueError(f"{out}: no finished trial yet (run `lirl experiment run` first)")

    def of(self, variant: str, world: str) -> list[dict[str, Any]]:
        return [r for r in self.results.values() if r["variant"] == variant and r["world"] == world]

    def episodes(self, result: dict[str, Any], key: str) -> list[dict[str, Any]]:
        path = self.out / "trials" / result["id"] / f"eval_{key}.json"
        return json.loads(path.read_text())["episodes"] if path.is_file() else []

    def pooled(self, variant: str, world: str, key: str) -> list[dict[str, Any]]:
        return [e for r in self.of(variant, world) for e in self.episodes(r, key)]


def stat(episodes: list[dict[str, Any]], metric: str) -> Stat:
    return Stat.of(e.get(metric) for e in episodes)


def compare(a: Stat, b: Stat, better: str) -> str:
    """'holds' when a beats b with intervals apart, 'fails' when b beats a, else 'inconclusive'
    (always with fewer than two values a side: one value has no interval)."""
    if a.n < 2 or b.n < 2:
        return "inconclusive"
    a_wins = a.high < b.low if better == "lower" else a.low > b.high
    b_wins = b.high < a.low if better == "lower" else b.low > a.high
    return "holds" if a_wins else "fails" if b_wins else "inconclusive"


def change(a: Stat, b: Stat) -> str:
    """a relative to b, in per cent."""
    if a.n == 0 or b.n == 0 or b.mean == 0:
        return "n/a"
    return f"{100.0 * (a.mean - b.mean) / abs(b.mean):+.1f} %"
