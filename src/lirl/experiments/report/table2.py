"""Table 2: every agent on Map1–3, and its claims."""

from __future__ import annotations

import itertools
from typing import Any

from lirl.experiments.report.claims import combine, verdict
from lirl.experiments.report.document import Report, metric_rows
from lirl.experiments.report.pooled import METRICS, MODES, change, compare, stat
from lirl.experiments.spec import WORLD_NAMES, Experiment


def write_section(report: Report, part: Experiment) -> None:
    report.add("## Table 2: every agent on Map1–3", "")
    report.add(
        "Mean ± 95 % interval over seeds × evaluation episodes (n per cell: "
        "seeds × episodes; planners: episodes). The paper's figure follows in brackets where "
        "its text gives one.",
        "",
    )
    metric_rows(report, part, part.worlds)
    for claim in part.claims:
        if claim["kind"] == "best":
            _claim_best(report, part, claim)
        elif claim["kind"] == "less":
            _claim_less(report, part, claim)


def _claim_best(report: Report, part: Experiment, claim: dict[str, Any]) -> None:
    """``agent`` against every other agent on every world and metric, in each action mode
    (a learned agent in the same mode, a planner as it runs), so a claim holds only where
    it holds with the mean action and with sampled actions."""
    agent, trials = claim["agent"], report.trials
    outcomes: list[str] = []
    beaten_by: list[str] = []
    for world, mode in itertools.product(part.worlds, ("mean", "sampled")):
        mine = trials.pooled(agent, world, mode)
        for other in [*part.variants, *part.planners]:
            if other == agent:
                continue
            learned = other in part.variants
            theirs = trials.pooled(other, world, mode if learned else "planner")
            how = MODES[mode] if learned else f"against {agent}'s {MODES[mode]}"
            for metric, (label, better) in METRICS.items():
                outcome = compare(stat(mine, metric), stat(theirs, metric), better)
                outcomes.append(outcome)
                if outcome == "fails":
                    beaten_by.append(f"{other} on {WORLD_NAMES[world]} ({label}, {how})")
    if not outcomes:
        verdict(report, claim, "inconclusive", "no finished trials to compare")
    elif beaten_by:
        shown = "; ".join(beaten_by[:6]) + ("; …" if len(beaten_by) > 6 else "")
        count = "1 comparison goes" if len(beaten_by) == 1 else f"{len(beaten_by)} comparisons go"
        verdict(report, claim, "fails", f"{count} against it: {shown}.")
    elif all(o == "holds" for o in outcomes):
        verdict(report, claim, "holds", "every comparison has its interval clear of the other's.")
    else:
        unsettled = sum(o == "inconclusive" for o in outcomes)
        verdict(
            report,
            claim,
            "inconclusive",
            f"none goes against it, but {unsettled} of {len(outcomes)} comparisons have "
            "overlapping intervals.",
        )


def _claim_less(report: Report, part: Experiment, claim: dict[str, Any]) -> None:
    metric, trials = claim["metric"], report.trials
    found = []
    outcomes = []
    for world, paper in claim.get("paper", {}).items():
        if world not in part.worlds:
            continue
        a = stat(trials.pooled(claim["agent"], world, "mean"), metric)
        b = stat(trials.pooled(claim["against"], world, "mean"), metric)
        outcomes.append(compare(a, b, "lower"))
        found.append(f"{WORLD_NAMES[world]} {change(a, b)} (paper {paper:+.1f} %)")
    outcome = combine(outcomes)
    verdict(
        report,
        claim,
        outcome,
        f"{claim['agent']} against {claim['against']}, "
        f"{METRICS[metric][0]}: " + "; ".join(found) + ".",
    )
