"""The experiment report: the paper's tables and figures from the trials, beside the paper's.

``lirl experiment report DIR`` reads what ``lirl experiment run`` left in ``DIR`` and writes
``report.md`` (figures as PNG beside it) and, with ``--html``, one self-contained
``report.html``. Every number is computed here from the trials' evaluation files; each
claim of the paper gets a verdict the numbers decide (holds, does not hold, inconclusive
at this scale) with the reason. Nothing is written by hand.

Statistics: a metric's mean and 95 % interval pool seeds × evaluation episodes (n is
stated; a Student-t interval, so few values give a wide one); time to 95 % averages the
episodes that reached it and says how many did. A comparison holds when the intervals of
the two agents do not overlap, fails when they do not overlap the other way, and is
inconclusive otherwise.
"""

from __future__ import annotations

import base64
import itertools
import json
import math
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lirl.evaluation.metrics import summarize
from lirl.evaluation.report import save_figure
from lirl.experiments.learning_curve import Curve, read_run, smoothed
from lirl.experiments.manifest import read_manifest
from lirl.experiments.spec import WORLD_NAMES, Experiment, load_experiments, load_scale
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
REFERENCES = ("lirl", "sac")  # drawn beside an experiment's own variants: the paper's claim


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


class Report:
    """Sections of Markdown and the figures they embed."""

    def __init__(self, trials: Trials, figures: Path) -> None:
        self.trials = trials
        self.figures = figures
        self.lines: list[str] = []
        self.images: list[Path] = []

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def figure(self, fig: Any, name: str, caption: str) -> None:
        path = save_figure(fig, self.figures / f"{name}.png")
        self.images.append(path)
        self.add(f"![{caption}]({path.parent.name}/{path.name})", "")

    def markdown(self) -> str:
        return "\n".join(self.lines) + "\n"


def write_report(out: Path, html: bool = False) -> list[Path]:
    """Write ``report.md`` (and ``report.html``) for the experiment folder ``out``."""
    trials = Trials(out)
    experiment = load_experiments(trials.manifest.experiments)
    scale = trials.manifest.scale
    report = Report(trials, out / "figures")
    report.add(f"# {experiment.title}", "")
    report.add(f"Scale **{scale}**: {load_scale(scale)['about']}", "")
    report.add(f"{len(trials.results)} of {len(trials.manifest.trials)} trials finished.", "")
    report.add(
        "An evaluation episode ends at the coverage goal, at the time cap, or stalled: nothing "
        "new covered for the world's stall time, as when a policy circles over covered ground; "
        "the tables' last column counts each.",
        "",
    )
    for part in experiment.parts or (experiment,):
        section = SECTIONS.get(part.name)
        if section is not None:
            section(report, part)
    _wall_clock(report)
    _footer(report)
    written = [out / "report.md"]
    written[0].write_text(report.markdown())
    if html:
        written.append(_html(report, out / "report.html"))
    return written


def _verdict(report: Report, claim: dict[str, Any], outcome: str, reason: str) -> None:
    """The claim's verdict and the numbers behind it; where it does not hold, the spec's
    ``caveat`` (why it might not, in words: what bears on it is measured elsewhere)."""
    word = {"holds": "Holds", "fails": "Does not hold", "inconclusive": "Inconclusive"}[outcome]
    text = f"**Claim: {claim['text']}.** {word} at this scale: {reason}"
    if outcome != "holds" and "caveat" in claim:
        text += f" Why it might not (a reading, not a test): {claim['caveat']}"
    report.add(text, "")


def _table2(report: Report, part: Experiment) -> None:
    report.add("## Table 2: every agent on Map1–3", "")
    report.add(
        "Mean ± 95 % interval over seeds × evaluation episodes (n per cell: "
        "seeds × episodes; planners: episodes). The paper's figure follows in brackets where "
        "its text gives one.",
        "",
    )
    _metric_rows(report, part, part.worlds)
    for claim in part.claims:
        if claim["kind"] == "best":
            _claim_best(report, part, claim)
        elif claim["kind"] == "less":
            _claim_less(report, part, claim)


