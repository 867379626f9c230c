"""``lirl eval``: score a controller over seeded episodes with the paper's metrics (§4.2.1).

``--maps DIR_OR_GLOB`` runs the same episodes on every map of a corpus (issue 9, §4);
the JSON then also holds each map's summary, and the CSV a ``map`` column.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import cast

from lirl.commands.agent_options import AGENT_HELP
from lirl.commands.world_options import add_world_options, world_from_flags


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "eval", help="run a controller for N seeded episodes; per-episode and mean±std±CI metrics"
    )
    parser.add_argument("--agent", required=True, help=AGENT_HELP)
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--scenario", choices=["office", "warehouse", "outdoor"])
    where.add_argument("--map", type=Path, help="PNG or .npy map file")
    where.add_argument(
        "--maps", help="a folder of PNG / .npy maps, or a glob (quote it): every map is run"
    )
    parser.add_argument(
        "--meters-per-pixel", type=float, default=None, help="resolution of the --map(s) files"
    )
    add_world_options(parser)
    parser.add_argument("--episodes", type=int, default=5, help="episodes (per map with --maps)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--max-steps", type=int, default=None, help="cap on steps per episode")
    parser.add_argument("--json", type=Path, default=None, help="write all results here")
    parser.add_argument("--csv", type=Path, default=None, help="episodes as CSV rows")
    parser.add_argument(
        "--plot", type=Path, default=None, help="folder for path pictures and the coverage curve"
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="a learned agent samples its actions as in training (seeded per episode) "
        "instead of taking the policy's mean",
    )
    parser.add_argument(
        "--escape-when-stuck",
        type=int,
        default=None,
        metavar="N",
        help="a learned agent turns 180° on the spot after N collisions in a row, like "
        "the public rl-cpp agent's 'flip when stuck' (its eval uses 5); each episode counts "
        "its escapes. Off by default: report a policy with and without it",
    )
    parser.add_argument(
        "--sample-when-stalled",
        type=int,
        default=None,
        metavar="N",
        help="a learned agent acting by its mean samples its actions after N steps without "
        "new coverage, until it covers new ground (each episode counts the sampled steps). "
        "Off by default: report a policy with and without it",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lirl.evaluation import report
    from lirl.evaluation.corpus import evaluate_corpus, map_files
    from lirl.evaluation.harness import EvalConfig, evaluate
    from lirl.planners.registry import PLANNERS
    from lirl.runs.agent_lookup import check_acting_flags, controller_factory, make_controller
    from lirl.runs.policy_controller import as_observed_by
    from lirl.runs.pretrained import PREFIX
    from lirl.world.config import EnvConfig

    maps = map_files(args.maps) if args.maps is not None else []
    controller, loaded, clock = None, {}, None
    rules = (args.escape_when_stuck, args.sample_when_stalled)
    check_acting_flags(args.agent, args.stochastic, *rules)
    if args.agent not in PLANNERS:
        # Loaded once here: a bad agent is refused before any episode, and a run directory
        # resolves to one checkpoint, which every episode (and the JSON) then names.
        first = make_controller(args.agent, args.seed, args.stochastic, *rules)
        checkpoint = getattr(first, "checkpoint", None)
        loaded = {
            "checkpoint": checkpoint,
            "checkpoint_step": getattr(first, "checkpoint_step", None),
        }
        pinned = args.agent if args.agent.startswith(PREFIX) or checkpoint is None else checkpoint
        controller = controller_factory(pinned, args.stochastic, *rules)
        clock = getattr(first, "stall_clock", None)

    def map_env(path: Path) -> EnvConfig:
        """The world of one corpus map, with the same options as --map, as the agent
        observes it: with its stall clock, which the flags need not repeat."""
        world = world_from_flags(argparse.Namespace(**{**vars(args), "map": path}), None)
        return as_observed_by(cast(EnvConfig, world), clock)

    env = map_env(maps[0]) if maps else as_observed_by(world_from_flags(args, args.scenario), clock)
    config = EvalConfig(
        agent=args.agent,
        env=env,
        episodes=args.episodes,
        seed=args.seed,
        workers=args.workers,
        max_steps=args.max_steps,
        plot_dir=str(args.plot) if args.plot else None,
        stochastic=args.stochastic,
        extra={
            **loaded,
            "escape_when_stuck": args.escape_when_stuck,
            "sample_when_stalled": args.sample_when_stalled,
        },
        controller=controller,
    )
    if maps:
        result = evaluate_corpus(config, maps, map_env, progress=not args.quiet)
    else:
        result = evaluate(config, progress=not args.quiet)
    if args.json:
        report.write_json(result, args.json)
    if args.csv:
        report.write_csv(result, args.csv)
    if args.plot:
        report.plot_coverage_curves(result, args.plot / "coverage_curve.png")
    if maps:
        print(report.map_table(result))
    print(json.dumps(report._clean(report.screen_summary(result)), indent=2))
    return 0
