"""``lirl models``: list the shipped pretrained agents, or export a run as one."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def add_parser(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "models", help="list the shipped pretrained agents (use them as --agent pretrained:NAME)"
    )
    parser.add_argument("--dir", type=Path, help="models folder (default: the package's)")
    actions = parser.add_subparsers(dest="action")
    export = actions.add_parser("export", help="write a run's policy as a shipped model")
    export.add_argument("run", type=Path, help="run directory or checkpoint")
    export.add_argument("--name", required=True, help="model name, e.g. sac-office")
    export.add_argument("--description", required=True, help="what it was trained on, and how")
    export.add_argument(
        "--figures",
        type=Path,
        action="append",
        default=[],
        metavar="EVAL_JSON",
        help="a `lirl eval --json` result to put on the card (repeatable)",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lirl.runs.pretrained import MODELS_DIR, PREFIX, available_models, export_policy

    models_dir = args.dir or MODELS_DIR
    if args.action == "export":
        figures = [_summary(json.loads(path.read_text())) for path in args.figures]
        card = {"description": args.description, "evaluations": figures}
        weights = export_policy(args.run, args.name, card, models_dir)
        size_mb = weights.stat().st_size / 1e6
        print(f"wrote {weights} ({size_mb:.2f} MB) and its card")
        return 0
    cards = available_models(models_dir)
    if not cards:
        print("no pretrained agents shipped yet")
    for name, card in cards.items():
        print(f"{PREFIX}{name}: {card['description']}")
        for evaluation in card.get("evaluations", []):
            print(f"    {evaluation}")
    return 0


def _summary(result: dict[str, Any]) -> str:
    """One line of a `lirl eval --json` result: where, how many episodes, the paper's metrics."""
    config, summary = result.get("config", {}), result.get("summary", {})
    env = config.get("env", {})
    world = env.get("map_path") or f"{env.get('scenario', '?')} map_seed={env.get('map_seed')}"
    if not env.get("map_path") and "lidar" in env:  # a scenario: its sensor may be a preset's
        lidar = env["lidar"]
        world += (
            f" (cells of {env['cell_size']:g} m, {lidar['observed_beams']}-ray lidar to "
            f"{lidar['max_range']:g} m)"
        )
    if config.get("maps"):  # a corpus: its env is the first map's
        world = f"{len(config['maps'])} maps ({', '.join(Path(m).stem for m in config['maps'])})"
    policy = "sampled actions" if config.get("stochastic") else "mean action"
    episodes = config.get("episodes", "?")
    runs = f"{episodes} episode{'' if episodes == 1 else 's'}"
    if config.get("maps"):
        runs += " per map"
    parts = [f"{world}, {runs} from seed {config.get('seed', '?')}, {policy}"]
    for key in ("coverage", "t95_min", "collisions_per_min"):
        if key in summary:
            mean = summary[key]["mean"]  # None where no episode reached it (t95)
            parts.append(f"{key} {'not reached' if mean is None else f'{mean:.3g}'}")
            missed = summary[key].get("not_reached", 0)
            if mean is not None and missed:  # a mean over the episodes that got there
                parts[-1] += f" ({summary[key].get('n', '?')} reached, {missed} did not)"
    return "; ".join(parts)
