"""The experiment report: the paper's tables and figures from the trials, beside the paper's.

``lirl experiment report DIR`` reads what ``lirl experiment run`` left in ``DIR`` and writes
``report.md`` (figures as PNG beside it) and, with ``--html``, one self-contained
``report.html``. Every number is computed here from the trials' evaluation files; each
claim of the paper gets a verdict the numbers decide (holds, does not hold, inconclusive
at this scale) with the reason. Nothing is written by hand. One module per part of the
paper (``table2``, ``fig4``, ``fig5``, ``table3``) and one for how the evaluation episodes
moved (``motion``), on the pooled statistics (``pooled``), the verdicts (``claims``) and the
document (``document``).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from lirl.experiments.report import fig4, fig5, motion, table2, table3
from lirl.experiments.report.document import Report, write_html
from lirl.experiments.report.pooled import Trials
from lirl.experiments.spec import load_experiments, load_scale

SECTIONS = {
    "table2": table2.write_section,
    "fig4": fig4.write_section,
    "fig5": fig5.write_section,
    "table3": table3.write_section,
}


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
    summary_at = len(report.lines)
    for part in experiment.parts or (experiment,):
        section = SECTIONS.get(part.name)
        if section is not None:
            report.section = part.title.split(":")[0]
            section(report, part)
    report.lines[summary_at:summary_at] = _verdicts_at_a_glance(report)
    motion.write_section(report, experiment)
    _wall_clock(report)
    _footer(report)
    written = [out / "report.md"]
    written[0].write_text(report.markdown())
    if html:
        written.append(write_html(report, out / "report.html"))
    return written


def _verdicts_at_a_glance(report: Report) -> list[str]:
    """Every claim's verdict in one table, before the sections that give the numbers."""
    if not report.verdicts:
        return []
    lines = ["## Verdicts at a glance", "", "| part | claim | at this scale |", "|---|---|---|"]
    lines += [f"| {part} | {claim} | {word} |" for part, claim, word in report.verdicts]
    return [*lines, ""]


def _wall_clock(report: Report) -> None:
    """Each trial's training and evaluation seconds ("–": finished before evaluations were
    timed) and env steps per second of training, for readings at equal time."""
    report.add("## Wall-clock and throughput", "")
    report.add(
        "| trial | env steps | training seconds | env steps / s | evaluation seconds |",
        "|---|---|---|---|---|",
    )
    for result in report.trials.results.values():
        training = result.get("training") or {}
        evaluated = result.get("evaluation_seconds")
        shown = "–" if evaluated is None else f"{evaluated:.0f}"
        if training:
            report.add(
                f"| {result['id']} | {training['env_steps']} | {training['train_seconds']:.0f} "
                f"| {training['steps_per_s']:.1f} | {shown} |"
            )
        elif evaluated is not None:  # a planner's row: evaluated only
            report.add(f"| {result['id']} | – | – | – | {shown} |")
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
