"""Where an experiment folder stands: which trials finished, which are under way and how far.

``lirl experiment status DIR`` reads only the folder (the manifest, each trial's
``result.json``, ``run.toml`` and checkpoints), so it answers while a run is going, after a
kill, or on a copy such as ``results/small``, without Ray.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from lirl.experiments.manifest import read_manifest
from lirl.experiments.trial import finished, trained_to
from lirl.runs.config_file import read_run_config

ROW = re.compile(r"-s\d+$")  # a trial id less its seed: its row (agent and world)
WORLD = re.compile(r"-(office|warehouse|outdoor)$")  # a row less its world: its variant


@dataclass(frozen=True)
class TrialStatus:
    """One trial: ``finished``, ``under way`` (trained to ``step`` of ``total`` env steps by
    its newest checkpoint; a planner's row or a trained one with its scores not all written)
    or ``not started``. A folder does not say whether a process still works on a trial."""

    id: str
    state: str
    step: int = 0
    total: int = 0
    seconds: float = 0.0  # a finished trial's training and evaluation seconds
    evaluation_timed: bool = True  # False: finished before evaluations were timed

    def text(self) -> str:
        if self.total and self.step < self.total:
            done = f"{self.step:,} of {self.total:,} env steps" if self.step else "no checkpoint"
            return f"under way: {done}"
        return "under way: evaluating" if self.state == "under way" else self.state


def folder_status(out: Path) -> list[TrialStatus]:
    """Every trial the folder's manifest names, in the order first asked."""
    found = []
    for trial_id in read_manifest(out).trials:
        folder = out / "trials" / trial_id
        result = finished(folder)
        if result is not None:
            spent = result.get("training", {}).get("train_seconds", 0.0)
            spent += result.get("evaluation_seconds", 0.0)
            timed = "evaluation_seconds" in result
            found.append(TrialStatus(trial_id, "finished", seconds=spent, evaluation_timed=timed))
        elif (folder / "run.toml").is_file():
            total = read_run_config(folder / "run.toml").total_steps
            found.append(TrialStatus(trial_id, "under way", trained_to(folder / "run"), total))
        elif folder.is_dir():
            found.append(TrialStatus(trial_id, "under way"))  # a planner's row
        else:
            found.append(TrialStatus(trial_id, "not started"))
    return found


def status_text(out: Path) -> str:
    """A count of each state, then one line per trial under way."""
    manifest = read_manifest(out)
    trials = folder_status(out)
    counts = {
        s: sum(t.state == s for t in trials) for s in ("finished", "under way", "not started")
    }
    asked = ", ".join(manifest.experiments)
    lines = [
        f"{out}: {asked} at --scale {manifest.scale}, {len(trials)} trials",
        ", ".join(f"{n} {state}" for state, n in counts.items() if n),
    ]
    under_way = [t for t in trials if t.state == "under way"]
    width = max((len(t.id) for t in under_way), default=0)
    lines += [f"  {t.id:<{width}}  {t.text()}" for t in under_way]
    left = [t for t in trials if t.state != "finished"]
    if left:
        lines.append(_time_left(trials, left))
    return "\n".join(lines)


def _time_left(trials: list[TrialStatus], left: list[TrialStatus]) -> str:
    """What the unfinished trials should take on one core, from the finished trials of their
    rows (the same variant on the same world: a seed costs what its row's seeds cost) or,
    lacking those, of their variant on another world, less the training an unfinished one
    has done. A trial finished before its evaluation was timed counts its training alone,
    so the estimate is low by that evaluation."""
    spent_by: dict[str, list[float]] = {}
    for t in trials:
        if t.state == "finished":
            row = ROW.sub("", t.id)
            for key in {row, WORLD.sub("", row)}:
                spent_by.setdefault(key, []).append(t.seconds)
    untimed = any(t.state == "finished" and not t.evaluation_timed for t in trials)
    hours, guessed = 0.0, 0
    for t in left:
        row = ROW.sub("", t.id)
        spent = spent_by.get(row) or spent_by.get(WORLD.sub("", row))
        if spent:
            done = t.step / t.total if t.total else 0.0
            hours += sum(spent) / len(spent) * (1.0 - done) / 3600.0
            guessed += 1
    text = f"left: about {hours:.1f} core-hours for {guessed} of the {len(left)} unfinished"
    text += " trials, by the finished trials of their rows or variants"
    if untimed:
        text += " (training alone, where a trial finished before its evaluation was timed)"
    if guessed < len(left):
        text += f"; {len(left) - guessed} have no finished trial of their variant to go by"
    return text
