"""Where an experiment folder stands: which trials finished, which are under way and how far.

``lirl experiment status DIR`` reads the folder (the manifest, each trial's
``result.json``, ``run.toml`` and checkpoints), so it answers while a run is going, after a
kill, or on a copy such as ``results/small``, without Ray; for the agent of a trial not
started yet, it reads the experiment files the manifest names, where they are shipped.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from lirl.experiments.manifest import read_manifest
from lirl.experiments.spec import WORLD_NAMES, load_experiments
from lirl.experiments.trial import finished, trained_to
from lirl.runs.config_file import read_run_config

ROW = re.compile(r"-s\d+$")  # a trial id less its seed: its row (agent and world)
WORLD = re.compile(f"-({'|'.join(WORLD_NAMES)})$")  # a row less its world: its variant


@dataclass(frozen=True)
class TrialStatus:
    """One trial: ``finished``, ``under way`` (trained to ``step`` of ``total`` env steps by
    its newest checkpoint; a planner's row or a trained one with its scores not all written)
    or ``not started``. A folder does not say whether a process still works on a trial."""

    id: str
    state: str
    step: int = 0
    total: int = 0
    train_seconds: float = 0.0  # a finished trial's
    eval_seconds: float | None = None  # a finished trial's (None: finished before it was timed)
    agent: str | None = None  # what it trains (lirl for no-maer); None: a planner, or unknown

    def text(self) -> str:
        if self.total and self.step < self.total:
            done = f"{self.step:,} of {self.total:,} env steps" if self.step else "no checkpoint"
            return f"under way: {done}"
        return "under way: evaluating" if self.state == "under way" else self.state


def folder_status(out: Path) -> list[TrialStatus]:
    """Every trial the folder's manifest names, in the order first asked."""
    manifest = read_manifest(out)
    agents = _spec_agents(manifest.experiments)
    found = []
    for trial_id in manifest.trials:
        folder = out / "trials" / trial_id
        result = finished(folder)
        if result is not None:
            trained = (result.get("training") or {}).get("train_seconds", 0.0)
            evaluated = result.get("evaluation_seconds")
            agent = result.get("agent") if result.get("trained") else None
            found.append(TrialStatus(trial_id, "finished", 0, 0, trained, evaluated, agent))
        elif (folder / "run.toml").is_file():
            config = read_run_config(folder / "run.toml")
            step = trained_to(folder / "run")
            found.append(
                TrialStatus(trial_id, "under way", step, config.total_steps, agent=config.agent)
            )
        elif folder.is_dir():
            found.append(TrialStatus(trial_id, "under way"))  # a planner's row
        else:
            agent = agents.get(_row_and_variant(trial_id)[1])
            found.append(TrialStatus(trial_id, "not started", agent=agent))
    return found


def _spec_agents(experiments: Iterable[str]) -> dict[str, str]:
    """Each trained variant's agent, from the experiment files (none for one not shipped)."""
    try:
        variants = load_experiments(experiments).variants
    except (OSError, ValueError, KeyError):
        return {}
    return {name: str(spec["agent"]) for name, spec in variants.items()}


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


def _row_and_variant(trial_id: str) -> tuple[str, str]:
    """A trial id less its seed (its row), and that less its world (its variant)."""
    row = ROW.sub("", trial_id)
    return row, WORLD.sub("", row)


def _bases(trial: TrialStatus) -> list[tuple[str, ...]]:
    """What a trial's cost can be read from, the likest first: its row (the variant on its
    world), its variant, its agent on its world (lirl's for no-maer), its agent."""
    row, variant = _row_and_variant(trial.id)
    keys: list[tuple[str, ...]] = [("row", row), ("variant", variant)]
    if trial.agent is not None:
        world = WORLD.search(row)
        keys += [("agent on", trial.agent, world.group(1) if world else ""), ("agent", trial.agent)]
    return keys


def _time_left(trials: list[TrialStatus], left: list[TrialStatus]) -> str:
    """What the unfinished trials should take on one core: the mean training seconds of the
    finished trials likest each (:func:`_bases`: a seed costs what its row's seeds cost),
    times the share of training still to do, plus those trials' mean evaluation seconds
    where any timed it. A finished trial that timed neither (a planner's, before
    evaluations were timed) is no basis; where none timed its evaluation, the estimate
    leaves evaluation out and says so."""
    basis: dict[tuple[str, ...], list[TrialStatus]] = {}
    for t in trials:
        if t.state == "finished" and (t.train_seconds > 0 or t.eval_seconds is not None):
            for key in _bases(t):
                basis.setdefault(key, []).append(t)
    seconds, guessed, untimed = 0.0, 0, False
    for t in left:
        like = next((basis[k] for k in _bases(t) if k in basis), None)
        if not like:
            continue
        to_train = 1.0 - min(t.step / t.total, 1.0) if t.total else 1.0
        seconds += to_train * sum(s.train_seconds for s in like) / len(like)
        timed = [s.eval_seconds for s in like if s.eval_seconds is not None]
        seconds += sum(timed) / len(timed) if timed else 0.0
        untimed |= not timed
        guessed += 1
    text = f"left: about {seconds / 3600:.1f} core-hours for {guessed} of the {len(left)} "
    text += "unfinished trials, by the finished trials of their rows, variants or agents"
    if untimed:
        text += " (evaluation left out where none of those timed it)"
    if guessed < len(left):
        text += f"; {len(left) - guessed} have no finished trial like them to go by"
    return text
