"""``lirl eval --maps``: every map of a folder (or glob) is run, and each map's result kept."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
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
