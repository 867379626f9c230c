"""The harness gives the same numbers for the same seeds, serial or parallel."""

from __future__ import annotations

import json
import math

from lirl.evaluation import report
from lirl.evaluation.harness import EvalConfig, evaluate
from lirl.world.scenarios import scenario_config


def _numbers(result: dict) -> list:
    return [
        {k: v for k, v in e.items() if k not in ("planner_ms_per_step",)}
        for e in result["episodes"]
    ]


def test_same_seeds_same_numbers_serial_and_parallel(tmp_path) -> None:
    env = scenario_config("office")
    base = dict(agent="spiral-stc", env=env, episodes=2, seed=3, max_steps=120)
    serial = evaluate(EvalConfig(**base, workers=1), progress=False)
    again = evaluate(EvalConfig(**base, workers=1), progress=False)
    parallel = evaluate(EvalConfig(**base, workers=2), progress=False)
    assert json.dumps(_numbers(serial), default=str) == json.dumps(_numbers(again), default=str)
    assert json.dumps(_numbers(serial), default=str) == json.dumps(_numbers(parallel), default=str)
    summary = serial["summary"]
    for key in ("coverage", "t95_min", "path_efficiency", "collisions_per_min", "t95_over_bound"):
        assert {"mean", "std", "ci95", "not_reached"} <= set(summary[key])
    # 120 steps cannot reach 95 %: counted as not reached, never dropped.
    assert summary["t95_min"]["not_reached"] == 2 and math.isnan(summary["t95_min"]["mean"])
    out = report.write_json(serial, tmp_path / "r.json")
    saved = json.loads(out.read_text())
    assert saved["config"]["env"]["scenario"] == "office"
    assert saved["summary"]["t95_min"]["mean"] is None
    csv_text = report.write_csv(serial, tmp_path / "r.csv").read_text()
    assert csv_text.startswith("# config:") and "ci95" in csv_text
