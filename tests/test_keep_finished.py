"""benchmarks/keep_finished.sh, which keeps issue 20's finished measurements to commit."""

from __future__ import annotations

import subprocess
from pathlib import Path

KEEP = Path(__file__).resolve().parents[1] / "benchmarks" / "keep_finished.sh"


def test_a_finished_folder_is_kept_without_its_run_and_links(tmp_path: Path) -> None:
    root, keep = tmp_path / "loop", tmp_path / "kept"
    done = root / "default-s0"
    (done / "run" / "checkpoints").mkdir(parents=True)
    (done / "run" / "checkpoints" / "state.pt").write_text("big")
    (done / "best").mkdir()
    (done / "best" / "mean_plain.json").write_text("{}")
    (done / "held-out").mkdir()
    (done / "held-out" / "map.png").symlink_to(tmp_path / "elsewhere.png")
    (done / "slices.csv").write_text("train_seconds\n600\n")
    (done / "finished").touch()
    unfinished = root / "envs16-s0"
    unfinished.mkdir()
    (unfinished / "slices.csv").write_text("train_seconds\n")
    result = subprocess.run(
        ["bash", str(KEEP), str(root), str(keep)], capture_output=True, text=True, check=True
    )
    assert result.stdout.splitlines() == ["kept default-s0"]
    kept = sorted(str(p.relative_to(keep)) for p in keep.rglob("*") if p.is_file())
    assert kept == [
        "default-s0/best/mean_plain.json",
        "default-s0/finished",
        "default-s0/slices.csv",
    ]
