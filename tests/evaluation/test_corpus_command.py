"""``lirl eval --maps``: every map of a folder (or glob) is run, and each map's result kept."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lirl.cli import main
from lirl.evaluation.corpus import map_files


def write_maps(folder: Path) -> list[Path]:
    """Three small rooms (0.05 m/px): empty, with a pillar (PNG), with a wall stub."""
    folder.mkdir()
    empty = np.zeros((30, 30), dtype=np.uint8)
    pillar = np.full((30, 40), 255, dtype=np.uint8)  # PNG: white is free
    pillar[10:18, 15:22] = 0
    stub = np.zeros((36, 30), dtype=np.uint8)
    stub[:20, 15] = 1
    np.save(folder / "a_empty.npy", empty)
    Image.fromarray(pillar).save(folder / "b_pillar.png")
    np.save(folder / "c_stub.npy", stub)
    (folder / "notes.txt").write_text("not a map")
    return [folder / "a_empty.npy", folder / "b_pillar.png", folder / "c_stub.npy"]


def test_corpus_command_runs_every_map_and_keeps_each_result(tmp_path: Path) -> None:
    maps = write_maps(tmp_path / "maps")
    out_json, out_csv = tmp_path / "corpus.json", tmp_path / "corpus.csv"
    rc = main(
        [
            "eval", "--agent", "ba-star", "--maps", str(tmp_path / "maps"),
            "--meters-per-pixel", "0.05", "--episodes", "2", "--max-steps", "15", "--quiet",
            "--json", str(out_json), "--csv", str(out_csv),
        ]
    )  # fmt: skip
    assert rc == 0
    saved = json.loads(out_json.read_text())
    assert saved["config"]["maps"] == [str(p) for p in maps]
    assert [m["map"] for m in saved["maps"]] == [str(p) for p in maps]
    for entry in saved["maps"]:
        assert entry["env"]["map_path"] == entry["map"] and entry["env"]["meters_per_pixel"] == 0.05
        assert sum(entry["end_reasons"].values()) == 2
        assert {"mean", "not_reached"} <= set(entry["summary"]["coverage"])
    runs = [(e["map"], e["seed"]) for e in saved["episodes"]]
    assert runs == [(str(p), seed) for p in maps for seed in (0, 1)]
    assert sum(saved["end_reasons"].values()) == 6
    rows = list(csv.reader(out_csv.read_text().splitlines()[1:]))
    header = rows[0]
    assert [r[header.index("map")] for r in rows[1:] if r[0] == "episode"] == [
        str(p) for p in maps for _ in (0, 1)
    ]


def test_a_glob_selects_maps_and_an_empty_match_is_refused(tmp_path: Path) -> None:
    maps = write_maps(tmp_path / "maps")
    assert map_files(tmp_path / "maps" / "*.npy") == [maps[0], maps[2]]
    empty = tmp_path / "none"
    empty.mkdir()
    args = ["eval", "--agent", "random", "--maps", str(empty), "--meters-per-pixel", "0.05"]
    assert main([*args, "--quiet"]) == 2


def test_corpus_command_prints_each_map_and_a_spread_that_states_its_n(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    maps = write_maps(tmp_path / "maps")
    args = ["eval", "--agent", "ba-star", "--maps", str(tmp_path / "maps"), "--quiet"]
    args += ["--meters-per-pixel", "0.05", "--episodes", "2", "--max-steps", "15"]
    out_json = tmp_path / "corpus.json"
    assert main([*args, "--json", str(out_json)]) == 0
    printed = capsys.readouterr().out
    saved = json.loads(out_json.read_text())
    rows = {line.split()[0]: line for line in printed.splitlines() if line.strip()}
    for path, entry in zip(maps, saved["maps"], strict=True):
        row = rows[path.stem]  # one row per map on screen, not only the pooled summary
        assert f"{entry['summary']['coverage']['mean']:.2f}" in row
        assert "not reached" in row and "max_steps 2" in row  # 15 steps reach no 95 %
    pooled = json.loads(printed[printed.index("{") :])
    coverage = pooled["coverage"]
    means = [entry["summary"]["coverage"]["mean"] for entry in saved["maps"]]
    assert pooled["over"] == "3 maps (each map's mean over its episodes)"
    assert coverage["n"] == 3 and "ci95" not in coverage  # no t-interval from 3 values
    assert coverage["min"] == pytest.approx(min(means))
    assert coverage["max"] == pytest.approx(max(means))
    assert coverage["mean"] == pytest.approx(sum(means) / 3)


def test_a_spread_of_few_values_is_their_range_and_of_five_a_t_interval() -> None:
    from lirl.evaluation.report import spread

    two = spread([40.0, 90.0])
    assert two == {"mean": 65.0, "std": pytest.approx(35.355, rel=1e-4), "n": 2, "min": 40.0,
                   "max": 90.0, "not_reached": 0}  # fmt: skip
    five = spread([1.0, 2.0, 3.0, 4.0, 5.0, float("nan")])
    assert five["n"] == 5 and five["not_reached"] == 1 and "min" not in five
    assert five["ci95"] == pytest.approx(2.776445 * 1.581139 / 5**0.5, rel=1e-5)
