"""The map-corpus table of docs/benchmarks.md from ``lirl eval --maps ... --json`` results.

    lirl eval --agent ba-star --maps ../shared/maps/rl-cpp --meters-per-pixel 0.0375 \
        --episodes 1 --json runs/corpus/ba-star.json
    python benchmarks/corpus_table.py runs/corpus/*.json [--per-map]

prints one Markdown row per result file (a planner over all maps): mean coverage, the
maps where every episode reached 95 %, mean t95 ÷ bound over the episodes that reached
it, collisions per minute (mean over episodes and the worst map), and how the episodes
ended.  ``--per-map`` adds one row per map and file.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any


def mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def ends(counts: dict[str, int]) -> str:
    return ", ".join(f"{reason} {n}" for reason, n in counts.items() if n) or "—"


def planner_row(result: dict[str, Any]) -> str:
    episodes, maps = result["episodes"], result["maps"]
    reached = [m for m in maps if m["summary"]["t95_min"]["not_reached"] == 0]
    ratios = [e["t95_over_bound"] for e in episodes if e["t95_over_bound"] is not None]
    collisions = [e["collisions_per_min"] for e in episodes]
    worst = max(m["summary"]["collisions_per_min"]["mean"] for m in maps)
    mode = maps[0]["env"]["coverage"]["mode"]
    cells = [
        result["config"]["agent"],
        mode,
        f"{mean([e['coverage'] for e in episodes]):.1f}",
        f"{len(reached)}/{len(maps)}",
        f"{mean(ratios):.2f} ({len(ratios)}/{len(episodes)} episodes)" if ratios else "—",
        f"{mean(collisions):.2f}",
        f"{worst:.2f}",
        ends(result["end_reasons"]),
    ]
    return "| " + " | ".join(cells) + " |"


def map_rows(result: dict[str, Any]) -> list[str]:
    rows = []
    for m in result["maps"]:
        s = m["summary"]
        ratio = s["t95_over_bound"]["mean"]
        cells = [
            result["config"]["agent"],
            Path(m["map"]).name,
            f"{s['coverage']['mean']:.1f}",
            "—" if ratio is None else f"{ratio:.2f}",
            f"{s['collisions_per_min']['mean']:.2f}",
            ends(m["end_reasons"]),
        ]
        rows.append("| " + " | ".join(cells) + " |")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", type=Path, help="lirl eval --maps JSON files")
    parser.add_argument("--per-map", action="store_true", help="also one row per map")
    args = parser.parse_args()
    results = [json.loads(p.read_text()) for p in args.results]
    print(
        "| planner | coverage mode | mean coverage % | maps reaching 95 % | mean t95 / bound "
        "| collisions/min (mean) | collisions/min (worst map) | episode ends |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for result in results:
        print(planner_row(result))
    if args.per_map:
        print()
        print("| planner | map | coverage % | t95 / bound | collisions/min | end |")
        print("|---|---|---|---|---|---|")
        for result in results:
            print("\n".join(map_rows(result)))


if __name__ == "__main__":
    main()
