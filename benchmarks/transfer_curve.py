"""How well rooms checkpoints cover a world they never trained on, against their training steps.

    python benchmarks/transfer_curve.py OUT.png RESULT.json [RESULT.json ...]

Each RESULT is a ``lirl eval --json`` file of one checkpoint, e.g.

    lirl eval --agent RUN/checkpoints/step_0002272000 --scenario office --preset rl-cpp-large \\
        --episodes 3 --seed 0 --workers 1 --stochastic --json step_0002272000.json

and its file name ends in the checkpoint's step (``step_0002272000.json``). The figure
draws every episode's coverage and their mean at each step; the script prints the rows.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def step_of(path: Path) -> int:
    """The training step in a file name like ``step_0002272000.json``."""
    match = re.search(r"(\d+)\.json$", path.name)
    if match is None:
        raise ValueError(f"{path}: the file name must end in the checkpoint's step")
    return int(match.group(1))


def main(out: str, results: list[str]) -> None:
    rows = []
    for name in results:
        path = Path(name)
        episodes = json.loads(path.read_text())["episodes"]
        rows.append((step_of(path), [e["coverage"] for e in episodes]))
    rows.sort()
    means = [sum(c) / len(c) for _, c in rows]
    figure, axes = plt.subplots(figsize=(6, 4), layout="constrained")
    for (step, coverages), mean in zip(rows, means, strict=True):
        axes.scatter([step / 1e6] * len(coverages), coverages, color="tab:blue", alpha=0.4, s=14)
        shown = ", ".join(f"{c:.1f}" for c in coverages)
        print(f"{step:>9,d}  mean {mean:5.1f} %  episodes {shown}")
    axes.plot([s / 1e6 for s, _ in rows], means, color="tab:blue", marker="o", label="mean")
    axes.set_xlabel("rooms training steps (millions)")
    axes.set_ylabel("coverage at the episode's end (%)")
    axes.set_ylim(0, 100)
    axes.grid(alpha=0.3)
    axes.legend()
    figure.savefig(out, dpi=120)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
