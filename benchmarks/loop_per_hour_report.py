"""Coverage per hour of the loop settings that benchmarks/loop_per_hour.sh trained (issue 20 §1).

Reads ROOT/ARM-sSEED/{slices.csv, eval_<seconds>_{mean,sampled}.json}.
A seed's figure after a slice is its mean coverage of the held-out maps; an arm's is the
mean ± 95 % interval (Student t) over its seeds. Writes ``table.md`` (each arm after each
slice: env steps reached, both action modes, the 1-minute loads at the slices' ends, and
which arm leads at the last slice every arm reached) and ``coverage_per_hour.png``
(coverage against training minutes and against env steps, a band per arm and mode).

    python benchmarks/loop_per_hour_report.py ROOT [--out results/loop]
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import matplotlib
import numpy as np

from lirl.evaluation.metrics import Summary, summarize

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODES = ("mean", "sampled")


def read_seed(folder: Path) -> dict[int, dict[str, float]]:
    """Per slice end (training seconds): env steps, load, and each scored mode's coverage."""
    found: dict[int, dict[str, float]] = {}
    for row in csv.DictReader((folder / "slices.csv").open()):
        seconds = int(row["train_seconds"])
        point = {"steps": float(row["env_steps"]), "load": float(row["load1"])}
        for mode in MODES:
            path = folder / f"eval_{seconds}_{mode}.json"
            if path.is_file():
                point[mode] = json.loads(path.read_text())["summary"]["coverage"]["mean"]
        found[seconds] = point
    return found


def read_arms(root: Path) -> dict[str, list[dict[int, dict[str, float]]]]:
    """Each arm's seeds (folders ARM-sSEED holding a slices.csv)."""
    arms: dict[str, list[dict[int, dict[str, float]]]] = defaultdict(list)
    for folder in sorted(p for p in root.iterdir() if (p / "slices.csv").is_file()):
        arms[folder.name.rsplit("-s", 1)[0]].append(read_seed(folder))
    return dict(arms)


def pooled(seeds: list[dict[int, dict[str, float]]], seconds: int, key: str) -> Summary:
    return summarize([s[seconds][key] for s in seeds if key in s.get(seconds, {})])


def cell(summary: Summary, digits: int = 1) -> str:
    if summary.n == 0:
        return "–"
    return f"{summary.mean:.{digits}f} ± {summary.ci95:.{digits}f} (n={summary.n})"


def leader(arms: dict[str, list[dict[int, dict[str, float]]]], mode: str) -> str:
    """Which arm covers most at the last slice every arm reached, and whether its interval
    is clear of every other arm's."""
    common = set.intersection(
        *(set.intersection(*(set(s) for s in seeds)) for seeds in arms.values())
    )
    if not common:
        return f"{mode}: no slice that every arm reached yet"
    seconds = max(common)
    scores = {arm: pooled(seeds, seconds, mode) for arm, seeds in arms.items()}
    scored = {arm: s for arm, s in scores.items() if s.n > 0}
    if not scored:
        return f"{mode}: not scored at {seconds / 60:.0f} min"
    best = max(scored, key=lambda arm: scored[arm].mean)
    if len(scored) == 1:
        return f"{mode}: {best} is the only setting scored at {seconds / 60:.0f} min"
    low = scored[best].mean - scored[best].ci95
    clear = all(s.n > 1 and s.mean + s.ci95 < low for arm, s in scored.items() if arm != best)
    verdict = "intervals clear of every other arm's" if clear else "intervals overlap: not settled"
    return f"{mode}: {best} leads at {seconds / 60:.0f} training minutes ({verdict})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("root", type=Path)
    parser.add_argument("--out", type=Path, default=Path("results/loop"))
    args = parser.parse_args()
    arms = read_arms(args.root)
    if not arms:
        raise SystemExit(f"{args.root}: no ARM-sSEED/slices.csv (run benchmarks/loop_per_hour.sh)")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = ["| arm | training min | env steps | mean action % | sampled % | loads |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    fig, (by_time, by_steps) = plt.subplots(1, 2, figsize=(11, 4))
    for arm, seeds in arms.items():
        for seconds in sorted(set().union(*(set(s) for s in seeds))):
            loads = " ".join(f"{s[seconds]['load']:.1f}" for s in seeds if seconds in s)
            steps = pooled(seeds, seconds, "steps")
            rows.append(f"| {arm} | {seconds / 60:.0f} | {steps.mean:.0f} | "
                        f"{cell(pooled(seeds, seconds, 'mean'))} | "
                        f"{cell(pooled(seeds, seconds, 'sampled'))} | {loads} |")  # fmt: skip
        for mode, style in (("mean", "-"), ("sampled", "--")):
            times = sorted(t for t in set().union(*(set(s) for s in seeds)))
            stats = [(t, pooled(seeds, t, mode), pooled(seeds, t, "steps")) for t in times]
            stats = [(t, s, n) for t, s, n in stats if s.n > 0]
            if not stats:
                continue
            minutes = np.array([t / 60 for t, _, _ in stats])
            steps_x = np.array([n.mean for _, _, n in stats])
            mean = np.array([s.mean for _, s, _ in stats])
            half = np.array([s.ci95 for _, s, _ in stats])
            for axis, x in ((by_time, minutes), (by_steps, steps_x)):
                (line,) = axis.plot(x, mean, style, marker="o", label=f"{arm} ({mode})")
                axis.fill_between(x, mean - half, mean + half, color=line.get_color(), alpha=0.15)
    for axis, label in ((by_time, "training minutes"), (by_steps, "env steps")):
        axis.set_xlabel(label)
        axis.set_ylabel("held-out coverage % (mean of the maps)")
        axis.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "coverage_per_hour.png", dpi=110)
    verdicts = [f"- {leader(arms, mode)}" for mode in MODES]
    table = "\n".join([*rows, "", *verdicts]) + "\n"
    (args.out / "table.md").write_text(table)
    print(table)


if __name__ == "__main__":
    main()
