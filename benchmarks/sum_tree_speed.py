"""Time of MAER's sampling from a full 10^5-transition replay (issue 8 target: < 1 ms per 256).

Printed, each the median over ``--repeats`` timed calls after a warm-up:

* the sum-tree descent alone: 256 masses → 256 leaves (:func:`lirl.learners.lirl.sum_tree.find`);
* :meth:`PrioritizedReplay.indices`: the mixed P(i) draw of 256 (env, slot) pairs
  (binomial split, the descents, the uniform rejection part);
* recording one env step's priorities (:meth:`PrioritizedReplay.record`, 2 envs).

    python benchmarks/sum_tree_speed.py --repeats 2000
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np
from timing import median_seconds

from lirl.learners.lirl.config import LirlConfig
from lirl.learners.lirl.maer_priorities import PrioritizedReplay
from lirl.learners.lirl.sum_tree import find
from lirl.learners.replay import ReplayBuffer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--capacity", type=int, default=100_000)
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=2000)
    args = parser.parse_args()

    space = gym.spaces.Box(-1, 1, (1,), np.float32)  # sampling never touches observations
    buffer = ReplayBuffer(space, 1, args.capacity, args.envs)
    replay = PrioritizedReplay(args.envs, buffer.slots, LirlConfig())
    rng = np.random.default_rng(0)
    n = args.envs
    for _ in range(buffer.slots + 10):  # fill and wrap, with episode ends
        done = rng.random(n) < 0.002
        obs = np.zeros((n, 1), np.float32)
        written = buffer.add(obs, np.zeros((n, 1), np.float32), np.zeros(n), obs, done, done)
        replay.record(written, rng.exponential(0.2, n))
    out = np.empty(args.batch, dtype=np.int64)

    def descent() -> None:
        find(replay.tree, rng.random(args.batch) * replay.tree[1], out)

    def mixed() -> None:
        replay.indices(buffer, args.batch, rng)

    written = np.zeros(n, dtype=np.int64)
    efficiency = np.full(n, 0.1)

    def record() -> None:
        replay.record(written, efficiency)

    print(f"replay: {len(buffer):,} transitions in {n} envs; batch {args.batch}")
    timed = {
        f"sum-tree descent of {args.batch}:": descent,
        f"mixed P(i) draw of {args.batch}:": mixed,
        f"record one step ({n} envs):": record,
    }
    for label, fn in timed.items():
        print(f"{label:<32} {1e6 * median_seconds(fn, args.repeats, warmup=20):8.1f} µs")


if __name__ == "__main__":
    main()
