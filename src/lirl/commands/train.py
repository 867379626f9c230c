"""``lirl train``: train SAC, DDPG, PPO, LIRL or MB-I from a run config, or resume a killed run.

A new run is a run config (:mod:`lirl.commands.run_options`: the defaults, a
``--config`` file or recipe, the common flags, then ``--set``); a resume is the saved
run's config with what was typed on top, and a setting that would change what a saved
run learns is refused by name (docs/runs.md). ``--dry-run`` makes a fresh run's checks
(it trains, its evaluation maps load, its world starts) and prints the resolved config as
TOML, which ``--config`` reads back unchanged.

LIRL's ablations (Table 3) are config keys: ``--set lirl.maer=false``,
``lirl.lim=false``, ``lirl.mspl=false``, ``lirl.fixed_n=5``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from lirl.commands.run_options import add_run_arguments, flag_of, new_config, typed_settings


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "train",
        help="train an RL agent (sac, ddpg, ppo, lirl, mb-i) from a run config; checkpoints "
        "and TensorBoard in --out",
    )
    add_run_arguments(parser)
    parser.add_argument("--steps", type=int, help="total env steps (default 100000)")
    parser.add_argument(
        "--max-seconds",
        type=float,
        help="stop this call after S seconds of training and checkpoint (--resume goes on)",
    )
    parser.add_argument("--out", type=Path, help="run directory (default runs/<agent>-<scenario>)")
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the run in DIR from its last good checkpoint, with its saved settings",
    )
    parser.add_argument(
        "--overwrite", action="store_true", help="replace the run --out holds, if any"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="validate and print the resolved run config as TOML; train nothing",
    )
    parser.set_defaults(func=run)


def resume_config(args: argparse.Namespace) -> Any:
    """The saved run's config with the typed flags and --set on top (the resume checks them)."""
    from lirl.runs.config import with_changes
    from lirl.runs.run_dir import saved_config

    if args.overwrite:
        raise ValueError("--resume continues a run and --overwrite replaces it: pick one")
    if args.config is not None:
        raise ValueError(
            "--config starts a new run; --resume keeps the run's own config "
            "(change what a resume may change with --set)"
        )
    if args.out is not None and args.out.resolve() != args.resume.resolve():
        raise ValueError(f"--out {args.out} and --resume {args.resume} name different runs")
    # A wall-clock limit belongs to the call that gave it, not to every later resume.
    saved = with_changes(saved_config(args.resume), {"max_seconds": None})
    return typed_settings(args, saved, new_run=False)


def run(args: argparse.Namespace) -> int:
    from lirl.learners.divergence import DivergenceError
    from lirl.runs.config_file import write_run_config
    from lirl.runs.errors import CheckpointError, ResumeConflictError
    from lirl.runs.run_build import check_can_start
    from lirl.runs.run_state import Run
    from lirl.runs.training_loop import train

    resume = args.resume is not None
    config = resume_config(args) if resume else new_config(args)
    if args.dry_run:
        check_can_start(config)
        print(write_run_config(config), end="")
        return 0
    out = args.resume or args.out or Path("runs") / f"{config.agent}-{args.scenario or 'office'}"
    built: list[Run] = []

    def started(run: Run) -> None:
        built.append(run)
        if run.changes:
            print(f"resuming {run.last_checkpoint} with {_changes(run.changes)}", file=sys.stderr)

    try:
        result = train(config, out, resume=resume, overwrite=args.overwrite, on_built=started)
    except ResumeConflictError as error:
        raise ValueError(f"--resume {out}: {_conflicts(error.conflicts)}") from error
    except (DivergenceError, CheckpointError) as error:
        if not built:  # the input was refused before training began
            raise
        print(f"lirl train: {error}", file=sys.stderr)  # the run failed, not its input
        return 1
    except OSError as error:  # a log write on a full disk; the checkpoints are untouched
        if not built:
            raise
        print(f"lirl train: could not write to {out}: {error.strerror or error}", file=sys.stderr)
        return 1
    print(
        f"trained {result.config.agent} to step {result.state.step} on {result.device}; "
        f"checkpoint {result.last_checkpoint}"
    )
    return 0


def _changes(changes: dict[str, tuple[Any, Any]]) -> str:
    return ", ".join(dict.fromkeys(f"{flag_of(k)} {s!r} -> {w!r}" for k, (s, w) in changes.items()))


def _conflicts(conflicts: dict[str, tuple[Any, Any]]) -> str:
    from lirl.runs.run_dir import RESUMABLE

    named = ", ".join(
        dict.fromkeys(f"{flag_of(k)} (saved {s!r}, given {w!r})" for k, (s, w) in conflicts.items())
    )
    allowed = sorted({flag_of(p) for p in RESUMABLE})
    return f"cannot change {named}; a resume may change only {', '.join(allowed)}"
