"""The report's motion table: medians of how each agent's evaluation episodes moved."""

from __future__ import annotations

import json
from pathlib import Path

from lirl.experiments.manifest import record_run
from lirl.experiments.report import motion
from lirl.experiments.report.document import Report
from lirl.experiments.report.pooled import Trials
from lirl.experiments.spec import Experiment


def _episode(path: float, minutes: float, turning: float, overlap: float, end: str) -> dict:
    return {"path_length_m": path, "sim_time_min": minutes, "total_turning_rad": turning,
            "overlap_pct": overlap, "end": end}  # fmt: skip


def test_each_agent_and_action_mode_gets_its_medians_and_how_its_episodes_ended(
    tmp_path: Path,
) -> None:
    folder = tmp_path / "trials" / "still-s0"
    folder.mkdir(parents=True)
    result = {"id": "still-s0", "variant": "still", "world": "warehouse"}
    (folder / "result.json").write_text(json.dumps(result))
    standing = [_episode(p, 5.0, 5.0, 90.0, "stalled") for p in (10.0, 30.0, 20.0)]
    circling = [_episode(900.0, 10.0, 600.0, 97.0, e) for e in ("stalled", "time_limit")]
    (folder / "eval_mean.json").write_text(json.dumps({"episodes": standing}))
    (folder / "eval_sampled.json").write_text(json.dumps({"episodes": circling}))
    record_run(tmp_path, "table2", "small", None, ["still-s0"])
    report = Report(Trials(tmp_path), tmp_path / "figures")
    experiment = Experiment("t", "t", ("warehouse",), {"still": {}, "never-ran": {}})
    motion.write_section(report, experiment)
    rows = [line for line in report.lines if line.startswith("| Map2")]
    assert rows == [
        "| Map2 | still | mean action | 3 | 20 | 5.0 | 1.0 | 90.0 | 3 stalled |",
        "| Map2 | still | sampled actions | 2 | 900 | 10.0 | 60.0 | 97.0 | 1 stalled, 1 time cap |",
    ]
