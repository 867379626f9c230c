"""Training env steps/s of SAC and LIRL (MAER + MSPL, no LIM) on office, alternating in one process.

Default run settings (2 sync envs, one update per 2 env steps, batch 128, one
torch thread); 1,000 env steps each, the first 200 random, so 400 updates.
A stop-gap until ``lirl bench train`` (issue 10) takes ``--agent lirl``.

    python benchmarks/lirl_train_speed.py /tmp/lirl-speed --rounds 2
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from lirl.agents.config import LirlConfig, RunConfig
from lirl.agents.training import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out", type=Path, help="scratch directory for the runs")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--steps", type=int, default=1000)
    args = parser.parse_args()
    agents = (("sac", LirlConfig()), ("lirl", LirlConfig(lim=False)))
    for _ in range(args.rounds):
        for agent, lirl in agents:
            config = RunConfig(
                agent=agent,
                total_steps=args.steps,
                learning_starts=200,
                eval_every=10**9,
                eval_episodes=0,
                checkpoint_every=10**9,
                progress=False,
                lirl=lirl,
            )
            out = args.out / agent
            shutil.rmtree(out, ignore_errors=True)
            start = time.perf_counter()
            train(config, out)
            rate = args.steps / (time.perf_counter() - start)
            print(f"{agent:5s} {rate:8.2f} env steps/s", flush=True)


if __name__ == "__main__":
    main()
