"""Writing evaluation results: JSON (everything), CSV (one row per episode), plots."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

CSV_SKIP = ("curve",)


def _clean(value: Any) -> Any:
    """JSON has no NaN: a value that was not reached is written as null."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def write_json(result: dict[str, Any], path: Path | str) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(json.dumps(_clean(result), indent=2))
    return p


def write_csv(result: dict[str, Any], path: Path | str) -> Path:
    """Episodes as rows, then mean/std/ci95 rows; the config goes to a JSON line on top."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    episodes = result["episodes"]
    keys = [k for k in episodes[0] if k not in CSV_SKIP]
    with p.open("w", newline="") as f:
        f.write("# config: " + json.dumps(_clean(result["config"])) + "\n")
        writer = csv.writer(f)
        writer.writerow(["row", *keys])
        for e in episodes:
            writer.writerow(["episode", *[e[k] for k in keys]])
        for stat in ("mean", "std", "ci95", "not_reached"):
            writer.writerow([stat, *[result["summary"].get(k, {}).get(stat, "") for k in keys]])
    return p


SCREEN_KEYS = (
    "coverage",
    "t95_min",
    "path_efficiency",
    "collisions_per_min",
    "t95_over_bound",
    "planner_ms_per_step",
)
FEW = 5
"""Below this many values a summary gives their range, not a Student-t interval."""


def spread(values: Any) -> dict[str, float | int]:
    """Mean, std and ``n`` of ``values`` (NaN ones, e.g. 95 % not reached, counted apart),
    with the 95 % Student-t half-width from :data:`FEW` values on and their min and max
    below: for two values the t-interval is ±12.7·std/√2, ±300 % of a coverage figure,
    which says nothing a reader can use."""
    from lirl.evaluation.metrics import summarize

    s = summarize(values)
    out: dict[str, float | int] = {"mean": s.mean, "std": s.std, "n": s.n}
    if s.n >= FEW:
        out["ci95"] = s.ci95
    elif s.n:
        import numpy as np

        v = np.asarray(values, dtype=np.float64)
        out["min"], out["max"] = float(np.nanmin(v)), float(np.nanmax(v))
    out["not_reached"] = s.missing
    return out


def screen_summary(result: dict[str, Any]) -> dict[str, Any]:
    """What ``lirl eval`` prints: the paper's metrics as :func:`spread` over the episodes,
    or with ``--maps`` over the maps (each map's mean over its episodes: the maps are the
    independent samples), the interval stating its ``n``; and the end reasons."""
    if "maps" in result:
        rows = [m["summary"] for m in result["maps"]]
        over = f"{len(rows)} map{'' if len(rows) == 1 else 's'} (each map's mean over its episodes)"
        values = {
            k: [float("nan") if r[k]["mean"] is None else r[k]["mean"] for r in rows]
            for k in SCREEN_KEYS
        }
    else:
        episodes = result["episodes"]
        over = f"{len(episodes)} episode{'' if len(episodes) == 1 else 's'}"
        values = {k: [float(e[k]) for e in episodes] for k in SCREEN_KEYS}
    summary: dict[str, Any] = {"over": over}
    summary.update({k: spread(v) for k, v in values.items()})
    summary["end_reasons"] = result["end_reasons"]
    return summary


MAP_TABLE = (
    ("coverage", "coverage %"),
    ("t95_min", "t95 (min)"),
    ("path_efficiency", "path eff."),
    ("collisions_per_min", "collisions/min"),
)


def map_table(result: dict[str, Any]) -> str:
    """One row per map of a ``--maps`` result: its episodes' means, how many reached 95 %
    and why they ended."""
    entries = result["maps"]
    names = [Path(m["map"]).stem for m in entries]
    width = max(len("map"), *(len(n) for n in names)) + 2
    head = f"{'map':<{width}}{'episodes':>9}" + "".join(f"{label:>16}" for _, label in MAP_TABLE)
    lines = [head + f"{'reached 95 %':>14}  ends"]
    for name, entry in zip(names, entries, strict=True):
        summary = entry["summary"]
        episodes = sum(entry["end_reasons"].values())
        cells = "".join(f"{_cell(summary[key]['mean']):>16}" for key, _ in MAP_TABLE)
        reached = f"{episodes - int(summary['t95_min']['not_reached'])}/{episodes}"
        ends = ", ".join(f"{why} {n}" for why, n in entry["end_reasons"].items() if n)
        lines.append(f"{name:<{width}}{episodes:>9}{cells}{reached:>14}  {ends}")
    return "\n".join(lines)


def _cell(value: float | None) -> str:
    if value is None or math.isnan(value):
        return "not reached"
    return f"{value:.2f}"


def plot_coverage_curves(result: dict[str, Any], path: Path | str) -> Path:
    """Coverage (%) against simulated minutes, one line per episode."""
    episodes = {_label(e): e for e in result["episodes"]}
    return plot_episode_curves(episodes, str(result["config"]["agent"]), path)


def _label(episode: dict[str, Any]) -> str:
    where = f"{Path(episode['map']).stem} " if "map" in episode else ""  # a corpus run
    return f"{where}seed {episode['seed']}"


def plot_episode_curves(episodes: dict[str, dict[str, Any]], title: str, path: Path | str) -> Path:
    """Coverage (%) against simulated minutes of labelled episodes, on one axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for label, e in episodes.items():
        t = [c[0] for c in e["curve"]]
        c = [100 * c[1] for c in e["curve"]]
        ax.plot(t, c, label=label)
    ax.axhline(95, color="grey", ls="--", lw=0.8)
    ax.set_xlabel("simulated time (min)")
    ax.set_ylabel("coverage (%)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    return save_figure(fig, path)


def save_figure(fig: Any, path: Path | str) -> Path:
    """Lay out, write as PNG (creating the folder) and close a Matplotlib figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=120)
    plt.close(fig)
    return p
