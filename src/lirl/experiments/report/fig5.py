"""Fig. 5: coverage before and after the obstacles change mid-episode on Map3, the share of
its coverage each agent keeps, and the claim."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lirl.experiments.report.claims import combine, settled, verdict
from lirl.experiments.report.document import Report
from lirl.experiments.report.pooled import MODES, Stat, agent_modes, compare, stat
from lirl.experiments.spec import WORLD_NAMES, Experiment


def write_section(report: Report, part: Experiment) -> None:
    import matplotlib.pyplot as plt

    trials = report.trials
    world = part.worlds[0]
    report.add(f"## Fig. 5: obstacles changing mid-episode on {WORLD_NAMES[world]}", "")
    times = sorted(
        {c.time / 60.0 for r in trials.results.values() if r["world"] == world for c in _changes(r)}
    )
    report.add(
        "Mean coverage over time with the changes (solid) and without (dashed), same map "
        "and seeds, with the mean action (left) and sampled actions (right); changes at "
        + ", ".join(f"{t:.1f}" for t in times)
        + " min. Met: the episodes still running at the first change (one that reached its "
        "goal or stalled before it never met a change). Kept: final coverage with the changes "
        "over final coverage without, per cent, over the episodes that met a change.",
        "",
    )
    first = times[0] if times else math.inf
    fig, panels = plt.subplots(1, 2, figsize=(14, 4.5), sharey=True)
    axes = dict(zip(("mean", "sampled"), panels, strict=True))
    report.add(
        "| agent | actions | coverage without | coverage with | met | kept | paper |",
        "|---|---|---|---|---|---|---|",
    )
    kept: dict[tuple[str, str], Stat] = {}  # (agent, action mode): over the episodes met
    for agent, key in agent_modes(part):
        plain = trials.pooled(agent, world, key)
        changed = trials.pooled(agent, world, f"{key}_changed")
        if not plain or not changed:
            continue
        # An episode without its length (written before it was recorded) counts as met.
        met = [
            (p, c)
            for p, c in zip(plain, changed, strict=True)
            if c.get("sim_time_min", math.inf) >= first
        ]
        share = Stat.of(
            100.0 * c["coverage"] / p["coverage"] if p["coverage"] else math.nan for p, c in met
        )
        paper = part.paper.get(world, {}).get(agent, {}).get("kept", "") if key != "sampled" else ""
        report.add(
            f"| {agent} | {MODES[key]} | {stat(plain, 'coverage').text()} | "
            f"{stat(changed, 'coverage').text()} | {len(met)} of {len(changed)} | "
            f"{share.text() if met else 'n/a'} | {paper} |"
        )
        if met:
            kept[agent, key] = share
        for mode in ("mean", "sampled") if key == "planner" else (key,):
            (line,) = axes[mode].plot(*_mean_curve(changed), label=agent)
            axes[mode].plot(*_mean_curve(plain), color=line.get_color(), ls="--", lw=0.8)
    report.add("")
    if not any(axis.lines for axis in panels):
        plt.close(fig)
        report.add("No finished trial with the changes yet: no curve to draw.", "")
    else:
        for mode, axis in axes.items():
            for t in times:
                axis.axvline(t, color="grey", lw=0.8)
            axis.set_title(f"learned agents: {MODES[mode]}; planners as they run", fontsize=10)
            axis.set_xlabel("minutes")
            axis.legend(fontsize=8)
        panels[0].set_ylabel("coverage %")
        report.figure(fig, "fig5_changes", "coverage before and after the changes")
    for claim in part.claims:
        _claim_kept(report, claim, world, kept, first)


def _claim_kept(
    report: Report,
    claim: dict[str, Any],
    world: str,
    kept: dict[tuple[str, str], Stat],
    first: float,
) -> None:
    """``agent`` keeps more than ``against`` with the mean action and with sampled actions,
    each over the episodes that met a change: a claim holds only where it holds in both."""
    agents = (claim["agent"], claim["against"])
    absent = [x for x in agents if not report.trials.pooled(x, world, "mean_changed")]
    if absent:
        reason = f"no finished trial of {' or '.join(absent)} with the changes yet."
        verdict(report, claim, "inconclusive", reason)
        return
    outcomes, found = [], []
    for key in ("mean", "sampled"):
        unmet = [x for x in agents if (x, key) not in kept]
        if unmet:
            outcomes.append("inconclusive")
            found.append(
                f"{MODES[key]}: no episode of {' or of '.join(unmet)} met a change (each ended "
                f"before the first, at {first:.1f} min)"
            )
            continue
        a, b = kept[agents[0], key], kept[agents[1], key]
        outcome = compare(a, b, "higher")
        outcomes.append(outcome)
        found.append(
            f"{MODES[key]}: {agents[0]} keeps {a.text()} %, {agents[1]} {b.text()} % "
            f"(episodes that met a change: {a.n}, {b.n}; {settled(outcome, a, b)})"
        )
    verdict(report, claim, combine(outcomes), "; ".join(found) + ".")


def _changes(result: dict[str, Any]) -> list[Any]:
    from lirl.world.config import ObstacleChange

    return [
        ObstacleChange(**{**c, "geometry": tuple(c["geometry"])})
        for c in result["protocol"].get("changes", ())
    ]


def _mean_curve(episodes: list[dict[str, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Coverage (per cent) against minutes, averaged over episodes on a shared time grid."""
    end = max(c[-1][0] for e in episodes for c in [e["curve"]])
    grid = np.linspace(0.0, end, 200)
    ys = [
        np.interp(grid, [p[0] for p in e["curve"]], [100.0 * p[1] for p in e["curve"]])
        for e in episodes
    ]
    return grid, np.mean(ys, axis=0)
