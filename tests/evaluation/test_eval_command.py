"""``lirl eval`` end to end on a tiny map file: JSON, CSV, plots and the not-reached count."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from PIL import Image

from lirl.cli import main

PAPER_KEYS = ("coverage", "t95_min", "path_efficiency", "collisions_per_min", "t95_over_bound")


def test_eval_command_writes_json_csv_and_plots(tmp_path: Path) -> None:
    grid = np.zeros((40, 50), dtype=np.uint8)  # 0.05 m/px: 2.5 m × 2 m
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = 1
    grid[15:25, 20:28] = 1
    map_path = tmp_path / "tiny.npy"
    np.save(map_path, grid)
    out_json, out_csv, plots = tmp_path / "r.json", tmp_path / "r.csv", tmp_path / "plots"
    rc = main(
        [
            "eval", "--agent", "ba-star", "--map", str(map_path), "--meters-per-pixel", "0.05",
            "--episodes", "2", "--seed", "7", "--max-steps", "20", "--quiet",
            "--json", str(out_json), "--csv", str(out_csv), "--plot", str(plots),
        ]
    )  # fmt: skip
    assert rc == 0
    saved = json.loads(out_json.read_text())
    assert [e["seed"] for e in saved["episodes"]] == [7, 8]
    assert saved["config"]["agent"] == "ba-star" and saved["config"]["episodes"] == 2
    env = saved["config"]["env"]
    assert env["map_path"] == str(map_path) and env["meters_per_pixel"] == 0.05
    for key in PAPER_KEYS:
        assert {"mean", "std", "ci95", "not_reached"} <= set(saved["summary"][key])
    # 20 steps (10 s) cannot cover 95 % of 4 m²: both episodes count as not reached.
    assert saved["summary"]["t95_min"]["not_reached"] == 2
    assert saved["summary"]["t95_min"]["mean"] is None
    assert all(e["t95_min"] is None for e in saved["episodes"])
    lines = out_csv.read_text().splitlines()
    assert lines[0].startswith("# config:") and json.loads(lines[0][len("# config: ") :])
    rows = list(csv.reader(lines[1:]))
    header, kinds = rows[0], [r[0] for r in rows[1:]]
    assert {"coverage", "t95_min", "path_efficiency", "collisions_per_min"} <= set(header)
    assert kinds == ["episode", "episode", "mean", "std", "ci95", "not_reached"]
    not_reached = rows[-1][header.index("t95_min")]
    assert int(float(not_reached)) == 2
    for name in ("path_seed7.png", "path_seed8.png", "coverage_curve.png"):
        assert (plots / name).stat().st_size > 0, f"--plot did not write {name}"
    with Image.open(plots / "path_seed7.png") as picture:  # the agent, map and its figures
        title = picture.info["Title"]
    episode = saved["episodes"][0]
    assert title.startswith("ba-star on tiny.npy coverage ")
    assert f"coverage {episode['coverage']:.1f} % in {episode['sim_time_min']:.1f} min" in title


def test_eval_command_refuses_a_map_without_scale(tmp_path: Path) -> None:
    map_path = tmp_path / "m.npy"
    np.save(map_path, np.zeros((10, 10), dtype=np.uint8))
    assert main(["eval", "--agent", "random", "--map", str(map_path), "--quiet"]) == 2
