"""LIRL's update cost against the width of the memory read in s_t (issue 8, "Speed").

Builds one full LIRL agent (MAER + LIM + MSPL) per ``lirl.memory_read_dim`` given
(0: the raw entry, as before the projection), lets each observe the same random
office steps, then times their updates interleaved, one after the other on the
same batches (the world-model step left out: it does not read s_t), so a load
change on a shared machine hits every width alike. Prints median CPU ms per update.

    python benchmarks/lirl_read_width.py --steps 10000 --repeats 80 0 32 16
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np
import torch
from lirl_update_profile import observed_random_steps

import lirl  # noqa: F401
from lirl.learners.config import SACConfig
from lirl.learners.lirl.agent import LIRL
from lirl.learners.lirl.config import LIMConfig, LirlConfig
from lirl.learners.lirl.lim_world_model import WorldModel


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("widths", type=int, nargs="+", help="memory_read_dim values (0: raw)")
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=80)
    parser.add_argument("--batch", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    env = gym.make("lirl/Office-v0")
    space = env.observation_space
    agents = [
        LIRL(
            space,
            2,
            LirlConfig(memory_read_dim=w or None),
            SACConfig(batch_size=args.batch),
            capacity=args.steps,
            world_model=WorldModel(space, 2, LIMConfig()),
        )  # fmt: skip
        for w in args.widths
    ]
    buffer = observed_random_steps(env, agents, args.steps, args.steps)
    sampler = agents[0].make_sampler(np.random.default_rng(1))
    device = torch.device("cpu")
    batches = [
        replace(sampler.sample(buffer, args.batch, device), sequences=None) for _ in range(8)
    ]
    spent: list[list[float]] = [[] for _ in agents]
    for i in range(args.repeats):
        for times, agent in zip(spent, agents, strict=True):
            start = time.process_time()
            agent.update(batches[i % len(batches)])
            times.append(time.process_time() - start)
    for width, times in zip(args.widths, spent, strict=True):
        label = width or "raw (228)"
        print(f"memory_read_dim {label}: median {1e3 * np.median(times):.1f} CPU ms per update")


if __name__ == "__main__":
    main()
