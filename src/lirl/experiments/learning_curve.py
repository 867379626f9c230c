"""Learning curves (paper §4.3.2, Fig. 4): episode coverage against env steps or wall-clock.

Reads the ``episodes.csv`` every training run writes and, as horizontal
references, the summaries of ``lirl eval`` runs of classical planners on the
same map, so a curve is always read against what a planner achieves.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from lirl.evaluation.report import save_figure


@dataclass(frozen=True)
class Curve:
    """One run's finished training episodes; ``label`` groups the seeds of one setting."""

    label: str
    steps: NDArray[np.float64]
    coverage_pct: NDArray[np.float64]
    hours: NDArray[np.float64]  # training wall-clock at the episode's end; NaN if not logged


def read_run(run_dir: Path | str, label: str | None = None) -> Curve:
    """The (step, coverage, wall-clock) of every finished episode of a run directory."""
    path = Path(run_dir) / "episodes.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: is {run_dir} a training run directory?")
    steps, coverage, hours = [], [], []
    with path.open() as file:
        for row in csv.DictReader(file):
            if row.get("coverage"):
                steps.append(float(row["step"]))
                coverage.append(100.0 * float(row["coverage"]))
                seconds = row.get("seconds")
                hours.append(float(seconds) / 3600 if seconds else np.nan)
    return Curve(
        label or Path(run_dir).name, np.asarray(steps), np.asarray(coverage), np.asarray(hours)
    )


def require_episodes(curve: Curve, where: Path | str | None = None) -> Curve:
    """``curve``, or a ValueError where it has no finished episode with a coverage to plot."""
    if not len(curve.steps):
        raise ValueError(
            f"{where or curve.label}: no finished episode with a coverage yet, so there is "
            "nothing to plot (episodes.csv gets a row when a training episode ends; an env "
            "that reports no coverage writes none)"
        )
    return curve


def parse_run_argument(text: str) -> tuple[str | None, Path]:
    """``LABEL=DIR`` or ``DIR``: runs sharing a label are seeds of one setting."""
    label, sep, directory = text.partition("=")
    return (label, Path(directory)) if sep and label else (None, Path(text))


def read_baseline(eval_json: Path | str) -> tuple[str, float]:
    """(agent, mean coverage %) of a ``lirl eval --json`` result."""
    result = json.loads(Path(eval_json).read_text())
    return str(result["config"]["agent"]), float(result["summary"]["coverage"]["mean"])


def smoothed(values: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    """Trailing mean over up to ``window`` episodes (shorter at the start)."""
    cumulative = np.concatenate([[0.0], np.cumsum(values)])
    index = np.arange(1, len(values) + 1)
    start = np.maximum(index - window, 0)
    return (cumulative[index] - cumulative[start]) / (index - start)


AXES = {"steps": "environment steps", "hours": "training wall-clock (hours)"}


def x_values(curve: Curve, axis: str) -> NDArray[np.float64]:
    """The curve's x coordinates on ``axis``; a run without wall-clock is refused, not zeroed."""
    if axis not in AXES:
        raise ValueError(f"x axis must be one of {sorted(AXES)}, got {axis!r}")
    values = curve.steps if axis == "steps" else curve.hours
    if axis == "hours" and len(values) and np.isnan(values).any():
        raise ValueError(
            f"run {curve.label!r} has episodes without wall-clock (an episodes.csv "
            "older than the seconds column); plot it against steps"
        )
    return values


def group_mean(
    curves: list[Curve], axis: str, window: int, points: int = 100
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """x grid, mean, min and max over runs of each run's trailing mean, up to the shortest run.

    Each run's trailing mean is held constant between its episodes (the value
    a reader of its log would have seen), so seeds whose episodes end at
    different steps are averaged at the same x.
    """
    usable = [c for c in curves if len(c.steps)]
    if not usable:
        raise ValueError(f"no finished episode in the runs of {curves[0].label!r}")
    xs = [x_values(c, axis) for c in usable]
    begin = max(float(x[0]) for x in xs)
    grid = np.linspace(begin, max(min(float(x[-1]) for x in xs), begin), points)
    held = np.stack(
        [
            smoothed(c.coverage_pct, window)[np.searchsorted(x, grid, side="right") - 1]
            for c, x in zip(usable, xs, strict=True)
        ]
    )
    return grid, held.mean(axis=0), held.min(axis=0), held.max(axis=0)


def final_coverage(curve: Curve, window: int) -> float:
    """Mean coverage of the run's last ``window`` episodes (NaN without any)."""
    recent = curve.coverage_pct[-window:]
    return float(recent.mean()) if len(recent) else float("nan")


def plot(
    curves: list[Curve],
    baselines: list[tuple[str, float]],
    out: Path | str,
    window: int = 5,
    title: str = "",
    axis: str = "steps",
) -> Path:
    """Per label: one run as dots and its trailing mean; several runs (seeds) as their
    mean trailing mean with the min–max band. Planners as dashed lines."""
    for curve in curves:
        require_episodes(curve)  # before any figure: an empty one is not a result
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, group in grouped(curves).items():
        if len(group) == 1:
            curve = group[0]
            x = x_values(curve, axis)
            (line,) = ax.plot(x, smoothed(curve.coverage_pct, window), label=label)
            ax.scatter(x, curve.coverage_pct, s=8, alpha=0.4, color=line.get_color())
            continue
        grid, mean, low, high = group_mean(group, axis, window)
        (line,) = ax.plot(grid, mean, label=f"{label} (mean of {len(group)} runs)")
        ax.fill_between(grid, low, high, alpha=0.2, color=line.get_color(), lw=0)
    for name, coverage in baselines:
        ax.axhline(coverage, ls="--", lw=1, color="grey")
        label = f"{name} {coverage:.1f} %"
        ax.text(0.01, coverage, label, transform=ax.get_yaxis_transform(), fontsize=8, va="bottom")
    ax.set_xlabel(AXES[axis])
    ax.set_ylabel(f"coverage at episode end (%, mean of last {window})")
    ax.set_ylim(0, 100)
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, out)


def grouped(curves: list[Curve]) -> dict[str, list[Curve]]:
    """Curves by label, in the order the labels first appear."""
    groups: dict[str, list[Curve]] = {}
    for curve in curves:
        groups.setdefault(curve.label, []).append(curve)
    return groups
