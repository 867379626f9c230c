"""``lirl bench env`` and ``lirl bench train``: speed and memory, as printed figures."""

from __future__ import annotations

import argparse
import json
import os
from typing import Any


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("bench", help="benchmarks that print figures")
    targets = parser.add_subparsers(dest="target", required=True)
    env = targets.add_parser("env", help="steps/s and memory of one environment, one thread")
    env.add_argument("--scenario", default="office", choices=["office", "warehouse", "outdoor"])
    env.add_argument("--steps", type=int, default=20000)
    env.add_argument("--seed", type=int, default=0)
    env.add_argument("--reference-steps", type=int, default=200)
    env.add_argument("--repeats", type=int, default=3, help="timed runs; the median is reported")
    env.add_argument("--json", action="store_true", help="print one JSON object")
    env.set_defaults(func=run_env)
    from lirl.commands.run_options import add_run_arguments

    train = targets.add_parser(
        "train", help="env steps/s, updates/s and FLOP rate of the real training loop"
    )
    add_run_arguments(train)
    train.add_argument("--seconds", type=float, default=120.0, help="wall time of the loop")
    train.add_argument(
        "--prefill",
        type=int,
        default=0,
        metavar="N",
        help="store N random env steps in the replay before the clock starts (a long run's "
        "replay; default 0)",
    )
    train.add_argument(
        "--world-model-warmup",
        type=int,
        default=0,
        metavar="N",
        help="with --prefill: N untimed world-model steps on the prefilled replay (lirl, mb-i)",
    )
    train.add_argument("--json", action="store_true", help="print one JSON object")
    train.set_defaults(func=run_train)


def _print(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(result))
        return
    for key, value in result.items():
        if isinstance(value, list):
            value = ", ".join(f"{v:.0f}" for v in value)
        print(f"{key:>26}: {value:.1f}" if isinstance(value, float) else f"{key:>26}: {value}")


def run_train(args: argparse.Namespace) -> int:
    if not args.seconds > 0:
        raise ValueError(f"--seconds must be positive, got {args.seconds}")
    from lirl.commands.run_options import new_config
    from lirl.speed.train_speed import run

    result = run(
        new_config(args),
        args.seconds,
        prefill_steps=args.prefill,
        world_model_steps=args.world_model_warmup,
    )
    _print(result, args.json)
    return 0


def run_env(args: argparse.Namespace) -> int:
    if args.steps < 1 or args.repeats < 1:
        raise ValueError(
            f"--steps and --repeats must be positive, got {args.steps}, {args.repeats}"
        )
    for variable in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(variable, "1")
    from lirl.speed.env_speed import run

    _print(run(args.scenario, args.steps, args.seed, args.reference_steps, args.repeats), args.json)
    return 0
