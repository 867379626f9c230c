"""The office collision arms side by side (issue 20 §3), from what
``benchmarks/office_collision_arms.sh`` wrote.

    python benchmarks/office_collision_table.py runs/office-collision

One Markdown row per arm and action mode, each figure the mean ± standard deviation over
the arm's seeds: canonical office coverage (5 episodes), coverage of the 10 unseen office
variants, collisions per minute on the office, and the critic at a standstill against the
mean action (``benchmarks/critic_standstill.py``: mean Q of each, and the share of states
where standing still is worth at least the mean action).
"""

from __future__ import annotations

import csv
import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

ARMS = ("penalty", "ends", "share", "free")  # in the order the issue names them


def _seed_row(folder: Path, mode: str) -> dict[str, float] | None:
    """One seed's figures in one action mode, or None where its evaluation is missing."""
    office, variants = folder / f"office_{mode}.json", folder / f"variants_{mode}.csv"
    critic = folder / f"critic_{mode}.json"
    if not (office.is_file() and variants.is_file()):
        return None
    summary = json.loads(office.read_text())["summary"]
    with variants.open() as handle:
        unseen = [float(row["coverage"]) for row in csv.DictReader(handle)]
    row = {
        "office": summary["coverage"]["mean"],
        "variants": float(np.mean(unseen)) if unseen else float("nan"),
        "collisions": summary["collisions_per_min"]["mean"],
    }
    if critic.is_file():
        q = json.loads(critic.read_text())
        row |= {
            "q_still": q["q_standstill"],
            "q_mean": q["q_mean_action"],
            "still_wins": 100.0 * q["standstill_at_least_mean"],
        }
    return row


def _cell(values: list[float], digits: int) -> str:
    if not values:
        return "–"
    return f"{np.mean(values):.{digits}f} ± {np.std(values):.{digits}f}"


def table(root: Path) -> str:
    rows: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for folder in sorted(root.glob("*-s*")):
        arm = folder.name.rsplit("-s", 1)[0]
        for mode in ("mean", "sampled"):
            row = _seed_row(folder, mode)
            if row is not None:
                rows[(arm, mode)].append(row)
    lines = [
        "| arm | actions | seeds | office % | unseen variants % | collisions / min "
        "| Q standstill | Q mean action | states where standing still wins % |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    order = [a for a in ARMS if any(k[0] == a for k in rows)]
    order += sorted({k[0] for k in rows} - set(order))
    for arm in order:
        for mode in ("mean", "sampled"):
            seeds = rows.get((arm, mode), [])
            if not seeds:
                continue
            cells = [
                _cell([s[key] for s in seeds if key in s], digits)
                for key, digits in (
                    ("office", 1),
                    ("variants", 1),
                    ("collisions", 2),
                    ("q_still", 2),
                    ("q_mean", 2),
                    ("still_wins", 0),
                )
            ]
            lines.append(f"| {arm} | {mode} | {len(seeds)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(table(Path(sys.argv[1])))
