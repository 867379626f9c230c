"""``lirl experiment``: run the paper's experiments with Ray Tune and report them.

``lirl experiment run NAME --scale S`` runs an experiment's grid (``table2``, ``fig4``,
``fig5``, ``table3`` or ``all``) and can be killed and run again to resume;
``lirl experiment report DIR`` writes its tables and figures beside the paper's;
``lirl experiment status DIR`` says which trials finished and how far the others are.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "experiment", help="run the paper's experiments (Ray Tune) and write their report"
    )
    actions = parser.add_subparsers(dest="action", required=True)
    run = actions.add_parser("run", help="train and evaluate an experiment's trials; resumable")
    run.add_argument("name", help="table2, fig4, fig5, table3 or all")
    run.add_argument("--scale", default="small", help="smoke, small (default) or paper")
    run.add_argument("--seeds", type=int, help="training seeds per row (default: the scale's)")
    run.add_argument("--out", type=Path, help="output folder (default results/NAME-SCALE)")
    run.add_argument("--address", help="join this Ray cluster (default: a local Ray)")
    run.add_argument("--cpus-per-trial", type=float, default=1.0)
    run.add_argument("--gpus-per-trial", type=float, default=0.0)
    run.add_argument(
        "--storage", type=Path, help="Tune's state, shared by a cluster (default OUT/ray)"
    )
    run.add_argument("--quiet", action="store_true", help="no progress table")
    run.set_defaults(func=run_run)
    report = actions.add_parser("report", help="write report.md (and --html) for a run folder")
    report.add_argument("out", type=Path, help="the folder `lirl experiment run` wrote")
    report.add_argument("--html", action="store_true", help="also one self-contained report.html")
    report.set_defaults(func=run_report)
    status = actions.add_parser(
        "status", help="which trials of a run folder finished, which are under way and how far"
    )
    status.add_argument("out", type=Path, help="the folder `lirl experiment run` writes")
    status.set_defaults(func=run_status)


def run_run(args: argparse.Namespace) -> int:
    from lirl.experiments.spec import load_experiment, load_scale
    from lirl.experiments.tune_runner import run_experiment

    load_experiment(args.name)  # a bad name or scale fails here, before Ray starts
    load_scale(args.scale)
    if args.cpus_per_trial <= 0 or args.gpus_per_trial < 0:
        raise ValueError("--cpus-per-trial must be positive and --gpus-per-trial ≥ 0")
    out = args.out or Path("results") / f"{args.name}-{args.scale}"
    results = run_experiment(
        args.name, args.scale, out, seeds=args.seeds, address=args.address,
        cpus_per_trial=args.cpus_per_trial, gpus_per_trial=args.gpus_per_trial,
        storage=args.storage, progress=not args.quiet,
    )  # fmt: skip
    print(
        f"{len(results)} trials finished in {out}; `lirl experiment report {out}` writes the report"
    )
    return 0


def run_report(args: argparse.Namespace) -> int:
    from lirl.experiments.report import write_report

    for path in write_report(args.out, html=args.html):
        print(path)
    return 0


def run_status(args: argparse.Namespace) -> int:
    from lirl.experiments.status import status_text

    print(status_text(args.out))
    return 0
