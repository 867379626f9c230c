"""``lirl train``: train SAC, DDPG, PPO, LIRL or MB-I on a scenario, or resume a killed run.

LIRL's ablations (Table 3) are one flag each: ``--no-maer``, ``--no-lim``,
``--no-mspl``, ``--fixed-n N``. A flag that would mean nothing for the agent
asked for is refused (:func:`lirl_config`), not silently ignored.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

SCENARIO_IDS = {
    "office": "lirl/Office-v0",
    "warehouse": "lirl/Warehouse-v0",
    "outdoor": "lirl/Outdoor-v0",
}


AGENT_CHOICES = ("sac", "ddpg", "ppo", "lirl", "mb-i")


def lirl_config(agent: str, no_maer: bool, no_lim: bool, no_mspl: bool, fixed_n: int | None) -> Any:
    """The LirlConfig the component flags ask for; ValueError (one line) when they conflict."""
    from dataclasses import replace

    from lirl.agents.config import LIRL_AGENTS, LirlConfig

    given = [
        flag
        for flag, on in (
            ("--no-maer", no_maer),
            ("--no-lim", no_lim),
            ("--no-mspl", no_mspl),
            ("--fixed-n", fixed_n is not None),
        )
        if on
    ]
    if agent not in LIRL_AGENTS:
        if given:
            raise ValueError(f"{', '.join(given)} switch LIRL's parts; --agent {agent} has none")
        return LirlConfig()
    if agent == "mb-i":
        if given:
            raise ValueError(
                f"--agent mb-i is SAC with the imagination module only: {', '.join(given)} "
                "would change what it is"
            )
        return LirlConfig(maer=False, lim=True, mspl=False)
    if fixed_n is not None and no_mspl:
        raise ValueError("--fixed-n N fixes MSPL's n; it cannot go with --no-mspl")
    config = replace(LirlConfig(), maer=not no_maer, lim=not no_lim, mspl=not no_mspl)
    return replace(config, fixed_n=fixed_n)


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train",
        help="train an RL agent (sac, ddpg, ppo, lirl, mb-i); checkpoints and TensorBoard in --out",
    )
    parser.add_argument("--agent", choices=AGENT_CHOICES, default="sac")
    parser.add_argument("--no-maer", action="store_true", help="lirl: uniform replay, no memory")
    parser.add_argument("--no-lim", action="store_true", help="lirl: no world model/imagination")
    parser.add_argument("--no-mspl", action="store_true", help="lirl: one-step targets")
    parser.add_argument("--fixed-n", type=int, metavar="N", help="lirl: MSPL with n fixed to N")
    parser.add_argument(
        "--scenario",
        default="office",
        help="office, warehouse, outdoor, or any Gymnasium id (e.g. Pendulum-v1)",
    )
    parser.add_argument("--steps", type=int, default=100_000, help="total env steps")
    parser.add_argument("--out", type=Path, help="run directory (default runs/<agent>-<scenario>)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last good checkpoint",
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--envs", type=int, default=2, help="parallel environments")
    parser.add_argument("--async-envs", action="store_true", help="one process per env")
    parser.add_argument("--batch-size", type=int, help="SAC/DDPG batch size")
    parser.add_argument("--update-every", type=int, help="env steps between update rounds")
    parser.add_argument("--learning-starts", type=int, help="random-action steps before learning")
    parser.add_argument("--checkpoint-every", type=int, default=5_000)
    parser.add_argument("--eval-every", type=int, default=10_000)
    parser.add_argument("--eval-episodes", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1, help="torch threads")
    parser.add_argument("--map", type=Path, help="map PNG (uses lirl/MapFile-v0)")
    parser.add_argument("--meters-per-pixel", type=float, default=0.1)
    parser.add_argument(
        "--curriculum",
        metavar="default|FILE",
        help="train on a growing world distribution: 'default' (rooms, then the target's "
        "random variants with the goal rising 0.90 -> 0.99) or a TOML/JSON curriculum file",
    )
    parser.add_argument(
        "--curriculum-maps",
        type=Path,
        metavar="DIR",
        help="with --curriculum default: add the train_*.png maps of DIR (rl-cpp) as a stage",
    )
    parser.add_argument(
        "--prior-data",
        metavar="PLANNER",
        help="record this planner's episodes (spiral-stc, ba-star, frontier) and mix them "
        "into every SAC/DDPG batch (RLPD); LayerNorm critics come with it",
    )
    parser.add_argument("--prior-episodes", type=int, default=10, help="planner episodes")
    parser.add_argument(
        "--prior-share", type=float, default=0.5, help="share of each batch from the planner"
    )
    parser.add_argument(
        "--dagger",
        metavar="PLANNER",
        help="warm-start the SAC actor by DAgger with this planner as oracle before SAC",
    )
    parser.add_argument("--dagger-iterations", type=int, default=8)
    parser.add_argument("--dagger-episodes", type=int, default=2, help="episodes per iteration")
    parser.add_argument("--dagger-updates", type=int, default=500, help="updates per iteration")
    parser.add_argument(
        "--dagger-max-steps", type=int, help="cap on the steps of one DAgger episode"
    )
    parser.add_argument("--no-progress", action="store_true")
    parser.set_defaults(func=run)


def build_config(args: argparse.Namespace) -> Any:
    from dataclasses import replace

    from lirl.agents.config import RunConfig

    env_id = SCENARIO_IDS.get(args.scenario, args.scenario)
    env_kwargs: dict[str, Any] = {}
    if args.map is not None:
        env_id = "lirl/MapFile-v0"
        env_kwargs = {"map_path": str(args.map), "meters_per_pixel": args.meters_per_pixel}
    config = RunConfig(
        agent=args.agent,
        env_id=env_id,
        env_kwargs=env_kwargs,
        total_steps=args.steps,
        n_envs=args.envs,
        vectorization="async" if args.async_envs else "sync",
        seed=args.seed,
        checkpoint_every=args.checkpoint_every,
        eval_every=args.eval_every,
        eval_episodes=args.eval_episodes,
        torch_threads=args.threads,
        progress=not args.no_progress,
        lirl=lirl_config(args.agent, args.no_maer, args.no_lim, args.no_mspl, args.fixed_n),
    )
    if args.curriculum is not None:
        config = replace(config, curriculum=load_curriculum(config, args))
    elif args.curriculum_maps is not None:
        raise ValueError("--curriculum-maps needs --curriculum default")
    if args.prior_data is not None:
        from lirl.agents.config import PriorDataConfig

        prior = PriorDataConfig(args.prior_data, args.prior_episodes, args.prior_share)
        config = replace(config, prior_data=prior, sac=replace(config.sac, critic_layer_norm=True))
    if args.dagger is not None:
        from lirl.agents.config import DaggerConfig

        dagger = DaggerConfig(
            expert=args.dagger,
            iterations=args.dagger_iterations,
            episodes_per_iteration=args.dagger_episodes,
            updates_per_iteration=args.dagger_updates,
            max_episode_steps=args.dagger_max_steps,
        )
        config = replace(config, warm_start=dagger)
    if args.learning_starts is not None:
        config = replace(config, learning_starts=args.learning_starts)
    if args.update_every is not None:
        config = replace(config, update_every=args.update_every)
    if args.batch_size is not None:
        config = replace(
            config,
            sac=replace(config.sac, batch_size=args.batch_size),
            ddpg=replace(config.ddpg, batch_size=args.batch_size),
        )
    return config


def load_curriculum(config: Any, args: argparse.Namespace) -> Any:
    """The default curriculum for the run's world, or one read from a TOML or JSON file."""
    import json
    import tomllib

    from lirl.agents.factory import world_config
    from lirl.world.curriculum import CurriculumConfig, default_curriculum

    if args.curriculum == "default":
        return default_curriculum(world_config(config), args.curriculum_maps)
    path = Path(args.curriculum)
    if not path.is_file():
        raise ValueError(f"--curriculum: {str(path)!r} is neither 'default' nor a file")
    text = path.read_text()
    try:
        data = tomllib.loads(text) if path.suffix == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"--curriculum {str(path)!r}: {error}") from None
    return CurriculumConfig.from_dict(data)


def run(args: argparse.Namespace) -> int:
    from lirl.agents.errors import CheckpointError, DivergenceError
    from lirl.agents.training import train

    config = build_config(args)
    out = args.resume or args.out or Path("runs") / f"{args.agent}-{args.scenario}"
    try:
        result = train(config, out, resume=args.resume is not None)
    except (DivergenceError, CheckpointError) as error:
        print(f"lirl train: {error}", file=sys.stderr)
        return 1
    print(
        f"trained {result.config.agent} to step {result.state.step}; "
        f"checkpoint {result.last_checkpoint}"
    )
    return 0
