"""``lirl plot curve``: learning curves of training runs against classical planners."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("plot", help="figures from runs and evaluations")
    figures = parser.add_subparsers(dest="figure", required=True)
    curve = figures.add_parser(
        "curve", help="episode coverage against env steps or training wall-clock"
    )
    curve.add_argument(
        "--run",
        action="append",
        required=True,
        metavar="[LABEL=]DIR",
        help="run directory; runs given the same LABEL are seeds of one setting (mean, band)",
    )
    curve.add_argument(
        "--baseline", type=Path, action="append", default=[], help="a `lirl eval --json` file"
    )
    curve.add_argument("--out", type=Path, required=True, help="PNG to write")
    curve.add_argument("--window", type=int, default=5, help="episodes in the trailing mean")
    curve.add_argument(
        "--x", choices=("steps", "hours"), default="steps", help="x axis (default steps)"
    )
    curve.add_argument("--title", default="")
    curve.set_defaults(func=run_curve)


def run_curve(args: argparse.Namespace) -> int:
    import numpy as np

    from lirl.experiments import learning_curve as lc

    if args.window < 1:
        raise ValueError(f"--window must be positive, got {args.window}")
    curves = [
        lc.require_episodes(lc.read_run(d, label), d)
        for label, d in map(lc.parse_run_argument, args.run)
    ]
    baselines = [lc.read_baseline(path) for path in args.baseline]
    path = lc.plot(curves, baselines, args.out, args.window, args.title, args.x)
    for label, group in lc.grouped(curves).items():
        finals = [lc.final_coverage(c, args.window) for c in group]
        runs = ", ".join(
            f"{len(c.steps)} episodes to step {int(c.steps[-1]) if len(c.steps) else 0}: {f:.1f} %"
            for c, f in zip(group, finals, strict=True)
        )
        mean = (
            f" -> mean {np.nanmean(finals):.1f} ± {np.nanstd(finals):.1f} %"
            if len(group) > 1
            else ""
        )
        print(f"{label}: last {args.window} episodes of each run: {runs}{mean}")
    print(f"wrote {path}")
    return 0
