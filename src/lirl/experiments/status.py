"""Where an experiment folder stands: which trials finished, which are under way and how far.

``lirl experiment status DIR`` reads only the folder (the manifest, each trial's
``result.json``, ``run.toml`` and checkpoints), so it answers while a run is going, after a
kill, or on a copy such as ``results/small``, without Ray.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lirl.experiments.manifest import read_manifest
from lirl.experiments.trial import finished, trained_to
from lirl.runs.config_file import read_run_config


@dataclass(frozen=True)
class TrialStatus:
    """One trial: ``finished``, ``under way`` (trained to ``step`` of ``total`` env steps by
    its newest checkpoint; a planner's row or a trained one with its scores not all written)
    or ``not started``. A folder does not say whether a process still works on a trial."""

    id: str
    state: str
    step: int = 0
    total: int = 0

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
        if finished(folder) is not None:
            found.append(TrialStatus(trial_id, "finished"))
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
    return "\n".join(lines)
