"""What one kinematic warp costs (issue 21 §3: "the warp is cheap arithmetic").

Drives the office preset (map 1) with uniform random actions for 128 steps and times
:func:`lirl.world.egocentric_warp.warp_maps` on those observations as LIM calls it: from the
actions alone, with the swept area (``lim.reward = "swept"``), and after
:func:`~lirl.world.egocentric_warp.contact_pose_change` (``lim.contacts``); median
milliseconds per batch over ``--repeats`` calls, with the 1-minute load.

    python benchmarks/warp_speed.py --repeats 20
    PYTHONPATH=/tmp/old/src python benchmarks/warp_speed.py   # an older tree, for a ratio
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

import numpy as np

from lirl.world import egocentric_warp as ew
from lirl.world.env import CoverageEnv
from lirl.world.scenarios import scenario_config

BATCH = 128


def observations(env: CoverageEnv, rng: np.random.Generator) -> np.ndarray:
    env.reset(seed=0)
    maps = []
    for _ in range(BATCH):
        obs, *_ = env.step(rng.uniform(-1, 1, 2))
        maps.append(obs["maps"])
    return np.stack(maps)


def median_ms(call: Callable[[], object], repeats: int) -> float:
    call()  # compiles the kernels
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return 1000.0 * float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    config = scenario_config("office", map_seed=1)
    env = CoverageEnv(config)
    rng = np.random.default_rng(0)
    maps, actions = observations(env, rng), rng.uniform(-1, 1, (BATCH, 2))
    area = np.empty(BATCH)

    def with_contacts() -> None:
        change, _ = ew.contact_pose_change(maps, actions, config)
        ew.warp_maps(maps, actions, config, pose_change=change, swept_area=area)

    cases = {
        "warp from the actions": lambda: ew.warp_maps(maps, actions, config),
        "with the swept area": lambda: ew.warp_maps(maps, actions, config, swept_area=area),
        "contacts, then the warp with the swept area": with_contacts,
    }
    print(f"one warp of {BATCH} office observations, median ms over {args.repeats}")
    for name, call in cases.items():
        print(f"{name:45s} {median_ms(call, args.repeats):7.1f}")
    print(f"1-minute load {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
