"""A map corpus: one controller over every map of a folder or glob (issue 9, §4).

Each map is one :class:`lirl.evaluation.harness.EvalConfig` run; all runs share one
worker pool (:func:`lirl.evaluation.harness.evaluate_many`).  The result keeps the
single-run layout — ``episodes`` (each with its ``map``), ``summary`` and
``end_reasons`` over all maps — so the JSON and CSV writers serve both, and adds
``maps``: each map's effective env config, summary and end reasons.
"""

from __future__ import annotations

import dataclasses
import glob
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lirl.evaluation.harness import EvalConfig, count_end_reasons, evaluate_many, summarize
from lirl.world.config import EnvConfig

MAP_SUFFIXES = (".png", ".npy")


def map_files(where: str | Path) -> list[Path]:
    """The map files (PNG, ``.npy``) in a folder, or matched by a glob, in name order."""
    text = str(where)
    if Path(text).is_dir():
        found = [p for p in Path(text).iterdir() if p.suffix.lower() in MAP_SUFFIXES]
    else:
        found = [Path(p) for p in glob.glob(text) if Path(p).suffix.lower() in MAP_SUFFIXES]
    if not found:
        raise ValueError(f"no map files ({', '.join(MAP_SUFFIXES)}) in or matching {text!r}")
    return sorted(found)


def evaluate_corpus(
    base: EvalConfig,
    maps: list[Path],
    env_for: Callable[[Path], EnvConfig],
    progress: bool = True,
) -> dict[str, Any]:
    """Run ``base`` (agent, episodes, seeds, workers) on every map, ``env_for(map)`` its world.

    With ``base.plot_dir`` each map's path pictures go to ``plot_dir/<map stem>/``.
    """
    runs = [
        dataclasses.replace(
            base,
            env=env_for(path),
            plot_dir=str(Path(base.plot_dir) / path.stem) if base.plot_dir else None,
        )
        for path in maps
    ]
    results = evaluate_many(runs, progress)
    episodes = [
        {"map": str(path), **episode}
        for path, result in zip(maps, results, strict=True)
        for episode in result["episodes"]
    ]
    config = {k: v for k, v in base.to_dict().items() if k != "env"}
    return {
        "config": {**config, "maps": [str(p) for p in maps]},
        "episodes": episodes,
        "summary": summarize(episodes),
        "end_reasons": count_end_reasons(episodes),
        "maps": [
            {
                "map": str(path),
                "env": result["config"]["env"],
                "summary": result["summary"],
                "end_reasons": result["end_reasons"],
            }
            for path, result in zip(maps, results, strict=True)
        ],
    }
