"""The report as a document: its Markdown lines and figures, the metric table every section
shares, and the self-contained HTML page."""

from __future__ import annotations

import base64
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from lirl.evaluation.report import save_figure
from lirl.experiments.report.pooled import ENDS, METRICS, MODES, Trials, agent_modes, stat
from lirl.experiments.spec import WORLD_NAMES, Experiment


class Report:
    """Sections of Markdown and the figures they embed."""

    def __init__(self, trials: Trials, figures: Path) -> None:
        self.trials = trials
        self.figures = figures
        self.lines: list[str] = []
        self.images: list[Path] = []
        self.section = ""  # the part of the paper being written ("Table 2")
        self.verdicts: list[tuple[str, str, str]] = []  # (section, claim, verdict), in order

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def figure(self, fig: Any, name: str, caption: str) -> None:
        path = save_figure(fig, self.figures / f"{name}.png")
        self.images.append(path)
        self.add(f"![{caption}]({path.parent.name}/{path.name})", "")

    def markdown(self) -> str:
        return "\n".join(self.lines) + "\n"


def metric_rows(report: Report, part: Experiment, worlds: Iterable[str]) -> None:
    """One row per world, agent and action mode: each metric's pooled mean ± interval, the
    paper's figure in brackets where it gives one (not for sampled actions)."""
    labels = [m[0] for m in METRICS.values()]
    report.add(
        "| map | agent | actions | " + " | ".join(labels) + " | episodes ended |",
        "|" + "---|" * (4 + len(METRICS)),
    )
    for world in worlds:
        for agent, key in agent_modes(part):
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
            cells.append(ends_text(episodes))
            report.add(
                f"| {WORLD_NAMES[world]} | {agent} | {MODES[key]} | " + " | ".join(cells) + " |"
            )
    report.add("")


def ends_text(episodes: list[dict[str, Any]]) -> str:
    """How many episodes ended each way, the commonest first: "13 time cap, 2 stalled"."""
    counts = Counter(ENDS.get(e.get("end", ""), "not recorded") for e in episodes)
    return ", ".join(f"{n} {end}" for end, n in counts.most_common())


def write_html(report: Report, path: Path) -> Path:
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
