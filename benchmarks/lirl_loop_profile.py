"""Where LIRL's time goes inside the real training loop, in CPU seconds (issue 8, "Speed").

Runs the loop ``lirl bench train`` runs (:func:`lirl.runs.training_loop.learn` on a
:func:`~lirl.speed.train_speed.bench_config`) with the agent's parts wrapped by
timers, and prints each part's CPU milliseconds per update, inclusive (a part
includes the parts it calls: the MSPL target is inside the SAC update, the
world-model posterior inside every encoder pass). Unlike
``benchmarks/lirl_update_profile.py`` the world model here is the one the run
trains, so imagination sees its learned termination head, and the replay is
the run's own. CPU time, not wall time: the machine is shared, and a process
waiting for a core is not working. ``--prefill`` and ``--world-model-warmup`` put a
long run's replay in place first, as in ``lirl bench train`` (untimed).

    python benchmarks/lirl_loop_profile.py --agent lirl --scenario office \\
        --seconds 45 --set learning_starts=300 [--train-every K] [--rollout-every K] \\
        [--prefill 10000 --world-model-warmup 300]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

from lirl.commands.run_options import add_run_arguments, new_config
from lirl.learners import observation_encoder as encoder
from lirl.learners import replay, sac
from lirl.learners.lirl import agent as lirl_agent
from lirl.learners.lirl import lim_imagination as imagination
from lirl.learners.lirl import lim_world_model as world_model
from lirl.learners.lirl import maer_memory as memory
from lirl.learners.lirl import mspl, state_encoder
from lirl.learners.lirl.config import LIMConfig
from lirl.runs.run_build import build_run
from lirl.runs.training_loop import learn
from lirl.speed.train_speed import bench_config, prefill

PARTS: list[tuple[Any, str, str]] = [
    (sac.SAC, "update", "SAC update (with the MSPL target inside)"),
    (lirl_agent.LIRL, "update", "LIRL update (SAC update + world-model step)"),
    (mspl.AdaptiveNStep, "__call__", "MSPL target"),
    (mspl.AdaptiveNStep, "step_values", "of which window encoding and bootstrap"),
    (world_model.WorldModel, "train_step", "world-model step"),
    (lirl_agent.LirlSampler, "sample", "LIRL batch assembly"),
    (imagination.Imagination, "transitions", "imagination"),
    (imagination.Imagination, "refresh", "imagination start refresh"),
    (replay.SequenceSampler, "sample", "world-model sequences"),
    (state_encoder.AugmentedEncoder, "forward", "augmented encoder passes"),
    (world_model.WorldModel, "posterior", "world-model posterior passes"),
    (encoder.MapLidarEncoder, "forward", "map encoder passes (φ, φ̄ and q_φ's CNN)"),
    (memory.AttentionMemory, "forward", "memory reads"),
    (lirl_agent.LIRL, "act", "acting"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    add_run_arguments(parser)
    parser.add_argument("--seconds", type=float, default=45.0)
    parser.add_argument("--train-every", type=int, help="lim.train_every (default: LIMConfig's)")
    parser.add_argument(
        "--rollout-every", type=int, help="lim.rollout_every (default: LIMConfig's)"
    )
    parser.add_argument(
        "--memory-read-dim", type=int, help="lirl.memory_read_dim (0: the raw read, as before)"
    )
    parser.add_argument("--prefill", type=int, default=0, help="random env steps stored first")
    parser.add_argument("--world-model-warmup", type=int, default=0, help="then world-model steps")
    args = parser.parse_args()
    spent: defaultdict[str, float] = defaultdict(float)
    calls: Counter[str] = Counter()
    config = bench_config(new_config(args), args.seconds)
    schedule = {"train_every": args.train_every, "rollout_every": args.rollout_every}
    if any(v is not None for v in schedule.values()):
        given = {k: v for k, v in schedule.items() if v is not None}
        config = replace(config, lim=replace(config.lim or LIMConfig(), **given))
    if args.memory_read_dim is not None:
        read_dim = args.memory_read_dim or None
        config = replace(config, lirl=replace(config.lirl, memory_read_dim=read_dim))
    with tempfile.TemporaryDirectory(prefix="lirl-profile-") as scratch:
        run = build_run(config, Path(scratch))
        prefill(run, args.prefill, args.world_model_warmup)
        for owner, name, label in PARTS:  # only now: the prefill is not profiled
            setattr(owner, name, _timed(getattr(owner, name), label, spent, calls))
        learn(run)
    updates = calls["SAC update (with the MSPL target inside)"]
    loop = time.process_time() - spent["first update starts"]
    print(f"{config.agent}: {updates} updates, {run.state.step} env steps")
    print(f"{'loop CPU ms per update after the first':48s} {1e3 * loop / updates:8.1f}")
    for _, _, label in PARTS:
        if calls[label]:
            per = 1e3 * spent[label] / updates
            print(f"{label:48s} {per:8.1f}   ({calls[label]} calls)")


def _timed(
    fn: Callable[..., Any], label: str, spent: defaultdict[str, float], calls: Counter[str]
) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if label.startswith("SAC update") and "first update starts" not in spent:
            spent["first update starts"] = time.process_time()
        start = time.process_time()
        out = fn(*args, **kwargs)
        spent[label] += time.process_time() - start
        calls[label] += 1
        return out

    return wrapper


if __name__ == "__main__":
    main()
