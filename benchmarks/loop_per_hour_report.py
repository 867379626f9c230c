"""Coverage per hour of the loop settings that benchmarks/loop_per_hour.sh trained (issue 20 §1).

Reads OUT_ROOT/ARM-sSEED/{slices.csv, eval_<seconds>_{mean,sampled}.json, run/episodes.csv}
and writes a Markdown table (held-out coverage after each slice, the env steps reached and
the 1-minute load at the slice's end) and one figure: coverage against training wall-clock
and against env steps, both action modes.

    python benchmarks/loop_per_hour_report.py OUT_ROOT [--out docs/notes/results/loop_per_hour]
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def step_at(episodes: list[dict[str, str]], seconds: float) -> int:
    """Env steps the run had made after ``seconds`` of training (its episodes' clock)."""
    steps = [int(r["step"]) for r in episodes if float(r["seconds"]) <= seconds]
    return max(steps, default=0)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("root", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/notes/results/loop_per_hour"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = ["| arm | training min | env steps | mean action % | sampled % | load |",
            "|---|---|---|---|---|---|"]  # fmt: skip
    fig, (by_time, by_steps) = plt.subplots(1, 2, figsize=(11, 4))
    for arm in sorted(p for p in args.root.iterdir() if (p / "slices.csv").is_file()):
        slices = list(csv.DictReader((arm / "slices.csv").open()))
        episodes = list(csv.DictReader((arm / "run" / "episodes.csv").open()))
        points: dict[str, list[tuple[float, int, float]]] = {"mean": [], "sampled": []}
        for row in slices:
            seconds = float(row["train_seconds"])
            steps = step_at(episodes, seconds)
            cells = []
            for mode in points:
                path = arm / f"eval_{int(seconds)}_{mode}.json"
                if not path.is_file():
                    cells.append("–")
                    continue
                coverage = json.loads(path.read_text())["summary"]["coverage"]["mean"]
                points[mode].append((seconds / 60, steps, coverage))
                cells.append(f"{coverage:.1f}")
            rows.append(f"| {arm.name} | {seconds / 60:.0f} | {steps} | {cells[0]} | {cells[1]} | "
                        f"{row['load1']} |")  # fmt: skip
        for mode, style in (("mean", "-"), ("sampled", "--")):
            if points[mode]:
                minutes, steps, coverage = zip(*points[mode], strict=True)
                label = f"{arm.name} ({mode})"
                by_time.plot(minutes, coverage, style, marker="o", label=label)
                by_steps.plot(steps, coverage, style, marker="o", label=label)
    for axis, label in ((by_time, "training minutes"), (by_steps, "env steps")):
        axis.set_xlabel(label)
        axis.set_ylabel("held-out coverage % (4 maps)")
        axis.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "coverage_per_hour.png", dpi=110)
    table = "\n".join(rows) + "\n"
    (args.out / "table.md").write_text(table)
    print(table)


if __name__ == "__main__":
    main()