def _metric_rows(report: Report, part: Experiment, worlds: Iterable[str]) -> None:
    """One row per world, agent and action mode: each metric's pooled mean ± interval, the
    paper's figure in brackets where it gives one (not for sampled actions)."""
    labels = [m[0] for m in METRICS.values()]
    report.add(
        "| map | agent | actions | " + " | ".join(labels) + " | episodes ended |",
        "|" + "---|" * (4 + len(METRICS)),
    )
    for world in worlds:
        for agent in [*part.variants, *part.planners]:
            for key in ("mean", "sampled") if agent in part.variants else ("planner",):
                episodes = report.trials.pooled(agent, world, key)
                if not episodes:
                    continue
                cells = []
                for metric in METRICS:
                    digits = 2 if metric in ("path_efficiency", "collisions_per_min") else 1
                    cell = stat(episodes, metric).text(digits)
                    paper = part.paper.get(world, {}).get(agent, {}).get(metric)
                    cells.append(
                        cell + (f" [{paper}]" if paper is not None and key != "sampled" else "")
                    )
                cells.append(_ends(episodes))
                report.add(
                    f"| {WORLD_NAMES[world]} | {agent} | {MODES[key]} | " + " | ".join(cells) + " |"
                )
    report.add("")


def _ends(episodes: list[dict[str, Any]]) -> str:
    """How many episodes ended each way, the commonest first: "13 time cap, 2 stalled"."""
    counts = Counter(ENDS.get(e.get("end", ""), "not recorded") for e in episodes)
    return ", ".join(f"{n} {end}" for end, n in counts.most_common())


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
        _verdict(report, claim, "inconclusive", "no finished trials to compare")
    elif beaten_by:
        shown = "; ".join(beaten_by[:6]) + ("; …" if len(beaten_by) > 6 else "")
        count = "1 comparison goes" if len(beaten_by) == 1 else f"{len(beaten_by)} comparisons go"
        _verdict(report, claim, "fails", f"{count} against it: {shown}.")
    elif all(o == "holds" for o in outcomes):
        _verdict(report, claim, "holds", "every comparison has its interval clear of the other's.")
    else:
        unsettled = sum(o == "inconclusive" for o in outcomes)
        _verdict(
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
    outcome = _combine(outcomes)
    _verdict(
        report,
        claim,
        outcome,
        f"{claim['agent']} against {claim['against']}, "
        f"{METRICS[metric][0]}: " + "; ".join(found) + ".",
    )


def _combine(outcomes: list[str]) -> str:
    if not outcomes or "inconclusive" in outcomes and "fails" not in outcomes:
        return "inconclusive"
    return "fails" if "fails" in outcomes else "holds"


def _fig4(report: Report, part: Experiment) -> None:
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
    palette = plt.get_cmap("tab10")
    colours = {v: palette(i % palette.N) for i, v in enumerate(part.variants)}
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
    _metric_rows(report, part, [world])
    for claim in part.claims:
        if claim["kind"] == "sooner":
            _claim_sooner(report, claim, reached)
        elif claim["kind"] == "evaluated":
            _claim_evaluated(report, claim, world)


def _claim_sooner(
    report: Report, claim: dict[str, Any], reached: dict[str, list[float | None]]
) -> None:
    """``agent``'s seeds reach 90 % in fewer training episodes than ``against``'s."""
    mine, theirs = reached.get(claim["agent"], []), reached.get(claim["against"], [])
    if not mine or not theirs:
        missing = [a for a in (claim["agent"], claim["against"]) if not reached.get(a)]
        reason = f"no finished trial with a finished training episode of {', '.join(missing)}"
        _verdict(report, claim, "inconclusive", reason + " yet.")
        return
    a = [math.inf if f is None else f for f in mine]
    b = [math.inf if f is None else f for f in theirs]
    if all(math.isinf(x) for x in a + b):
        _verdict(
            report,
            claim,
            "inconclusive",
            "neither reaches 90 % in a training episode within this scale's budget and "
            "training horizon (its train_time_cap): the claim is not tested.",
        )
    elif max(a) < min(b):
        _verdict(
            report,
            claim,
            "holds",
            f"every {claim['agent']} seed gets there before every {claim['against']} seed.",
        )
    elif max(b) < min(a):
        _verdict(report, claim, "fails", f"every {claim['against']} seed gets there first.")
    else:
        _verdict(report, claim, "inconclusive", "the seeds of the two interleave.")


SETTLED = {
    "holds": "intervals apart",
    "fails": "intervals apart, the other way",
    "inconclusive": "intervals overlap",
}


def _claim_evaluated(report: Report, claim: dict[str, Any], world: str) -> None:
    """``agent`` beats ``against`` on an evaluated metric with the mean action and with
    sampled actions, both trained for the scale's env steps: a claim at equal steps."""
    metric = claim.get("metric", "coverage")
    label, better = METRICS[metric]
    absent = [a for a in (claim["agent"], claim["against"]) if not report.trials.of(a, world)]
    if absent:
        reason = f"no finished trial of {' or '.join(absent)} yet."
        _verdict(report, claim, "inconclusive", reason)
        return
    outcomes, found = [], []
    for key in ("mean", "sampled"):
        a = stat(report.trials.pooled(claim["agent"], world, key), metric)
        b = stat(report.trials.pooled(claim["against"], world, key), metric)
        outcome = compare(a, b, better)
        outcomes.append(outcome)
        settled = SETTLED[outcome] if min(a.n, b.n) >= 2 else "too few values to compare"
        found.append(f"{MODES[key]} {a.text()} against {b.text()} ({change(a, b)}, {settled})")
    _verdict(
        report,
        claim,
        _combine(outcomes),
        f"{label} of {claim['agent']} against {claim['against']}: " + "; ".join(found) + ".",
    )


def _first_at(values: np.ndarray, level: float) -> float | None:
    above = np.flatnonzero(values >= level)
    return float(above[0] + 1) if above.size else None


X_AXES = {"episodes": "training episode", "steps": "env steps", "minutes": "training minutes"}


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


def _fig5(report: Report, part: Experiment) -> None:
    import matplotlib.pyplot as plt

    trials = report.trials
    world = part.worlds[0]
    report.add(f"## Fig. 5: obstacles changing mid-episode on {WORLD_NAMES[world]}", "")
    times = sorted(
        {c.time / 60.0 for r in trials.results.values() if r["world"] == world for c in _changes(r)}
    )
    report.add(
        "Mean coverage over time with the changes (solid) and without (dashed), same map "
        "and seeds; changes at " + ", ".join(f"{t:.1f}" for t in times) + " min. Met: the "
        "episodes still running at the first change (one that reached its goal or stalled "
        "before it never met a change). Kept: final coverage with the changes over final "
        "coverage without, per cent, over the episodes that met a change.",
        "",
    )
    first = times[0] if times else math.inf
    fig, axis = plt.subplots(figsize=(8, 4.5))
    report.add(
        "| agent | actions | coverage without | coverage with | met | kept | paper |",
        "|---|---|---|---|---|---|---|",
    )
    kept: dict[str, Stat] = {}
    met_any: dict[str, bool] = {}  # whether any episode of the agent's met a change
    for agent in [*part.variants, *part.planners]:
        for key in ("mean", "sampled") if agent in part.variants else ("planner",):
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
            paper = (
                part.paper.get(world, {}).get(agent, {}).get("kept", "") if key != "sampled" else ""
            )
            report.add(
                f"| {agent} | {MODES[key]} | {stat(plain, 'coverage').text()} | "
                f"{stat(changed, 'coverage').text()} | {len(met)} of {len(changed)} | "
                f"{share.text() if met else 'n/a'} | {paper} |"
            )
            if key == "sampled":
                continue
            kept[agent], met_any[agent] = share, bool(met)
            (line,) = axis.plot(*_mean_curve(changed), label=agent)
            axis.plot(*_mean_curve(plain), color=line.get_color(), ls="--", lw=0.8)
    report.add("")
    if not kept:
        plt.close(fig)
        report.add("No finished trial with the changes yet: no curve to draw.", "")
    else:
        for t in times:
            axis.axvline(t, color="grey", lw=0.8)
        axis.set_xlabel("minutes")
        axis.set_ylabel("coverage %")
        axis.legend(fontsize=8)
        report.figure(fig, "fig5_changes", "coverage before and after the changes")
    for claim in part.claims:
        a, b = kept.get(claim["agent"]), kept.get(claim["against"])
        if a is None or b is None:
            absent = [x for x in (claim["agent"], claim["against"]) if x not in kept]
            reason = f"no finished trial of {' or '.join(absent)} with the changes yet."
            _verdict(report, claim, "inconclusive", reason)
            continue
        unmet = [x for x in (claim["agent"], claim["against"]) if not met_any[x]]
        if unmet:
            reason = (
                f"every episode of {' and of '.join(unmet)} ended before the first change "
                f"({first:.1f} min), so no change met it."
            )
            _verdict(report, claim, "inconclusive", reason)
            continue
        outcome = compare(a, b, "higher")
        _verdict(
            report,
            claim,
            outcome,
            f"{claim['agent']} keeps {a.text()} %, {claim['against']} {b.text()} % "
            f"(episodes that met a change: {a.n}, {b.n}).",
        )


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


def _table3(report: Report, part: Experiment) -> None:
    trials = report.trials
    world = part.worlds[0]
    base = "lirl"
    report.add(f"## Table 3: ablations on {WORLD_NAMES[world]}", "")
    report.add(
        "Each variant against full LIRL with the mean action: the change of its pooled mean, "
        "per cent (the paper's in brackets), and of its coverage with sampled actions; below, "
        "each metric with its interval.",
        "",
    )
    report.add(
        "| variant | Δ time to 95 % | Δ collisions / min | Δ path efficiency | Δ coverage "
        "| Δ coverage, sampled |",
        "|---|---|---|---|---|---|",
    )
    full = trials.pooled(base, world, "mean")
    full_sampled = trials.pooled(base, world, "sampled")
    longer: dict[str, str] = {}
    for variant in part.variants:
        if variant == base:
            continue
        mine = trials.pooled(variant, world, "mean")
        if not mine or not full:
            continue
        paper = part.paper.get(world, {}).get(variant, {})
        cells = []
        for metric, key in (
            ("t95_min", "t95_change"),
            ("collisions_per_min", "collisions_change"),
            ("path_efficiency", "path_efficiency_change"),
            ("coverage", None),
        ):
            cell = change(stat(mine, metric), stat(full, metric))
            if key and key in paper:
                cell += f" [{paper[key]:+.1f} %]"
            cells.append(cell)
        sampled = trials.pooled(variant, world, "sampled")
        cells.append(change(stat(sampled, "coverage"), stat(full_sampled, "coverage")))
        longer[variant] = compare(stat(mine, "t95_min"), stat(full, "t95_min"), "higher")
        report.add(f"| {variant} | " + " | ".join(cells) + " |")
    report.add("")
    _metric_rows(report, part, [world])
    for claim in part.claims:
        if claim["kind"] == "evaluated":
            _claim_evaluated(report, claim, world)
            continue
        reached = stat(full, "t95_min").n
        listed = claim.get("ablations", list(longer))
        verdicts = [longer[v] for v in listed if v in longer]
        missing = len(listed) - len(verdicts)
        if reached == 0:
            why = "full LIRL does not reach 95 % coverage at this scale, so no time to 95 % is "
            _verdict(report, claim, "inconclusive", why + "there to lengthen.")
            continue
        if missing:
            verdicts.append("inconclusive")
        _verdict(
            report,
            claim,
            _combine(verdicts),
            f"{verdicts.count('holds')} of {len(listed)} ablations take longer with intervals "
            f"apart; {missing} without finished trials.",
        )


def _wall_clock(report: Report) -> None:
    report.add("## Wall-clock and throughput", "")
    report.add("| trial | env steps | training seconds | env steps / s |", "|---|---|---|---|")
    for result in report.trials.results.values():
        training = result.get("training") or {}
        if training:
            report.add(
                f"| {result['id']} | {training['env_steps']} | "
                f"{training['train_seconds']:.0f} | {training['steps_per_s']:.1f} |"
            )
    report.add("")


def _footer(report: Report) -> None:
    manifest = report.trials.manifest
    runs = manifest.runs
    loads = ", ".join(f"{r['load']:.1f}" for r in runs)
    codes = Counter(r.get("code", "not recorded") for r in report.trials.results.values())
    report.add("---", "")
    report.add(
        "Written by `lirl experiment report` from "
        + ", ".join(f"`{command}`" for command in manifest.commands())
        + "; trials by code "
        + ", ".join(f"{code} ({n})" for code, n in codes.most_common())
        + f"; machine {manifest.machine}; "
        f"{len(runs)} run(s) of the command, 1-minute load at their start: {loads}."
    )


def _html(report: Report, path: Path) -> Path:
    import markdown

    text = report.markdown()
    for image in report.images:
        data = base64.b64encode(image.read_bytes()).decode()
        text = text.replace(
            f"({image.parent.name}/{image.name})", f"(data:image/png;base64,{data})"
        )
    body = markdown.markdown(text, extensions=["tables"])
    style = (
        "body{font-family:sans-serif;max-width:70em;margin:auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}"
        "img{max-width:100%}"
    )
    path.write_text(
        f"<!doctype html><meta charset=utf-8><title>lirl report</title><style>{style}</style>{body}"
    )
    return path


SECTIONS = {"table2": _table2, "fig4": _fig4, "fig5": _fig5, "table3": _table3}
