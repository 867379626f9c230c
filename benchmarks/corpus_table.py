"""The map-corpus table of docs/benchmarks.md from ``lirl eval --maps ... --json`` results.

    lirl eval --agent ba-star --maps ../shared/maps/rl-cpp --meters-per-pixel 0.0375 \
        --episodes 1 --json runs/corpus/ba-star.json
    python benchmarks/corpus_table.py runs/corpus/*.json [--per-map]

prints one Markdown row per result file (a planner over all maps): mean coverage, the
maps where every episode reached 95 %, mean t95 ÷ bound over the episodes that reached
it, collisions per minute (mean over episodes and the worst map), and how the episodes
ended.  ``--per-map`` adds one row per map and file, with the map's time cap as a multiple
of its ideal t95 bound (a cap under the t95 ÷ bound a planner achieves cuts it off before
95 %).  ``--csv DIR --tag T`` also writes each file's episodes to ``DIR/T_<file>.csv``
(``docs/notes/results/corpus/``).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path
from typing import Any

from lirl.world.config import EnvConfig

CSV_COLUMNS = (
    "map",
    "seed",
    "end",
    "coverage",
    "t95_min",
    "t95_over_bound",
    "collisions_per_min",
    "steps",
)


def mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else math.nan


def ends(counts: dict[str, int]) -> str:
    return ", ".join(f"{reason} {n}" for reason, n in counts.items() if n) or "—"


def agent_label(config: dict[str, Any]) -> str:
    """The agent with how it acted: sampled actions and the escape rules, where set."""
    parts = [config["agent"]]
    if config.get("stochastic"):
        parts.append("sampled")
    if config.get("escape_when_stuck") is not None:
        parts.append(f"--escape-when-stuck {config['escape_when_stuck']}")
    if config.get("sample_when_stalled") is not None:
        parts.append(f"--sample-when-stalled {config['sample_when_stalled']}")
    return ", ".join(parts)


def planner_row(result: dict[str, Any]) -> str:
    episodes, maps = result["episodes"], result["maps"]
    reached = [m for m in maps if m["summary"]["t95_min"]["not_reached"] == 0]
    ratios = [e["t95_over_bound"] for e in episodes if e["t95_over_bound"] is not None]
    collisions = [e["collisions_per_min"] for e in episodes]
    worst = max(m["summary"]["collisions_per_min"]["mean"] for m in maps)
    mode = maps[0]["env"]["coverage"]["mode"]
    cells = [
        agent_label(result["config"]),
        mode,
        f"{mean([e['coverage'] for e in episodes]):.1f}",
        f"{len(reached)}/{len(maps)}",
        f"{mean(ratios):.2f} ({len(ratios)}/{len(episodes)} episodes)" if ratios else "—",
        f"{mean(collisions):.2f}",
        f"{worst:.2f}",
        ends(result["end_reasons"]),
    ]
    return "| " + " | ".join(cells) + " |"


def cap_over_bound(env: dict[str, Any], reachable_area: float) -> float:
    """The episode's time cap ÷ its ideal t95 bound 0.95·A ÷ (swath·v_max)."""
    config = EnvConfig.from_dict(env)
    cap = config.episode.max_time or config.scaled_time_cap(reachable_area)
    return cap / (0.95 * config.ideal_time(reachable_area))


def map_rows(result: dict[str, Any]) -> list[str]:
    rows = []
    areas = {e["map"]: e["reachable_area_m2"] for e in result["episodes"]}
    for m in result["maps"]:
        s = m["summary"]
        ratio = s["t95_over_bound"]["mean"]
        cells = [
            agent_label(result["config"]),
            Path(m["map"]).name,
            f"{s['coverage']['mean']:.1f}",
            "—" if ratio is None else f"{ratio:.2f}",
            f"{cap_over_bound(m['env'], areas[m['map']]):.2f}",
            f"{s['collisions_per_min']['mean']:.2f}",
            ends(m["end_reasons"]),
        ]
        rows.append("| " + " | ".join(cells) + " |")
    return rows


def write_csv(result: dict[str, Any], path: Path) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for e in result["episodes"]:
            writer.writerow([Path(e["map"]).name, *(e[k] for k in CSV_COLUMNS[1:])])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="+", type=Path, help="lirl eval --maps JSON files")
    parser.add_argument("--per-map", action="store_true", help="also one row per map")
    parser.add_argument("--csv", type=Path, help="folder for one episodes CSV per file")
    parser.add_argument("--tag", default="corpus", help="CSV name prefix (with --csv)")
    args = parser.parse_args()
    results = [json.loads(p.read_text()) for p in args.results]
    if args.csv is not None:
        for path, result in zip(args.results, results, strict=True):
            write_csv(result, args.csv / f"{args.tag}_{path.stem}.csv")
    print(
        "| planner | coverage mode | mean coverage % | maps reaching 95 % | mean t95 / bound "
        "| collisions/min (mean) | collisions/min (worst map) | episode ends |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for result in results:
        print(planner_row(result))
    if args.per_map:
        print()
        print("| planner | map | coverage % | t95 / bound | cap / bound | collisions/min | end |")
        print("|---|---|---|---|---|---|---|")
        for result in results:
            print("\n".join(map_rows(result)))


if __name__ == "__main__":
    main()
