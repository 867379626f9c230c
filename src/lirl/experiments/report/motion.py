"""How the evaluation episodes moved: what "stalled" in Table 2 means for each agent.

A stalled episode covered nothing new for the world's stall time, and a policy gets there
two ways: standing nearly still (a short path, little turning) or circling over covered
ground (a long path, fast turning, high overlap). Medians per map, agent and action mode
tell the two apart, from the same evaluation files as the tables.
"""

from __future__ import annotations

import statistics
from typing import Any

from lirl.experiments.report.document import Report, ends_text
from lirl.experiments.report.pooled import MODES, agent_modes
from lirl.experiments.spec import WORLD_NAMES, Experiment

RECORDED = ("path_length_m", "sim_time_min", "total_turning_rad", "overlap_pct")
COLUMNS = (
    ("path, m", lambda e: e["path_length_m"], 0),
    ("minutes", lambda e: e["sim_time_min"], 1),
    ("turning, rad/min", lambda e: e["total_turning_rad"] / max(e["sim_time_min"], 1e-9), 1),
    ("overlap %", lambda e: e["overlap_pct"], 1),
)


def write_section(report: Report, experiment: Experiment) -> None:
    report.add("## How the evaluation episodes moved", "")
    report.add(
        "Medians over seeds × evaluation episodes. A policy standing nearly still until the "
        "stall limit has a short path and little turning; one circling over covered ground "
        "a long path, fast turning and a high overlap.",
        "",
    )
    rows = []
    for world in experiment.worlds:
        for agent, key in agent_modes(experiment):
            episodes = [
                e
                for e in report.trials.pooled(agent, world, key)
                if all(k in e for k in RECORDED)  # older evaluation files lack them
            ]
            if episodes:
                rows.append(_row(WORLD_NAMES[world], agent, key, episodes))
    if not rows:
        report.add("No evaluation episode records its motion yet.", "")
        return
    report.add(
        "| map | agent | actions | n | " + " | ".join(c[0] for c in COLUMNS) + " | ended |",
        "|" + "---|" * (5 + len(COLUMNS)),
        *rows,
        "",
    )


def _row(world: str, agent: str, key: str, episodes: list[dict[str, Any]]) -> str:
    medians = [
        f"{statistics.median(value(e) for e in episodes):.{digits}f}"
        for _, value, digits in COLUMNS
    ]
    cells = [world, agent, MODES[key], str(len(episodes)), *medians, ends_text(episodes)]
    return "| " + " | ".join(cells) + " |"
