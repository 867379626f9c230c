"""LIRL's training env steps/s beside SAC's, for several ``lim.train_every`` (issue 8, "Speed").

Each run is ``lirl bench train --scenario office --learning-starts 300`` (the same
:func:`lirl.speed.train_speed.run`, in this process), SAC and LIRL alternating so
every LIRL run sits between two SAC runs: on a shared, loaded machine only the
ratio to the neighbours means something. Prints one JSON line per run, then per
``train_every`` the ratios LIRL / neighbouring SAC.

    python benchmarks/lirl_train_every.py --every 1 2 4 --rounds 2 --seconds 45
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from typing import Any

from lirl.commands.run_options import add_run_arguments, new_config
from lirl.learners.lirl.config import LIMConfig
from lirl.speed.train_speed import run


def bench(agent: str, seconds: float, train_every: int | None) -> dict[str, Any]:
    parser = argparse.ArgumentParser()
    add_run_arguments(parser)
    args = parser.parse_args(
        ["--agent", agent, "--scenario", "office", "--set", "learning_starts=300"]
    )
    config = new_config(args)
    if train_every is not None:
        config = replace(config, lim=LIMConfig(train_every=train_every))
    result = run(config, seconds)
    result["train_every"] = train_every
    print(json.dumps(result), flush=True)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--every", type=int, nargs="+", default=[1, 2, 4])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=45.0)
    args = parser.parse_args()
    runs = [bench("sac", args.seconds, None)]
    for _ in range(args.rounds):
        for every in args.every:
            runs.append(bench("lirl", args.seconds, every))
            runs.append(bench("sac", args.seconds, None))
    for every in args.every:
        ratios = [
            runs[i]["env_steps_per_sec"] / runs[j]["env_steps_per_sec"]
            for i in range(1, len(runs), 2)
            if runs[i]["train_every"] == every
            for j in (i - 1, i + 1)
        ]
        shown = ", ".join(f"{100 * r:.1f}" for r in ratios)
        print(f"train_every {every}: LIRL / neighbouring SAC env steps/s = {shown} %")


if __name__ == "__main__":
    main()
