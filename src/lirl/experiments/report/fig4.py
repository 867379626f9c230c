"""Fig. 4: learning curves on Map2, the training episode each agent first reaches 90 % at,
and the claims read from them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from lirl.experiments.learning_curve import Curve, read_run, smoothed
from lirl.experiments.report.claims import claim_evaluated, verdict
from lirl.experiments.report.document import Report, metric_rows
from lirl.experiments.spec import WORLD_NAMES, Experiment

REFERENCES = ("lirl", "sac")  # drawn beside an experiment's own variants: the paper's claim

X_AXES = {"episodes": "training episode", "steps": "env steps", "minutes": "training minutes"}


def write_section(report: Report, part: Experiment) -> None:
    import matplotlib.pyplot as plt

    trials = report.trials
    world = part.worlds[0]
    report.add(f"## Fig. 4: learning curves on {WORLD_NAMES[world]}", "")
    rows = [[v for v in part.variants if v not in part.ours]]
    if part.ours:
        rows.append([*(v for v in REFERENCES if v in part.variants), *part.ours])
    report.add(
        "Coverage of each training episode (sampled actions, as trained), smoothed over 5 "
        "episodes, against training episodes, env steps and training wall-clock (which "
        "depends on what else the machine ran: the loads are in the footer); the line is the "
        "mean over seeds and the band one standard deviation."
        + (" Top: the paper's agents; below: ours, beside LIRL and SAC." if part.ours else ""),
        "",
    )
    fig, axes = plt.subplots(len(rows), len(X_AXES), figsize=(15, 4 * len(rows)), squeeze=False)
    colours = _row_colours(rows)
    reached: dict[str, list[float | None]] = {}
    for row, variants in zip(axes, rows, strict=True):
        for variant in variants:
            curves = [
                read_run(trials.out / "trials" / r["id"] / "run", variant)
                for r in trials.of(variant, world)
            ]
            curves = [c for c in curves if len(c.steps)]
            if not curves:
                continue
            reached[variant] = [_first_at(smoothed(c.coverage_pct, 5), 90.0) for c in curves]
            for axis, xs in zip(row, X_AXES, strict=True):
                _band(axis, curves, xs, variant, colours[variant])
        for axis, label in zip(row, X_AXES.values(), strict=True):
            axis.set_xlabel(label)
            axis.set_ylabel("coverage %")
            axis.axhline(90.0, color="grey", lw=0.8, ls="--")
            if axis.get_legend_handles_labels()[0]:
                axis.legend(fontsize=8)
    if not reached:
        report.add(
            "No training episode finished within this scale's budget and training horizon: "
            "no curve to draw.",
            "",
        )
        plt.close(fig)
    else:
        fig.tight_layout()
        report.figure(fig, "fig4_learning_curves", f"learning curves on {WORLD_NAMES[world]}")
    report.add("| agent | first episode at 90 % (per seed) | paper |", "|---|---|---|")
    for variant, firsts in reached.items():
        paper = part.paper.get(world, {}).get(variant, {}).get("episodes_to_90", "")
        shown = ", ".join("not reached" if f is None else str(int(f)) for f in firsts)
        report.add(f"| {variant} | {shown} | {paper} |")
    report.add("")
    report.add(
        "Evaluated after training, every agent at the same env steps (the scale's budget), "
        "under the evaluation protocol (mean ± 95 % interval over seeds × episodes); the "
        "wall-clock each took is in the throughput table below.",
        "",
    )
    metric_rows(report, part, [world])
    for claim in part.claims:
        if claim["kind"] == "sooner":
            _claim_sooner(report, claim, reached)
        elif claim["kind"] == "evaluated":
            claim_evaluated(report, claim, world)


def _claim_sooner(
    report: Report, claim: dict[str, Any], reached: dict[str, list[float | None]]
) -> None:
    """``agent``'s seeds reach 90 % in fewer training episodes than ``against``'s."""
    mine, theirs = reached.get(claim["agent"], []), reached.get(claim["against"], [])
    if not mine or not theirs:
        missing = [a for a in (claim["agent"], claim["against"]) if not reached.get(a)]
        reason = f"no finished trial with a finished training episode of {', '.join(missing)}"
        verdict(report, claim, "inconclusive", reason + " yet.")
        return
    a = [math.inf if f is None else f for f in mine]
    b = [math.inf if f is None else f for f in theirs]
    if all(math.isinf(x) for x in a + b):
        verdict(
            report,
            claim,
            "inconclusive",
            "neither reaches 90 % in a training episode within this scale's budget and "
            "training horizon (its train_time_cap): the claim is not tested.",
        )
    elif max(a) < min(b):
        verdict(
            report,
            claim,
            "holds",
            f"every {claim['agent']} seed gets there before every {claim['against']} seed.",
        )
    elif max(b) < min(a):
        verdict(report, claim, "fails", f"every {claim['against']} seed gets there first.")
    else:
        verdict(report, claim, "inconclusive", "the seeds of the two interleave.")


def _first_at(values: np.ndarray, level: float) -> float | None:
    above = np.flatnonzero(values >= level)
    return float(above[0] + 1) if above.size else None


def _row_colours(rows: list[list[str]]) -> dict[str, Any]:
    """One colour per agent, distinct within each row, and LIRL's and SAC's the same in
    both: each row's agents take tab20's ten strong colours in turn, then its ten pale ones."""
    import matplotlib.pyplot as plt

    palette = plt.get_cmap("tab20")
    shades = [*range(0, 20, 2), *range(1, 20, 2)]
    colours = {v: palette(shades[i]) for i, v in enumerate(REFERENCES)}
    for variants in rows:
        free = [shades[i] for i in range(len(REFERENCES), len(shades))]
        for variant in (v for v in variants if v not in colours):
            colours[variant] = palette(free.pop(0) if free else shades[-1])
    return colours


def _band(axis: Any, curves: list[Curve], xs: str, label: str, colour: Any) -> None:
    """Seeds averaged episode by episode, up to the shortest; x is the seeds' mean step or
    minute of that episode."""
    length = min(len(c.steps) for c in curves)
    ys = np.stack([smoothed(c.coverage_pct, 5)[:length] for c in curves])
    if xs == "episodes":
        x = np.arange(1, length + 1, dtype=np.float64)
    else:
        per_seed = [c.steps if xs == "steps" else 60.0 * c.hours for c in curves]
        x = np.mean([values[:length] for values in per_seed], axis=0)
    mean, std = ys.mean(axis=0), ys.std(axis=0)
    axis.plot(x, mean, color=colour, label=f"{label} (n={len(curves)})")
    axis.fill_between(x, mean - std, mean + std, color=colour, alpha=0.2)
