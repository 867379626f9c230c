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
