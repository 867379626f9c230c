"""How an experiment's evaluation episodes moved: per agent and action mode, the medians of
the turning rate, the overlap, the path length and the episode's length, and how the
episodes ended. A policy circling over covered ground turns fast at a high overlap until
it stalls; one that stands still hardly turns or moves.

    python benchmarks/episode_motion_table.py results/small [--world warehouse]
"""

from __future__ import annotations

import argparse
import statistics
from collections import Counter
from pathlib import Path

from lirl.experiments.report.pooled import ENDS, Trials


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a folder `lirl experiment run` wrote")
    parser.add_argument("--world", default="warehouse", help="office, warehouse or outdoor")
    args = parser.parse_args()
    trials = Trials(args.folder)
    variants = dict.fromkeys(r["variant"] for r in trials.results.values() if r["trained"])
    print("| agent | actions | n | turning, rad/min | overlap % | path, m | minutes | ended |")
    print("|---|---|---|---|---|---|---|---|")
    for variant in variants:
        for mode in ("mean", "sampled"):
            episodes = trials.pooled(variant, args.world, mode)
            if not episodes:
                continue
            turning = statistics.median(
                e["total_turning_rad"] / e["sim_time_min"] for e in episodes
            )
            overlap = statistics.median(e["overlap_pct"] for e in episodes)
            path = statistics.median(e["path_length_m"] for e in episodes)
            minutes = statistics.median(e["sim_time_min"] for e in episodes)
            ends = ", ".join(
                f"{n} {end}" for end, n in Counter(ENDS[e["end"]] for e in episodes).items()
            )
            print(f"| {variant} | {mode} | {len(episodes)} | {turning:.1f} | {overlap:.1f} | "
                  f"{path:.0f} | {minutes:.1f} | {ends} |")  # fmt: skip


if __name__ == "__main__":
    main()
