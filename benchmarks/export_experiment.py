"""Copy what an experiment's report is written from into a folder small enough to commit.

`lirl experiment run` leaves checkpoints, replay buffers and TensorBoard logs in every
trial (hundreds of MB); the report needs only the manifest, each finished trial's
``run.toml``, ``result.json``, evaluation JSON and ``run/episodes.csv``. The evaluation
files are written compactly (no indentation, each episode's coverage curve, minutes
against the covered fraction, to 5 decimals), so the copy is a few MB, and
``lirl experiment report OUT`` then writes the same report from it.

    python benchmarks/export_experiment.py RUN_DIR OUT
    python benchmarks/export_experiment.py /work/runs/exp/small results/small
    lirl experiment report results/small --html
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from lirl.experiments.trial import RESULT


def export(source: Path, target: Path) -> int:
    """Copy every finished trial of ``source`` into ``target``; the number copied."""
    manifest = source / "experiment.json"
    if not manifest.is_file():
        raise SystemExit(f"{source}: no experiment.json, so no `lirl experiment run` wrote here")
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy2(manifest, target / "experiment.json")
    copied = 0
    for trial in sorted((source / "trials").glob(f"*/{RESULT}")):
        here, there = trial.parent, target / "trials" / trial.parent.name
        there.mkdir(parents=True, exist_ok=True)
        for name in ("run.toml", RESULT):
            if (here / name).is_file():
                shutil.copy2(here / name, there / name)
        if (here / "run" / "episodes.csv").is_file():  # trained trials only
            (there / "run").mkdir(exist_ok=True)
            shutil.copy2(here / "run" / "episodes.csv", there / "run" / "episodes.csv")
        for evaluation in here.glob("eval_*.json"):
            data = json.loads(evaluation.read_text())
            for episode in data["episodes"]:
                episode["curve"] = [[round(t, 5), round(c, 5)] for t, c in episode["curve"]]
            (there / evaluation.name).write_text(json.dumps(data, separators=(",", ":")))
        copied += 1
    return copied


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", type=Path, help="the --out of `lirl experiment run`")
    parser.add_argument("target", type=Path)
    args = parser.parse_args()
    print(f"copied {export(args.source, args.target)} finished trials to {args.target}")


if __name__ == "__main__":
    main()
