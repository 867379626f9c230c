"""The DAgger warm start on its own (no SAC updates): does the planner's oracle teach the actor?

    python benchmarks/dagger_warm_start.py RUN_DIR --world office   # random office variants
    python benchmarks/dagger_warm_start.py RUN_DIR --world rooms    # the curriculum's empty rooms

Per iteration, TensorBoard (RUN_DIR/tb) gets dagger/coverage (mean final coverage of the
iteration's episodes, executed with the planner's action with probability
dagger/expert_share), dagger/loss and dagger/labels. A killed run starts the warm start again.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from lirl.runs.config import DaggerConfig, RunConfig
from lirl.runs.training_loop import train
from lirl.world.curriculum import CurriculumConfig, Stage
from lirl.world.rooms import RoomSpec

WORLDS = {
    "office": dict(
        env_kwargs={"map_seed": None},
        warm_start=DaggerConfig(
            iterations=10, episodes_per_iteration=2, updates_per_iteration=1000
        ),
    ),
    "rooms": dict(
        curriculum=CurriculumConfig(
            (Stage("empty rooms", goal_coverage=0.95, rooms=RoomSpec(16.0, 30.0)),)
        ),
        warm_start=DaggerConfig(
            iterations=8, episodes_per_iteration=6, updates_per_iteration=2000, expert_decay=0.7
        ),
    ),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--world", choices=sorted(WORLDS), default="rooms")
    args = parser.parse_args()
    config = RunConfig(
        agent="sac",
        env_id="lirl/Office-v0",
        total_steps=2_000,
        learning_starts=1_000_000,  # no SAC updates: the run measures the DAgger policy
        eval_every=1_000_000,
        eval_episodes=0,
        progress=False,
        **WORLDS[args.world],  # type: ignore[arg-type]
    )
    train(config, args.out)


if __name__ == "__main__":
    main()
